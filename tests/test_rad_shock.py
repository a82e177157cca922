"""The radiating shock ``rad_shock`` (Ensman 1994, ApJ 424, 275; Whitehouse & Bate 2004,
MNRAS 350, 1078): the subcritical (6 km/s) and supercritical (20 km/s,
``rad_shock_supercritical``) shocks through ``starsph.driver.run``, at a reduced resolution
(24 close-packed cells along the 7e10 cm domain, 6400 and 6000 particles), to 3.8e4 s and
7.5e3 s, the comparison times of Kolb et al. (2013, A&A 559, A80).

References outside the code: the Rankine-Hugoniot jump of a shock reflected from a wall
(mass, momentum and, for the subcritical shock, energy: the gas far behind the front reaches the
adiabatic jump's T2, Zel'dovich & Raizer 1967 ch. VII), checked first against the strong-shock
closed forms; Zel'dovich & Raizer's precursor estimate T_- and the critical speed it implies;
the conservation of kinetic + gas + radiation energy (the box has no boundary).
"""

import astropy.constants as ac
import numpy as np
import pytest

from starsph import driver
from starsph.config import default_config
from starsph.config.yamlio import ConfigError, config_from_text, dump_commented_yaml
from starsph.io.evfile import read_ev
from starsph.io.snapshot import find_snapshots, read_snapshot
from starsph.problems import rad_shock as problem

K_B, M_H = ac.k_B.cgs.value, ac.m_p.cgs.value
RHO1, T1, GAMMA, MU = 7.78e-10, 10.0, 5.0 / 3.0, 0.6


def test_jump_conditions_against_the_strong_shock_limit_and_the_fluxes():
    """jump_conditions: in the shock's frame the fluxes of mass, momentum and energy
    (rho v, P + rho v^2, v (rho v^2 / 2 + gamma P / (gamma - 1))) are continuous to
    round-off, the downstream gas is at rest in the wall's frame, and for T1 -> 0 the jump
    tends to the strong-shock closed forms rho2 = rho1 (gamma + 1)/(gamma - 1),
    D = (gamma - 1) u / 2, T2 = (gamma - 1) mu m_H u^2 / (2 k_B)."""
    for u in (6e5, 2e6):
        j = problem.jump_conditions(RHO1, u, T1, GAMMA, MU)
        v1, v2 = j["W"], j["D"]                     # speeds into the front, shock frame
        P1 = RHO1 * K_B * T1 / (MU * M_H)
        flux1 = (RHO1 * v1, P1 + RHO1 * v1 ** 2,
                 v1 * (0.5 * RHO1 * v1 ** 2 + GAMMA * P1 / (GAMMA - 1)))
        flux2 = (j["rho2"] * v2, j["P2"] + j["rho2"] * v2 ** 2,
                 v2 * (0.5 * j["rho2"] * v2 ** 2 + GAMMA * j["P2"] / (GAMMA - 1)))
        for a, b in zip(flux1, flux2):
            assert abs(a / b - 1.0) < 1e-12
        assert abs((j["W"] - j["D"]) / u - 1.0) < 1e-14          # downstream at rest
        cold = problem.jump_conditions(RHO1, u, 1e-8, GAMMA, MU)
        assert abs(cold["rho2"] / RHO1 / 4.0 - 1.0) < 1e-9
        assert abs(cold["D"] / (u / 3.0) - 1.0) < 1e-9
        assert abs(cold["T2"] / ((GAMMA - 1) * MU * M_H * u ** 2 / (2 * K_B)) - 1.0) < 1e-9


def test_the_precursor_estimate_puts_6_kms_below_and_20_kms_above_critical():
    """Zel'dovich & Raizer's T_- (flux 2 sigma T2^4 / sqrt 3 into the incoming gas) is below
    T2 at 6 km/s and above it at 20 km/s: the critical speed lies between (7.4 km/s for
    mu = 0.6, gamma = 5/3), and T_- = T2 there."""
    sub = problem.precursor_estimate(RHO1, 6e5, T1, GAMMA, MU)
    sup = problem.precursor_estimate(RHO1, 2e6, T1, GAMMA, MU)
    assert sub["T_minus"] < 0.5 * sub["T2"] and sup["T_minus"] > 10 * sup["T2"]
    assert 6e5 < sub["u_critical"] < 2e6 and sub["u_critical"] == sup["u_critical"]
    at = problem.precursor_estimate(RHO1, sub["u_critical"], T1, GAMMA, MU)
    assert abs(at["T_minus"] / at["T2"] - 1.0) < 1e-6


