"""The star-forming cloud with radiation (issue 10): problem cloud with the ideal gas and
implicit FLD (Price & Bate 2009, MNRAS 398, 33; Whitehouse & Bate 2006, MNRAS 367, 32) in its
medium, which is the radiation boundary (E held at a (10 K)^4).

The long run and the figure T(rho) against the barotropic EOS are in docs/radiation.md
(tools/rad_cloud_temperature.py); here a 400-particle cloud collapses to 6e-14 g/cm3 in
about 20 s on one core."""
from __future__ import annotations

import astropy.constants as ac
import numpy as np
import pytest

from starsph import driver
from starsph.config import ConfigError, default_config
from starsph.config.schema import RunConfig
from starsph.config.yamlio import apply_override
from starsph.io import find_snapshots, load_snapshot, read_ev

A_RAD = (4 * ac.sigma_sb / ac.c).cgs.value
K_B, M_P = ac.k_B.cgs.value, ac.m_p.cgs.value

RADIATION_CLOUD = ("mhd.enabled=false", "problem.mass_to_flux=null", "eos.type=adiabatic",
                   "eos.gamma=1.4", "radiation.enabled=true", "radiation.boundary.type=medium",
                   "radiation.dt_exchange=0.1", "radiation.nonlinear.rtol=1e-6",
                   "output.progress=false")


def cloud_config(*sets) -> RunConfig:
    data = default_config("cloud").model_dump(mode="json")
    for item in RADIATION_CLOUD + sets:
        apply_override(data, item)
    return RunConfig.model_validate(data)


def test_ideal_gas_cloud_starts_at_10_K_and_its_medium_in_pressure_balance():
    """eos.type adiabatic: u = c_v T with T = problem.temperature (10 K by default) and
    c_v = k_B / ((gamma - 1) mu m_H), mu = eos.mu (2.381 when null); the medium is hotter by the density
    contrast, so P = rho k_B T / (mu m_H) is the same (to round-off); an rms Mach number is
    in units of that isothermal sound speed."""
    cfg = cloud_config("problem.n=300", "sinks.enabled=false",
                       "problem.turbulence.virial_ratio=null", "problem.turbulence.rms_mach=2.0")
    sim = driver.new_simulation(cfg)
    p, units = sim.state.particles, cfg.units.code_units()
    cloud = p.iorig < sim.state.header["n_cloud"]
    mu = cfg.eos.resolved_mu
    c_v = K_B / (0.4 * mu * M_P)                                          # erg/g/K
    T = p.u * units.uergg / c_v
    assert np.allclose(T[cloud], 10.0, rtol=1e-12)
    assert np.allclose(T[~cloud], 10.0 * cfg.problem.medium.density_contrast, rtol=1e-12)
    cs = np.sqrt(K_B * 10.0 / (mu * M_P)) / units.uvel
    v2 = np.sum(p.m[cloud] * np.sum(p.vxyz[:, cloud] ** 2, axis=0)) / np.sum(p.m[cloud])
    assert np.sqrt(v2) / cs == pytest.approx(2.0, rel=1e-10)
    hot = cloud_config("problem.n=300", "sinks.enabled=false", "problem.temperature=20 K")
    p2 = driver.new_simulation(hot).state.particles
    assert np.allclose(p2.u, 2.0 * p.u, rtol=1e-12)


def test_problem_temperature_is_refused_with_the_barotropic_eos():
    data = default_config("cloud").model_dump(mode="json")
    apply_override(data, "problem.temperature=20 K")
    with pytest.raises((ConfigError, ValueError), match="problem.temperature is only used when "
                                                       "eos.type is adiabatic"):
        RunConfig.model_validate(data)


@pytest.fixture(scope="module")
def collapse(tmp_path_factory):
    """400 cloud particles (+ 240 in the medium), no sinks, to 0.1185 Myr (1.4 t_ff)."""
    cfg = cloud_config("name=rc", "problem.n=400", "sinks.enabled=false",
                       "time.t_end=0.1185 Myr", "time.dt_output=0.1185 Myr")
    out = tmp_path_factory.mktemp("radcloud")
    driver.run(cfg, out, progress=False)
    return cfg, out


def test_radiation_cloud_collapse_heats_the_dense_gas_only(collapse):
    """The collapse to rho_max = 6.5e-14 g/cm3 through 279 implicit updates: the 12 cloud
    particles above 3e-14 g/cm3 are at 26.4 to 27.5 K (the barotropic phantom_ieos8 law,
    isothermal to 1e-14 g/cm3 then T ~ rho^0.4, gives 21 K at 6.5e-14); the cloud's gas
    below 1e-17 g/cm3 has a median of 10.17 K and a maximum of 10.8 K.  Asserted: every
    cloud particle above 3e-14 g/cm3 above 20 K, the median below 1e-17 g/cm3 within 0.3 K
    and every particle there within 1.5 K of 10 K.  The medium (the radiation boundary)
    keeps its warm gas, 300 K at the start, for pressure balance: its median is 275 K at the
    end; asserted above 100 K (it would be 10 K had the update cooled it)."""
    cfg, out = collapse
    s = load_snapshot(find_snapshots(out, cfg.name)[-1])
    rho = np.asarray(s["rho"]) * s.units.udens
    T = np.asarray(s["temperature"])
    cloud = np.asarray(s["iorig"]) < s.header["n_cloud"]
    dense = cloud & (rho > 3e-14)
    diffuse = cloud & (rho < 1e-17)
    assert np.count_nonzero(dense) >= 3 and np.count_nonzero(diffuse) >= 50
    assert T[dense].min() > 20.0, (rho[dense], T[dense])
    assert abs(np.median(T[diffuse]) - 10.0) < 0.3 and np.all(np.abs(T[diffuse] - 10.0) < 1.5)
    assert np.median(T[~cloud]) > 100.0


