"""One interface for every equation of state (starsph.eos, issue 9): each EOS a run can choose
answers P, c_s, T, the internal energy and the work energy the same way, checked against the
gas laws with astropy's constants and against the first law du = (P/rho^2) drho; the ideal gas
adds c_v and u(T), and it is the gas of the radiation."""
from __future__ import annotations

import astropy.constants as ac
import numpy as np
import pytest

from starsph import driver
from starsph.config import default_config
from starsph.config.schema import RunConfig
from starsph.config.yamlio import apply_override
from starsph.eos import EquationOfState, IdealGas, Isothermal, Barotropic
from starsph.physics import Physics

K_B, M_P = ac.k_B.cgs.value, ac.m_p.cgs.value


def config(problem, *sets) -> RunConfig:
    data = default_config(problem).model_dump(mode="json")
    for item in sets:
        apply_override(data, item)
    return RunConfig.model_validate(data)


CASES = {
    "isothermal": ("uniform_box", "eos.type=isothermal", "eos.cs=0.5"),
    "adiabatic": ("uniform_box", "eos.type=adiabatic", "eos.cs=null"),
    "barotropic": ("cloud",),
}


@pytest.fixture(params=sorted(CASES))
def run_eos(request):
    cfg = config(*CASES[request.param])
    return request.param, cfg, Physics.from_config(cfg)


def test_each_eos_type_is_one_class_behind_the_interface(run_eos):
    name, cfg, phys = run_eos
    expected = {"isothermal": Isothermal, "adiabatic": IdealGas, "barotropic": Barotropic}[name]
    assert isinstance(phys.eos, expected) and isinstance(phys.eos, EquationOfState)
    assert phys.eos.ieos == phys.ieos
    assert phys.evolve_u == (name == "adiabatic")
    assert phys.eos.mu == cfg.eos.resolved_mu
    assert phys.eos.uergg == cfg.units.code_units().uergg


def test_pressure_sound_speed_and_temperature_follow_the_gas_law(run_eos):
    """update() fills P and c_s; T = mu m_H P / (rho k_B) (astropy's k_B and m_p) for every
    EOS, which for the ideal gas is also u/c_v."""
    name, cfg, phys = run_eos
    units = cfg.units.code_units()
    rho = np.geomspace(1e-22, 1e-10, 25) / units.udens
    u = np.linspace(0.5, 3.0, rho.size)
    pressure, cs = np.empty_like(rho), np.empty_like(rho)
    phys.eos.update(rho, u, pressure, cs)
    if name == "isothermal":
        np.testing.assert_array_equal(pressure, phys.polyk * rho)
        np.testing.assert_allclose(cs, np.sqrt(phys.polyk), rtol=1e-15)
    elif name == "adiabatic":
        np.testing.assert_allclose(pressure, (phys.gamma - 1.0) * rho * u, rtol=1e-15)
        np.testing.assert_allclose(cs, np.sqrt(phys.gamma * pressure / rho), rtol=1e-15)
    else:
        p_table, c_table = cfg.barotropic_table().evaluate(rho)
        np.testing.assert_array_equal(pressure, p_table)
        np.testing.assert_array_equal(cs, c_table)
    T = phys.eos.temperature(rho, u, pressure)
    mu = cfg.eos.resolved_mu
    np.testing.assert_allclose(T, mu * M_P * (pressure / rho) * units.uergg / K_B, rtol=1e-12)


