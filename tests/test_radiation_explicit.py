"""``radiation.mode: explicit``: forward-Euler substeps of the diffusion with each particle's
exchange by backward Euler (starsph/radiation/explicit.py), through the driver on the two
radiation problems with analytic references, and its limits and errors."""
from __future__ import annotations

import numpy as np
import pytest

from starsph import driver
from starsph.config import default_config
from starsph.integrate import SimulationError
from starsph.io.evfile import read_ev
from starsph.io.snapshot import find_snapshots, read_snapshot


def explicit(name, **section):
    cfg = default_config(name)
    cfg.output.progress = False
    cfg.radiation.mode = "explicit"
    for key, value in section.items():
        setattr(cfg.radiation.explicit, key, value)
    return cfg


def test_gaussian_pulse_against_the_analytic_solution(tmp_path):
    """``rad_diffusion`` at its defaults, explicit: the L1 error of E against the analytic
    Gaussian (relative to the peak) at t_end is 1.52e-3, below the implicit update's 2.0e-3 at
    the same steps (tests/test_radiation_runs.py), because forward Euler at the diffusion
    substep has no backward-Euler lag and what remains is the spatial error of sigma0 = 1.6
    spacings; each substep conserves sum m (u + xi) (measured 4e-15), and the substep bound
    (Gershgorin's, safety 0.5) gives one or more substeps per step."""
    from starsph.problems import rad_diffusion
    cfg = explicit("rad_diffusion")
    driver.run(cfg, tmp_path)
    snaps = [read_snapshot(s) for s in find_snapshots(tmp_path, cfg.name)]
    assert len(snaps) == 5
    errors = [rad_diffusion.pulse_error(cfg, s) for s in snaps]
    assert np.all(np.diff(errors) > 0) and errors[-1] < 1.6e-3
    energy = [float(np.sum(s.particles.m * (s.particles.u + s.particles.xi))) for s in snaps]
    assert np.max(np.abs(np.array(energy) / energy[0] - 1.0)) < 1e-12
    last = snaps[-1].particles
    assert np.allclose(last.temperature, last.radiation_temperature, rtol=1e-3)
    ev = read_ev(tmp_path / f"{cfg.name}01.ev")
    assert np.all(ev["radpicard"][1:] >= 1) and np.all(ev["radkrylov"] == 0)


def test_smaller_substeps_converge(tmp_path):
    """Halving the substep twice (safety 0.05, 0.025, 0.0125, small enough that the substep
    and not the hydro step sets it) on the pulse to 1/4 of its t_end: the final E changes by
    half as much the second time (measured 0.496; 0.63 from 0.1 down, before the asymptotic
    regime), the first order of forward Euler in the substep."""
    finals = []
    for safety in (0.05, 0.025, 0.0125):
        cfg = explicit("rad_diffusion", safety=safety)
        cfg.time.t_end = cfg.time.t_end / 4
        cfg.time.dt_output = cfg.time.t_end
        out = tmp_path / str(safety)
        driver.run(cfg, out)
        p = read_snapshot(find_snapshots(out, cfg.name)[-1]).particles
        finals.append((p.rho * p.xi)[np.argsort(p.iorig)])
    d1 = np.max(np.abs(finals[1] - finals[0]))
    d2 = np.max(np.abs(finals[2] - finals[1]))
    assert 0.4 < d2 / d1 < 0.6


def test_exchange_follows_the_ode(tmp_path, monkeypatch):
    """``rad_equilibration`` (cooling, 6^3): uniform gas has no diffusion, so each step is one
    substep whose exchange is the backward Euler of the implicit update, solved here particle
    by particle (Newton on WBM05's quartic): T_gas within 0.65 % of the problem's reference
    ODE (scipy Radau) at every step, the implicit update's figure
    (tests/test_radiation_runs.py), and the total energy conserved."""
    from starsph.problems import rad_equilibration
    monkeypatch.setattr(rad_equilibration, "report", lambda run_dir, cfg: [])
    cfg = explicit("rad_equilibration")
    cfg.problem.resolution = 6
    driver.run(cfg, tmp_path)
    t, T, _ = rad_equilibration.run_temperatures(tmp_path, cfg)
    assert t.size > 300
    err = np.abs(T[1:] / rad_equilibration.ode_solution(cfg, t[1:]) - 1.0)
    assert err.max() < 6.5e-3
    ev = read_ev(tmp_path / f"{cfg.name}01.ev")
    assert np.all(ev["radpicard"][1:] == 1)
    assert np.allclose(ev["etot"], ev["etot"][0], rtol=1e-12)


def test_too_many_substeps_stop_the_run(tmp_path):
    """A step longer than max_substeps substeps stops the run with a message naming the key,
    and the last good snapshot stays."""
    cfg = explicit("rad_diffusion", max_substeps=1, safety=0.01)
    with pytest.raises(SimulationError) as err:
        driver.run(cfg, tmp_path)
    msg = str(err.value)
    assert "radiation.explicit.max_substeps" in msg and "radiation.mode implicit" in msg
    assert [p.name for p in find_snapshots(tmp_path, cfg.name)] == ["rad_diffusion_00000.h5"]