def test_radiation_cloud_energy_budget_closes(collapse):
    """ebudget (etot + eaccreted + edissip + eboundary) against its first row, relative to
    the scale max(|E_pot|, E_kin + E_th + E_rad) of the run: measured 1.6e-5 at worst
    (etot itself falls by 788 code units, 0.34 of the scale, into the boundary); asserted
    < 1e-4.  The radiation starts at a (10 K)^4 everywhere (the cloud at its gas
    temperature, the medium at the boundary's): erad(0) = sum m a (10 K)^4 / rho to the .ev
    file's 11 digits.  Every update converged (radpicard > 0 in every row after the
    first)."""
    cfg, out = collapse
    ev = read_ev(out / f"{cfg.name}01.ev")
    scale = np.max(np.maximum(np.abs(ev["epot"]), ev["ekin"] + ev["etherm"] + ev["erad"]))
    budget = np.abs(ev["ebudget"] - ev["ebudget"][0]) / scale
    assert budget.max() < 1e-4, budget.max()
    assert (ev["etot"][0] - ev["etot"][-1]) / scale > 0.1
    first = load_snapshot(find_snapshots(out, cfg.name)[0])
    u = first.units
    erad0 = np.sum(first["m"] * u.umass * A_RAD * 1e4 / (first["rho"] * u.udens))   # erg
    assert ev["erad"][0] * u.umass * u.uergg == pytest.approx(erad0, rel=1e-10)
    assert np.all(ev["radpicard"][1:] > 0)


def test_accreted_gas_takes_its_radiation_energy_out_of_the_budget():
    """Gas removed into a sink leaves erad = sum m xi, so the booked energy of the removed
    particles includes m xi (before, it did not, and a radiation run's ebudget moved by the
    accreted m xi): the difference with xi set to zero is sum m xi to round-off."""
    cfg = cloud_config("problem.n=400", "sinks.r_acc=200 au")
    sim = driver.new_simulation(cfg)
    sim.initialise()
    p = sim.state.particles
    idx = np.argsort(p.rho)[-5:]
    with_xi = sim.sinks.removed_energy(idx)
    xi = p.xi.copy()
    p.xi[:] = 0.0
    without = sim.sinks.removed_energy(idx)
    p.xi[:] = xi
    assert with_xi - without == pytest.approx(float(np.sum(p.m[idx] * xi[idx])), rel=1e-10)


def test_next_step_uses_the_sound_speed_after_the_update():
    """rad_equilibration_heating (6^3, static gas at 1e2 erg/cm3 in E = 1e12 erg/cm3) with
    global steps and no exchange limit: the first update heats the gas so that c_s grows 837
    times.  The next step must be the Courant step of the heated gas: dt_next after the step
    equals that of a fresh evaluation of the post-update state to 1e-12 (before the fix it
    was the cold gas's step, 837 times longer)."""
    cfg = default_config("rad_equilibration_heating")
    cfg.problem.resolution = 6
    cfg.output.progress = False
    cfg.radiation.dt_exchange = None
    cfg.time.individual = False
    sim = driver.new_simulation(cfg)
    sim.initialise()
    p = sim.state.particles
    dt0, cs0 = sim.state.dt_next, p.cs.copy()
    sim.step(dt0)
    after = sim.state.dt_next
    assert np.min(p.cs / cs0) > 100.0
    sim.derivatives(0.0)
    assert after == pytest.approx(sim.state.dt_next, rel=1e-12)
    assert after < dt0 / 100.0


def test_gas_without_a_temperature_is_refused_by_name(monkeypatch):
    """Initial conditions with u = 0 (a cloud built before problem.temperature existed had
    u = 1.5 polyk = 0 with the adiabatic EOS) stop with a message naming the cause instead of
    PETSc's DIVERGED_NANORINF after the first update."""
    from starsph.integrate import SimulationError
    from starsph.problems import cloud
    monkeypatch.setattr(cloud, "isothermal_cs2", lambda prob, phys, units: 0.0)
    sim = driver.new_simulation(cloud_config("problem.n=400", "sinks.enabled=false"))
    with pytest.raises(SimulationError, match="start with u <= 0"):
        sim.initialise()