def test_bad_sections_are_refused_naming_the_key():
    """A run without radiation, with another opacity or with another EOS is refused, the
    message naming the key and its fix."""
    text = dump_commented_yaml(default_config("rad_shock"))
    for override, key in (
            ("radiation.enabled=false", "radiation.enabled: true"),
            ("radiation.opacity={type: bell_lin}", "radiation.opacity.type: constant"),
            ("eos.type=barotropic", "eos.type: adiabatic")):
        with pytest.raises(ConfigError, match=key):
            config_from_text(text, overrides=[override])


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Both shocks at resolution 24, with their figures."""
    out = {}
    for name in ("rad_shock", "rad_shock_supercritical"):
        cfg = default_config(name)
        cfg.problem.resolution = 24
        cfg.output.progress = False
        path = tmp_path_factory.mktemp(name)
        result = driver.run(cfg, path)
        snaps = [read_snapshot(s) for s in find_snapshots(path, cfg.name)]
        out[name] = (cfg, path, result, snaps)
    return out


def states(cfg, snaps):
    """(t in s, shock_state) of every snapshot after the first."""
    return [(s.time * s.units.utime, problem.shock_state(s, cfg)) for s in snaps[1:]]


def test_subcritical_downstream_is_the_adiabatic_rankine_hugoniot_state(runs):
    """6 km/s at 3.8e4 s: far behind the front the gas has the adiabatic jump's rho2, P2
    and T2 (887 K), and the front moves at its D (2.03 km/s, fitted over the second half of
    the run), because the energy the front radiates returns with the preheated gas
    (Zel'dovich & Raizer ch. VII).  Measured: rho2 -3.7 %, P2 -1.4 %, T2 +2.2 %,
    D +0.5 %; the downstream gas and radiation are in equilibrium (T_rad = T_gas to 0.1 %) and
    at rest (1.0 % of u: the plateau still settles, 0.4 % at resolution 32)."""
    cfg, _, _, snaps = runs["rad_shock"]
    j = problem.jump_conditions(RHO1, 6e5, T1, GAMMA, MU)
    ts = states(cfg, snaps)
    t, st = ts[-1]
    assert abs(t / 3.8e4 - 1.0) < 1e-9
    assert abs(st["rho2"] / j["rho2"] - 1.0) < 0.05
    assert abs(st["P2"] / j["P2"] - 1.0) < 0.02
    assert abs(st["T2"] / j["T2"] - 1.0) < 0.03
    late = [(ti, s["x_s"]) for ti, s in ts if ti >= 0.5 * t]
    D = np.polyfit([a for a, _ in late], [b for _, b in late], 1)[0]
    assert abs(D / j["D"] - 1.0) < 0.03
    assert abs(st["T2_rad"] / st["T2"] - 1.0) < 0.005
    assert abs(st["v2"]) < 0.02 * 6e5


def test_subcritical_precursor_is_cooler_than_the_post_shock_gas(runs):
    """Subcritical: at the foot of the front (5 % of the density jump) the gas is far cooler
    than behind it, T_pre / T2 < 0.2 at every output after the first (measured 0.07 at
    3.8e3 s rising to 0.12 at 3.8e4 s), while the radiation there is hotter than the gas and
    cooler than T2 (T_rad 386 K at 3.8e4 s).  Zel'dovich & Raizer's T_- = 315 K (0.36 T2) is
    the gas temperature just ahead of a sharp viscous jump; here the front (5 % to 95 % of
    the jump) is 5.5e9 cm wide, three times the precursor's absorption length
    1 / (sqrt 3 kappa rho) = 1.9e9 cm, so the gas crosses part of the precursor inside the
    front: T_pre is 106 K here and 191 K at resolution 64 (docs/radiation.md), and no bound
    towards T_- is asserted."""
    cfg, _, _, snaps = runs["rad_shock"]
    for _, st in states(cfg, snaps):
        assert st["T_pre"] < 0.2 * st["T2"]
        assert st["T_pre"] < st["T_pre_rad"] < st["T2"]


def test_supercritical_precursor_reaches_the_post_shock_temperature(runs):
    """20 km/s at 7.5e3 s: the gas ahead of the front is preheated to the post-shock
    temperature, T_pre / T2 > 0.9 (measured 0.97); the energy the front radiates goes into a
    precursor that reaches ~4e10 cm, so the gas behind the front is far cooler than the
    adiabatic jump's 9707 K (4665 K, 0.48 of it) and compressed beyond the adiabatic
    (gamma + 1)/(gamma - 1) = 4 (measured 5.9); T_rad = T_gas behind it to 0.04 %."""
    cfg, _, _, snaps = runs["rad_shock_supercritical"]
    j = problem.jump_conditions(RHO1, 2e6, T1, GAMMA, MU)
    t, st = snaps[-1].time * snaps[-1].units.utime, problem.shock_state(snaps[-1], cfg)
    assert abs(t / 7.5e3 - 1.0) < 1e-9
    assert st["T_pre"] > 0.9 * st["T2"]
    assert st["T2"] < 0.6 * j["T2"]
    assert st["rho2"] > 5.0 * RHO1
    assert abs(st["T2_rad"] / st["T2"] - 1.0) < 0.005


@pytest.mark.parametrize("name", ["rad_shock", "rad_shock_supercritical"])
def test_energy_is_conserved_and_the_figure_is_written(runs, name):
    """Kinetic + gas + radiation energy (the .ev ebudget; no boundary takes any) is
    conserved to 2e-4 of the initial kinetic energy (measured 8e-5 subcritical, 2e-6
    supercritical: the leapfrog's error; the radiation update conserves sum m (u + xi) at each
    Picard iterate), and the report wrote its PNG."""
    cfg, path, result, _ = runs[name]
    ev = read_ev(path / f"{cfg.name}01.ev")
    budget = np.asarray(ev["ebudget"])
    assert np.max(np.abs(budget - budget[0])) < 2e-4 * float(ev["ekin"][0])
    assert np.max(np.abs(np.asarray(ev["eboundary"]))) == 0.0
    assert [f.name for f in result.figures] == [f"{name}_profiles.png"]
