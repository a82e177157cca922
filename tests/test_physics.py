"""Hydrodynamics against exact solutions and conservation laws.

Sod (1978) against the exact Riemann solution (Toro 2009), at two resolutions with the observed
L1 convergence order; Sedov-Taylor shock radius (Sedov 1959); conservation of momentum,
angular momentum and energy in an open-boundary rotating blast.
"""
import numpy as np
import pytest

from starsph import driver
from starsph.config import config_from_text, default_config, resolved_yaml
from starsph.exact import sedov as sedov_exact
from starsph.ics.lattice import lattice
from starsph.integrate import Simulation
from starsph.io.snapshot import find_snapshots, load_snapshot
from starsph.particles import ParticleSet
from starsph.physics import Physics
from starsph.problems import sedov, shock_tube
from starsph.state import SimState


def run_problem(tmp_path, problem, label, *overrides):
    """Run the default configuration of ``problem`` with ``--set``-style overrides."""
    cfg = config_from_text(resolved_yaml(default_config(problem)), overrides=overrides)
    out = tmp_path / label
    driver.run(cfg, out, progress=False)
    return cfg, load_snapshot(find_snapshots(out, cfg.name)[-1])


def test_sod_l1_errors_and_convergence(tmp_path):
    """Measured (cubic kernel, close-packed lattice, gamma = 1.4, t = 0.2):
    resolution 24: L1 rho 0.0192, v 0.0436, P 0.0255; resolution 48: 0.0137, 0.0224, 0.0148.
    Shocks converge at first order and contacts at order 1/2 for first-order dissipation
    (the contact width grows as sqrt(dx t)), so we require v at order > 0.8, P > 0.65, rho > 0.4.
    """
    errors = {}
    for res in (24, 48):
        cfg, snap = run_problem(tmp_path, "sod", f"sod{res}", f"problem.resolution={res}",
                                "problem.width=4", "time.dt_output=0.2")
        assert snap.time == pytest.approx(0.2)
        errors[res] = shock_tube.l1_errors(snap, cfg)
    fine, coarse = errors[48], errors[24]
    assert fine["rho"] < 0.016 and fine["v"] < 0.027 and fine["P"] < 0.018, errors
    order = {k: np.log2(coarse[k] / fine[k]) for k in fine}
    assert order["v"] > 0.8 and order["P"] > 0.65 and order["rho"] > 0.4, order


def test_sedov_shock_radius(tmp_path):
    """R_s = 1.15167 (E t^2/rho0)^(1/5): 0.3475 at t = 0.05, 0.4585 at t = 0.1 (measured at
    24^3: 0.3458 and 0.4542, the peak of shell-averaged density lies just behind the shock)."""
    cfg, _ = run_problem(tmp_path, "sedov", "sedov", "problem.resolution=24",
                         "time.dt_output=0.05")
    snaps = find_snapshots(tmp_path / "sedov", cfg.name)
    for path in snaps[1:]:
        snap = load_snapshot(path)
        exact = sedov_exact.shock_radius(snap.time, cfg.problem.E_blast, cfg.problem.rho0, cfg.eos.gamma)
        assert sedov.shock_radius(snap) == pytest.approx(exact, rel=0.02)


def rotating_blast(c_cour):
    """A sphere of gas with a central blast and solid-body rotation, open boundaries."""
    xyz = lattice("close_packed", (-0.5,) * 3, (0.5,) * 3, (9,) * 3)
    xyz = xyz[:, np.sum(xyz**2, axis=0) < 0.25]
    n = xyz.shape[1]
    m = (np.pi / 6) / n
    phys = Physics(c_cour=c_cour, gamma=5 / 3)
    p = ParticleSet.from_arrays(xyz, m, 1.2 * (m / 1.0) ** (1 / 3))
    r2 = np.sum(xyz**2, axis=0)
    p.u[:] = 0.1 + 5.0 * np.exp(-r2 / 0.01)
    p.vxyz[0], p.vxyz[1] = -0.5 * xyz[1], 0.5 * xyz[0]
    sim = Simulation(SimState(p), phys)
    sim.initialise()
    return sim


def evolve(sim, t_end):
    while sim.state.time < t_end:
        sim.step(min(sim.state.dt_next, t_end - sim.state.time))
    return sim.globals()


def test_conservation_in_open_rotating_blast():
    """Measured |dE/E| at t = 0.2: 1.25e-4 (C_cour 0.15), 3.7e-5 (0.075): order 1.75."""
    t_end = 0.2
    errors = []
    for c_cour in (0.15, 0.075):
        sim = rotating_blast(c_cour)
        g0 = sim.globals()
        scale_p = float(np.sum(sim.state.particles.m)) * 3.0            # M v_max
        g1 = evolve(sim, t_end)
        for k in ("px", "py", "pz"):
            assert abs(g1[k] - g0[k]) < 1e-14 * scale_p
        for k in ("Lx", "Ly", "Lz"):
            assert abs(g1[k] - g0[k]) < 1e-14 * scale_p * 0.5
        errors.append(abs(g1["etot"] - g0["etot"]) / abs(g0["etot"]))
    assert errors[0] < 3e-4, errors
    assert errors[1] < errors[0] / 2.5, errors        # second-order leapfrog: -> 4x per halving


@pytest.mark.parametrize("problem, field, value, what", [
    ("sod", "u", -1.0, "negative specific energy u for 1 particle(s) (iorig"),
    ("uniform_box", "vxyz", np.nan, "non-finite vxyz for 1 particle(s) (iorig"),
])
def test_unphysical_state_stops_the_run_at_its_last_good_snapshot(make_tiny_config, tmp_path,
                                                                 monkeypatch, problem, field,
                                                                 value, what):
    """Adiabatic or isothermal, a particle with negative u or a NaN velocity stops the run
    at the next check with a message naming it, and the snapshots before stay the last good."""
    from starsph.integrate import SimulationError
    cfg = make_tiny_config(problem)
    dt_out = cfg.time.resolved_dt_output
    original = Simulation.step

    def corrupting_step(self, dt):
        original(self, dt)
        if self.state.time > 1.2 * dt_out:
            getattr(self.state.particles, field)[..., 7] = value

    monkeypatch.setattr(Simulation, "step", corrupting_step)
    with pytest.raises(SimulationError) as info:
        driver.run(cfg, tmp_path, progress=False)
    msg = str(info.value)
    assert "unphysical gas state" in msg and what in msg, msg
    assert f"the last good snapshot is {tmp_path / (cfg.name + '_00001.h5')}" in msg
    assert [p.name for p in find_snapshots(tmp_path, cfg.name)] == \
        [f"{cfg.name}_00000.h5", f"{cfg.name}_00001.h5"]
