"""Self-gravity in the integrator against exact and reference solutions.

Pressureless collapse of a uniform sphere: every mass shell follows r/r0 = cos^2(beta) with
t/t_ff = (2/pi)(beta + sin(2 beta)/2), t_ff = sqrt(3 pi/(32 G rho)) (e.g. Hunter 1962).
Evrard (1988) collapse: energy conservation with the grad-softening term, and the energy
curves against a converged 1D Lagrangian solution (described in starsph/problems/evrard.py).
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from starsph import driver
from starsph.config import config_from_text, default_config, resolved_yaml
from starsph.integrate import Simulation
from starsph.ics.sphere import uniform_sphere
from starsph.io.evfile import read_ev
from starsph.particles import ParticleSet
from starsph.physics import Physics
from starsph.state import SimState


def test_pressureless_collapse_follows_free_fall():
    """Measured (5000 lattice particles, theta = 0.5): r50/r50(0) = 0.8364, 0.5276 at
    0.5 and 0.8 t_ff against 0.8368, 0.5280."""
    n = 5000
    rho0 = 3.0 / (4.0 * math.pi)
    sphere = uniform_sphere(n, 1.0, 1.0, placement="lattice")
    p = ParticleSet.from_arrays(sphere.xyz, 1.0 / n, 1.2 * (1.0 / n / rho0) ** (1 / 3))
    phys = Physics(ieos=1, gamma=1.0, polyk=1e-8, gravity=True, theta=0.5, alpha_u=0.0)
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


def test_evrard_collapse_energies(tmp_path):
    """5000 particles to t = 1.2. Measured: max |E_tot - E_tot(0)|/|E_tot(0)| = 2.7e-4; E_kin
    peaks at 0.294 at t = 0.85, E_pot reaches -2.09 at t = 1.10, E_th 1.41 at t = 1.13.  The
    converged curves peak at 0.436 (t = 0.9), -2.43 (t = 1.0-1.05) and 1.70 (t = 1.1); with 20 000
    particles we measured 0.365, -2.29, 1.57: the low-resolution SPH core lags, converging."""
    cfg = config_from_text(resolved_yaml(default_config("evrard")),
                           overrides=["problem.n=5000", "time.t_end=1.2", "time.dt_output=0.4"])
    driver.run(cfg, tmp_path, progress=False)
    ev = read_ev(tmp_path / "evrard01.ev")
    etot = ev["etot"]
    assert etot[0] == pytest.approx(-0.6167, rel=0.02)
    assert np.max(np.abs(etot - etot[0])) < 1e-3 * abs(etot[0])
    t = ev["time"]
    i, j, k = np.argmax(ev["ekin"]), np.argmin(ev["epot"]), np.argmax(ev["etherm"])
    assert abs(t[i] - 0.9) < 0.1 and abs(t[j] - 1.03) < 0.12 and abs(t[k] - 1.1) < 0.1
    assert ev["ekin"][i] == pytest.approx(0.436, rel=0.4)
    assert ev["epot"][j] == pytest.approx(-2.43, rel=0.2)
    assert ev["etherm"][k] == pytest.approx(1.70, rel=0.2)
