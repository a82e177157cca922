"""Sink-sink merging (starsph.sinks.merging; Phantom ptmass merging, Price et al. 2018 s2.8)."""
from __future__ import annotations

import astropy.units as u
import numpy as np
import pytest

from starsph.sinks import SinkSet, sink_sink_accel
from starsph.sinks.merging import MergeResult, merge_sinks, pair_energy


def rel(a, b, scale):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / scale)


def pair(dx, dv, m=(1.0, 0.5), t_form=(0.0, 0.0), ids=(0, 1), offset=(0.3, -0.2, 0.7),
         voff=(0.1, 0.05, -0.2), h_soft=(0.0, 0.0), r_acc=(0.01, 0.02)):
    """Two sinks separated by dx with relative velocity dv, at a generic offset from the origin."""
    x0, v0 = np.asarray(offset, float), np.asarray(voff, float)
    xyz = np.stack([x0, x0 + np.asarray(dx, float)], axis=1)
    vxyz = np.stack([v0, v0 + np.asarray(dv, float)], axis=1)
    return SinkSet.from_arrays(xyz, vxyz, list(m), list(r_acc), h_soft=list(h_soft),
                               t_form=list(t_form), ids=list(ids))


def totals(s):
    return (s.total_mass(), s.momentum(), (s.m * s.xyz).sum(axis=1),
            s.angular_momentum(include_spin=True), s.macc.sum(), s.dm_window.sum())


def test_merger_conserves_mass_momentum_com_and_angular_momentum():
    rng = np.random.default_rng(3)
    s = pair(dx=[0.004, 0.002, -0.001], dv=[0.3, -2.0, 1.0], m=(0.7, 0.45),
             h_soft=(0.001, 0.003), r_acc=(0.01, 0.02))
    s.spin[:] = rng.normal(size=(3, 2)) * 1e-3
    s.dm_window[:] = [0.01, 0.02]
    s.macc[:] = [0.6, 0.4]
    r, e = pair_energy(s, 0, 1)
    assert e < 0.0
    m0, p0, mx0, L0, macc0, dmw0 = totals(s)
    res = merge_sinks(s, merge_radius=0.01)
    assert isinstance(res, MergeResult) and len(res) == 1 and s.n == 1
    m1, p1, mx1, L1, macc1, dmw1 = totals(s)
    assert abs(m1 - m0) / m0 < 1e-15
    assert rel(p1, p0, np.abs(p0).max()) < 1e-13          # measured ~1e-16
    assert rel(mx1, mx0, np.abs(mx0).max()) < 1e-13
    assert rel(L1, L0, np.abs(L0).max()) < 1e-13
    assert macc1 == pytest.approx(macc0, rel=1e-15) and dmw1 == pytest.approx(dmw0, rel=1e-15)
    assert s.r_acc[0] == 0.02 and s.h_soft[0] == 0.003
    assert s.spin[:, 0] @ s.spin[:, 0] > 0.0
    (kept, absorbed, sep, energy), = res.records()
    assert (kept, absorbed) == (0, 1) and sep == pytest.approx(r) and energy == pytest.approx(e)


def test_pair_energy_matches_sink_sink_potential_softened():
    s = pair(dx=[0.02, 0.0, 0.01], dv=[0.1, 0.2, 0.0])
    eps = 0.05                                    # inside the softening support
    _, _, epot = sink_sink_accel(s.xyz, s.m, h_soft_sinksink=eps, kernel="quintic")
    dv = s.vxyz[:, 1] - s.vxyz[:, 0]
    mu = s.m[0] * s.m[1] / s.m.sum()
    r, e = pair_energy(s, 0, 1, h_soft_sinksink=eps, kernel="quintic")
    assert e == pytest.approx(epot + 0.5 * mu * dv @ dv, rel=1e-14)
    assert r == pytest.approx(np.linalg.norm(s.xyz[:, 1] - s.xyz[:, 0]), rel=1e-15)


def test_unbound_flyby_needs_unconditional_radius():
    s = pair(dx=[0.005, 0.0, 0.0], dv=[0.0, 50.0, 0.0])      # E > 0, inside merge_radius
    assert pair_energy(s, 0, 1)[1] > 0.0
    res = merge_sinks(s, merge_radius=0.01)
    assert len(res) == 0 and s.n == 2
    res = merge_sinks(s, merge_radius=0.01, require_bound=False)
    assert len(res) == 1 and s.n == 1 and not res.unconditional[0]
    s = pair(dx=[0.005, 0.0, 0.0], dv=[0.0, 50.0, 0.0])
    assert len(merge_sinks(s, merge_radius=0.01, merge_radius_unconditional=0.004)) == 0
    res = merge_sinks(s, merge_radius=0.01, merge_radius_unconditional=0.006)
    assert len(res) == 1 and res.unconditional[0] and res.energy[0] > 0.0 and s.n == 1


