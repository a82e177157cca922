"""Self-gravity in the integrator against exact and reference solutions.

Pressureless collapse of a uniform sphere: every mass shell follows r/r0 = cos^2(beta) with
t/t_ff = (2/pi)(beta + sin(2 beta)/2), t_ff = sqrt(3 pi/(32 G rho)) (e.g. Hunter 1962).
Evrard (1988) collapse: energy conservation with the grad-softening term, and the energy
curves against a converged 1D Lagrangian solution (starsph.problems.evrard.lagrangian_reference)
at two particle numbers, the finer closer to it.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from starsph import driver
from starsph.config import config_from_text, default_config, resolved_yaml
from starsph.gravity.params import GravityParams
from starsph.integrate import Simulation
from starsph.ics.sphere import uniform_sphere
from starsph.io.evfile import read_ev
from starsph.particles import ParticleSet
from starsph.physics import Physics
from starsph.problems import evrard
from starsph.state import SimState


def test_pressureless_collapse_follows_free_fall():
    """Measured (5000 lattice particles, theta = 0.5): r50/r50(0) = 0.8364, 0.5276 at
    0.5 and 0.8 t_ff against 0.8368, 0.5280."""
    n = 5000
    rho0 = 3.0 / (4.0 * math.pi)
    sphere = uniform_sphere(n, 1.0, 1.0, placement="lattice")
    p = ParticleSet.from_arrays(sphere.xyz, 1.0 / n, 1.2 * (1.0 / n / rho0) ** (1 / 3))
    phys = Physics(ieos=1, gamma=1.0, polyk=1e-8, alpha_u=0.0).replace(
        gravity=GravityParams(theta=0.5))
    sim = Simulation(SimState(p), phys)
    sim.initialise()
    assert sim.globals()["epot"] == pytest.approx(-0.6, rel=0.01)     # -3/5 G M^2 / R
    tff = math.sqrt(3 * math.pi / (32 * rho0))

    def r50():
        return np.median(np.sqrt(np.sum(sim.state.particles.xyz**2, axis=0)))

    start = r50()
    for frac in (0.5, 0.8):
        while sim.state.time < frac * tff:
            sim.step(min(sim.state.dt_next, frac * tff - sim.state.time))
        beta = brentq(lambda b: (2 / math.pi) * (b + 0.5 * math.sin(2 * b)) - frac, 0, math.pi / 2)
        assert r50() / start == pytest.approx(math.cos(beta) ** 2, rel=3e-3), frac


def _evrard_peaks(n, out):
    cfg = config_from_text(resolved_yaml(default_config("evrard")),
                           overrides=[f"problem.n={n}", "time.t_end=1.2", "time.dt_output=0.6",
                                      "viscosity.alpha=0.0"])
    driver.run(cfg, out, progress=False)
    ev = read_ev(out / "evrard01.ev")
    return ev, evrard.energy_peaks(ev["time"], ev["ekin"], ev["epot"], ev["etherm"])


def test_evrard_collapse_energies(tmp_path):
    """5000 and 2000 particles to t = 1.2 against the 4000-shell 1D solution (E_kin max 0.4498
    at t = 0.88, E_pot min -2.5389 at 1.05, E_th max 1.7558 at 1.07; within 0.5 % of its
    converged limit, see starsph/problems/evrard.py).  alpha starts at alpha_min = 0, as
    Phantom initialises it: the switch's decay time h/(0.1 c_s) ~ 2.5-5.5 is longer than the
    collapse, so a start at alpha_max = 1 keeps alpha ~ 0.8 through it and lowers the E_kin
    peak from 71 % to 65 % of the reference at 5000 particles (docs/evrard.md).

    Measured, 5000 particles: |E_tot - E_tot(0)| <= 2.8e-4 |E_tot(0)|; peaks 0.3197 (t 0.851),
    -2.1436 (1.081), 1.4499 (1.104), i.e. 71.1 %, 84.4 % and 82.6 % of the reference; 2000
    particles: 57.4 %, 78.3 %, 76.4 %.  The deficit is resolution (the smoothed and softened
    core lags): from 2000 to 5000 particles it shrinks by 0.68, 0.71, 0.74 (order 1.3, 1.1,
    1.0 in h ~ N^(-1/3)); more particles in docs/evrard.md.  Tolerances: the measured ratios
    +-0.02, the measured peak times +-0.03, and the 5000-particle error below 0.85 times the
    2000-particle one.  (The 5000-particle run alone took 41 s on one core of a lightly loaded
    machine; the 2000-particle run adds about a third.)
    """
    ref = evrard.REFERENCE_PEAKS
    ev, peaks = _evrard_peaks(5000, tmp_path / "n5000")
    etot = ev["etot"]
    assert etot[0] == pytest.approx(-0.6167, rel=0.02)
    assert np.max(np.abs(etot - etot[0])) < 5e-4 * abs(etot[0])
    _, coarse = _evrard_peaks(2000, tmp_path / "n2000")
    achieved = {"ekin": (0.711, 0.851), "epot": (0.845, 1.081), "etherm": (0.826, 1.104)}
    for key, (ratio, t_peak) in achieved.items():
        value, t = peaks[key]
        assert value / ref[key][0] == pytest.approx(ratio, abs=0.02), (key, peaks)
        assert t == pytest.approx(t_peak, abs=0.03), (key, peaks)
        err, err_coarse = 1 - value / ref[key][0], 1 - coarse[key][0] / ref[key][0]
        assert 0 < err < 0.85 * err_coarse, (key, peaks, coarse)