def test_internal_and_work_energy_of_each_eos(run_eos):
    """The internal energy of the current state: u (ideal gas), (3/2) P/rho (isothermal),
    (P/rho)/(gamma - 1) on a barotropic piece with gamma > 1.  The work energy obeys the first
    law at constant entropy, d u_work/d rho = P/rho^2 (centred differences), or is u."""
    name, cfg, phys = run_eos
    units = cfg.units.code_units()
    rho = np.geomspace(1e-20, 1e-11, 38) / units.udens       # none on a break
    u = np.full(rho.size, 1.7)
    pressure, cs = np.empty_like(rho), np.empty_like(rho)
    phys.eos.update(rho, u, pressure, cs)
    internal = phys.eos.internal_energy(rho, u, pressure)
    if name == "adiabatic":
        np.testing.assert_array_equal(internal, u)
        np.testing.assert_array_equal(phys.eos.work_energy(rho, u), u)
        return
    if name == "isothermal":
        np.testing.assert_allclose(internal, 1.5 * pressure / rho, rtol=1e-15)
    else:
        stiff = rho * units.udens >= 1e-14         # the gamma = 1.4 piece of phantom_ieos8
        assert stiff.any() and (~stiff).any()
        np.testing.assert_allclose(internal[stiff], pressure[stiff] / rho[stiff] / 0.4,
                                   rtol=1e-14)
        np.testing.assert_allclose(internal[~stiff], 1.5 * pressure[~stiff] / rho[~stiff],
                                   rtol=1e-14)
    eps = 1e-6
    dudrho = ((phys.eos.work_energy(rho * (1 + eps), u) - phys.eos.work_energy(rho * (1 - eps), u))
              / (2 * eps * rho))
    breaks = phys.eos.rho_breaks[1:] if name == "barotropic" else np.zeros(0)
    away = np.all(np.abs(np.log(rho[:, None] / breaks[None, :])) > 1e-4, axis=1)
    np.testing.assert_allclose(dudrho[away], pressure[away] / rho[away] ** 2, rtol=1e-7)


def test_eos_mu_sets_the_ideal_gas_c_v_and_the_cloud_starts_at_10_K():
    """eos.mu is the mean molecular weight of every EOS: for the ideal gas it sets
    c_v = k_B / ((gamma - 1) mu m_H), and the adiabatic cloud starts at T = 10 K through it."""
    for mu in (None, 2.0):
        sets = ("eos.type=adiabatic", "eos.gamma=1.4", "mhd.enabled=false",
                "problem.mass_to_flux=null", "problem.n=300", "sinks.enabled=false",
                "output.progress=false") + (() if mu is None else (f"eos.mu={mu}",))
        cfg = config("cloud", *sets)
        sim = driver.new_simulation(cfg)
        eos, units = sim.phys.eos, cfg.units.code_units()
        want_mu = 2.381 if mu is None else mu
        assert eos.c_v * units.uergg == pytest.approx(K_B / (0.4 * want_mu * M_P), rel=1e-12)
        p = sim.state.particles
        cloud = p.iorig < sim.state.header["n_cloud"]
        np.testing.assert_allclose(eos.temperature(p.rho, p.u, p.pressure)[cloud], 10.0,
                                   rtol=1e-12)


def test_the_radiation_gas_is_the_run_eos():
    cfg = config("rad_equilibration")
    sim = driver.new_simulation(cfg)
    assert cfg.eos.mu == 0.6
    assert sim.radiation.setup.gas.c_v == sim.phys.eos.c_v
    assert sim.radiation.setup.gas.mu == sim.phys.eos.mu == 0.6


def test_configs_of_older_versions_move_radiation_mu_to_eos_mu():
    """Before eos.mu served every EOS, radiation.mu was the ideal gas's, and every stored
    config (snapshots, campaign members) has it, at 2.381 when radiation was off: such a
    config loads, its radiation.mu read as eos.mu where radiation was on and dropped where it
    was off; a radiation.mu that contradicts eos.mu is refused, naming both."""
    old = default_config("rad_equilibration").model_dump(mode="json")
    old["eos"]["mu"] = None
    old["radiation"]["mu"] = 0.6
    assert RunConfig.model_validate(old).eos.mu == 0.6
    assert old["radiation"]["mu"] == 0.6                 # the caller's data is left alone
    baro = default_config("cloud").model_dump(mode="json")
    baro["radiation"]["mu"] = 2.381
    cfg = RunConfig.model_validate(baro)
    assert cfg.eos.mu is None and cfg.eos.resolved_mu == cfg.barotropic_table().mu
    old["eos"]["mu"] = 1.0
    with pytest.raises(ValueError, match=r"radiation.mu \(0.6\) and eos.mu \(1.0\) disagree"):
        RunConfig.model_validate(old)