def test_bound_pair_outside_merge_radius_not_merged():
    s = pair(dx=[0.1, 0.0, 0.0], dv=[0.0, 0.1, 0.0])
    assert pair_energy(s, 0, 1)[1] < 0.0
    before = s.copy()
    res = merge_sinks(s, merge_radius=0.05, merge_radius_unconditional=0.05)
    assert len(res) == 0 and s.n == 2
    assert s.xyz.tobytes() == before.xyz.tobytes() and s.spin.tobytes() == before.spin.tobytes()


def test_chain_closest_pair_first_one_merger_per_sink():
    # A - B - C on a line at rest: B-C (0.004) closer than A-B (0.006); all within merge_radius
    xyz = np.array([[0.0, 0.006, 0.010], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    s = SinkSet.from_arrays(xyz, np.zeros((3, 3)), [1.0, 1.0, 1.0], 0.01, ids=[10, 11, 12])
    res = merge_sinks(s, merge_radius=0.02)
    assert len(res) == 1 and s.n == 2
    assert {int(res.kept_id[0]), int(res.absorbed_id[0])} == {11, 12}
    assert res.separation[0] == pytest.approx(0.004)
    assert list(s.id) == [10, 11]                 # equal t_form and mass: lower id kept
    assert s.xyz[0, 1] == pytest.approx(0.008)
    res = merge_sinks(s, merge_radius=0.02)       # cascade on the next call
    assert len(res) == 1 and s.n == 1 and s.m[0] == 3.0
    assert s.xyz[0, 0] == pytest.approx(0.016 / 3.0)


def test_two_separate_pairs_merge_in_one_call():
    xyz = np.array([[0.0, 0.001, 1.0, 1.002], [0.0] * 4, [0.0] * 4])
    s = SinkSet.from_arrays(xyz, np.zeros((3, 4)), [1.0] * 4, 0.01)
    res = merge_sinks(s, merge_radius=0.01)
    assert len(res) == 2 and s.n == 2
    assert list(res.separation) == pytest.approx([0.001, 0.002])


@pytest.mark.parametrize("t_form, m, ids, kept", [
    ((0.5, 0.2), (1.0, 1.0), (4, 9), 9),          # earlier t_form wins
    ((0.2, 0.2), (0.5, 1.0), (4, 9), 9),          # tie: more massive
    ((0.2, 0.2), (1.0, 1.0), (9, 4), 4),          # tie: lower id
])
def test_older_sink_keeps_id_and_t_form(t_form, m, ids, kept):
    s = pair(dx=[0.002, 0.0, 0.0], dv=[0.0, 0.0, 0.0], m=m, t_form=t_form, ids=ids)
    s.t_window[:] = t_form
    res = merge_sinks(s, merge_radius=0.01)
    assert s.n == 1 and s.id[0] == kept and res.kept_id[0] == kept
    assert res.absorbed_id[0] == (set(ids) - {kept}).pop()
    assert s.t_form[0] == t_form[ids.index(kept)] and s.t_window[0] == s.t_form[0]
    assert s.next_id == 10                       # ids not reused


@pytest.mark.parametrize("kwargs, word", [
    ({"merge_radius": 0.0}, "merge_radius"), ({"merge_radius": -1.0}, "merge_radius"),
    ({"merge_radius": np.inf}, "merge_radius"), ({"merge_radius": np.nan}, "merge_radius"),
    ({"merge_radius": "big"}, "merge_radius"),
    ({"merge_radius_unconditional": -0.1}, "merge_radius_unconditional"),
    ({"merge_radius_unconditional": np.nan}, "merge_radius_unconditional"),
    ({"merge_radius_unconditional": 0.5}, "merge_radius_unconditional"),
    ({"require_bound": "yes"}, "require_bound"),
    ({"h_soft_sinksink": -1e-3}, "h_soft_sinksink"),
    ({"h_soft_sinksink": np.inf}, "h_soft_sinksink"),
    ({"kernel": "gaussian"}, "kernel"),
])
def test_bad_parameters_raise(kwargs, word):
    s = pair(dx=[0.002, 0.0, 0.0], dv=[0.0, 0.0, 0.0])
    args = {"merge_radius": 0.1, **kwargs}
    with pytest.raises(ValueError, match=word):
        merge_sinks(s, **args)
    assert s.n == 2
    with pytest.raises(ValueError, match="sinks"):
        merge_sinks({"m": [1.0]}, merge_radius=0.1)


def test_empty_and_single_sink():
    assert len(merge_sinks(SinkSet(), merge_radius=0.1)) == 0
    s = SinkSet.from_arrays(np.zeros((3, 1)), np.zeros((3, 1)), [1.0], 0.1)
    res = merge_sinks(s, merge_radius=0.1)
    assert len(res) == 0 and res.records() == [] and s.n == 1


# -- in a run ---------------------------------------------------------------------------------
def _cloud_with_a_close_sink_pair(*overrides):
    """A cold 500-particle cloud with two 0.05 Msun sinks 40 au apart at its centre, moving
    apart at 0.22 km/s (bound: the escape speed is 2.1 km/s), with orbital angular momentum."""
    from starsph import driver
    from starsph.config import config_from_text, default_config, resolved_yaml
    cfg = config_from_text(resolved_yaml(default_config("cloud")), overrides=(
        "mhd.enabled=false", "problem.mass_to_flux=null", "problem.medium=null",
        "time.individual=false", "problem.n=500", "problem.turbulence=null", "sinks.r_acc=100 au",
        "gravity.theta=0.001", *overrides))               # tree = direct sum: exact momentum
    sim = driver.new_simulation(cfg)
    units = sim.state.units
    au, kms, msun = 1.495978707e13 / units.udist, 1e5 / (units.udist / units.utime), \
        1.98847e33 / units.umass
    for sign in (1.0, -1.0):
        sim.state.sinks.append(xyz=(sign * 20 * au, 5 * au, 0.0),
                               vxyz=(sign * 0.05 * kms, sign * 0.1 * kms, 0.02 * kms),
                               m=0.05 * msun, r_acc=100 * au)
    sim.initialise()
    return sim, au


def _totals(sim):
    p, s = sim.state.particles, sim.state.sinks
    mass = p.m.sum() + s.m.sum()
    mom = (p.m * p.vxyz).sum(axis=1) + s.momentum()
    ang = np.cross(p.xyz.T, (p.m * p.vxyz).T).sum(axis=0) + s.angular_momentum()
    return mass, mom, ang


@pytest.mark.parametrize("individual", ["false", "true"])
def test_bound_pair_merges_in_a_run_conserving_everything(individual):
    """One step of the cloud with merge_radius = 60 au: the pair merges at the start of the
    step; mass, momentum and angular momentum (spin included) of gas + sinks are conserved
    through the merger and the step to round-off (the step is symplectic in the pair forces)."""
    sim, au = _cloud_with_a_close_sink_pair("sinks.merge_radius=60 au",
                                            f"time.individual={individual}")
    m0, p0, l0 = _totals(sim)
    scale_p = np.sum(sim.state.particles.m * np.linalg.norm(sim.state.particles.vxyz, axis=0)) \
        + np.sum(sim.state.sinks.m * np.linalg.norm(sim.state.sinks.vxyz, axis=0))
    dt = 1e-4 * sim.state.units.to_code(1.0 * u.Myr, (0, 0, 1))
    if individual == "true":
        sim.advance_block(dt)
    else:
        sim.step(dt)
    s = sim.state.sinks
    assert s.n == 1 and s.m[0] >= 0.1 * 1.98847e33 / sim.state.units.umass * (1 - 1e-12)
    assert np.linalg.norm(s.spin[:, 0]) > 0                # the orbit went into the spin
    m1, p1, l1 = _totals(sim)
    assert m1 == pytest.approx(m0, rel=1e-14)
    assert np.max(np.abs(p1 - p0)) < 1e-12 * scale_p
    assert np.max(np.abs(l1 - l0)) < 1e-10 * np.linalg.norm(l0) + 1e-12 * scale_p * 60 * au


def test_no_merging_without_merge_radius_or_when_unbound():
    sim, _ = _cloud_with_a_close_sink_pair()
    sim.step(1e-6)
    assert sim.state.sinks.n == 2
    # 30 km/s apart: unbound, so only the unconditional radius merges them
    for uncond, n_after in (("", 2), ("sinks.merge_radius_unconditional=50 au", 1)):
        over = ["sinks.merge_radius=60 au"] + ([uncond] if uncond else [])
        sim, _ = _cloud_with_a_close_sink_pair(*over)
        kms = 1e5 / (sim.state.units.udist / sim.state.units.utime)
        sim.state.sinks.vxyz[0] = [15 * kms, -15 * kms]
        sim.step(1e-6)
        assert sim.state.sinks.n == n_after, uncond


def test_merge_radius_config_errors():
    from starsph.config import ConfigError, config_from_text, default_config, resolved_yaml
    base = resolved_yaml(default_config("cloud"))
    with pytest.raises(ConfigError, match="merge_radius_unconditional must not exceed"):
        config_from_text(base, overrides=("sinks.merge_radius=50 au",
                                          "sinks.merge_radius_unconditional=80 au"))
    with pytest.raises(ConfigError, match="merge_radius"):
        config_from_text(base, overrides=("sinks.merge_radius=-5 au",))
