"""Gas-radiation thermal equilibration (Turner & Stone 2001, ApJS 135, 95, section 4.1).

A static, uniform periodic box: with E uniform there is no diffusion, and every particle
follows the exchange alone,

    de/dt = c kappa_P rho (E - a T^4),   dE/dt = -de/dt,   e = rho c_v T,

until a T^4 = E with e + E conserved.  :func:`ode_solution` integrates it (scipy's Radau
at rtol 1e-12), in cgs; the report draws the run's gas and radiation temperatures against it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import constants
from ..config import DENSITY, LENGTH, PRESSURE, to_code
from ..ics.lattice import cube_lattice
from ..particles import ParticleSet
from ..state import Box, SimState
from ._report import pyplot


def initial_conditions(cfg, phys) -> SimState:
    prob, units = cfg.problem, cfg.units.code_units()
    side = to_code(prob.box_size, units, LENGTH)
    rho = to_code(prob.rho, units, DENSITY)
    xyz = cube_lattice("cubic", side, prob.resolution)
    n = xyz.shape[1]
    p = ParticleSet.from_arrays(xyz, rho * side ** 3 / n, phys.hfact * side / n ** (1.0 / 3.0),
                                features=("radiation",))
    p.u[:] = to_code(prob.e_gas, units, PRESSURE) / rho
    p.xi[:] = to_code(prob.E_rad, units, PRESSURE) / rho
    half = 0.5 * side
    return SimState(particles=p, box=Box((-half,) * 3, (half,) * 3))


def cgs_parameters(cfg) -> dict:
    """rho, kappa, c_v, e_gas, E_rad (cgs) of the run's problem and radiation sections."""
    units = cfg.units.code_units()
    rad = cfg.radiation
    kappa = float(to_code(rad.opacity.kappa, units, (2, -1, 0)) * units.udist ** 2 / units.umass)
    e_unit = units.umass / (units.udist * units.utime ** 2)
    return {"rho": to_code(cfg.problem.rho, units, DENSITY) * units.udens, "kappa": kappa,
            "c_v": constants.k_B / ((cfg.eos.gamma - 1.0) * cfg.eos.resolved_mu * constants.m_H),
            "e_gas": to_code(cfg.problem.e_gas, units, PRESSURE) * e_unit,
            "E_rad": to_code(cfg.problem.E_rad, units, PRESSURE) * e_unit}


def ode_solution(cfg, t_cgs):
    """Gas temperature T(t) (K) of the exchange ODE at the times ``t_cgs`` (s, increasing)."""
    from scipy.integrate import solve_ivp
    q = cgs_parameters(cfg)
    rho, kappa, cv, a, c = q["rho"], q["kappa"], q["c_v"], constants.a_rad, constants.c

    def rhs(t, y):
        s = c * kappa * rho * (y[1] - a * (y[0] / (rho * cv)) ** 4)
        return [s, -s]
    t_cgs = np.asarray(t_cgs, np.float64)
    sol = solve_ivp(rhs, (0.0, float(t_cgs[-1])), [q["e_gas"], q["E_rad"]], method="Radau",
                    t_eval=t_cgs, rtol=1e-12, atol=[1e-14 * max(q["e_gas"], 1e-300),
                                                    1e-14 * q["E_rad"]])
    if not sol.success:
        raise RuntimeError(f"rad_equilibration: the reference ODE failed: {sol.message}")
    return sol.y[0] / (rho * cv)


def equilibrium_temperature(cfg) -> float:
    """T with a T^4 + rho c_v T = e_gas + E_rad (energy conservation), by bisection in log T."""
    q = cgs_parameters(cfg)
    total, a, rc = q["e_gas"] + q["E_rad"], constants.a_rad, q["rho"] * q["c_v"]
    lo, hi = 1e-3, (total / a) ** 0.25 * 1.01
    for _ in range(200):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if a * mid ** 4 + rc * mid < total else (lo, mid)
    return float(np.sqrt(lo * hi))


def run_temperatures(run_dir, cfg):
    """(t in s, T_gas in K, T_rad in K) of every .ev row: uniform gas, so
    T_gas = etherm / (M c_v) and a T_rad^4 = erad / V."""
    from ..io.evfile import read_ev
    units = cfg.units.code_units()
    ev = read_ev(Path(run_dir) / f"{cfg.name}01.ev")
    q = cgs_parameters(cfg)
    side = to_code(cfg.problem.box_size, units, LENGTH) * units.udist
    mass = q["rho"] * side ** 3
    e_code = units.umass * units.udist ** 2 / units.utime ** 2            # erg
    T_gas = np.asarray(ev["etherm"]) * e_code / (mass * q["c_v"])
    T_rad = (np.asarray(ev["erad"]) * e_code / side ** 3 / constants.a_rad) ** 0.25
    return np.asarray(ev["time"]) * units.utime, T_gas, T_rad


def report(run_dir, cfg) -> list:
    """Gas and radiation temperature against time, with the ODE solution and the
    equilibrium of energy balance."""
    plt = pyplot()
    t, T_gas, T_rad = run_temperatures(run_dir, cfg)
    keep = t > 0
    if not np.any(keep):
        return []
    tt = np.logspace(np.log10(t[keep][0]) - 1, np.log10(t[-1]), 200)
    both = np.union1d(tt, t[keep])
    T_both = ode_solution(cfg, both)
    T_ode, T_ode_at = np.interp(tt, both, T_both), np.interp(t[keep], both, T_both)
    err = float(np.max(np.abs(T_gas[keep] / T_ode_at - 1.0)))
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    ax.loglog(tt, T_ode, "k-", lw=1, label="ODE de/dt = c κ ρ (E − aT⁴)")
    ax.loglog(t[keep], T_gas[keep], "o", ms=2.5, color="tab:red", label="starsph T_gas (.ev rows)")
    ax.loglog(t[keep], T_rad[keep], "s", ms=2, color="tab:blue", label="starsph T_rad")
    ax.axhline(equilibrium_temperature(cfg), color="grey", ls=":", label="equilibrium")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("T [K]")
    ax.set_title(f"Turner & Stone (2001) equilibration: max |T/T_ode - 1| = {err:.2g}",
                 fontsize=9)
    ax.legend(fontsize=8)
    out = Path(run_dir) / f"{cfg.name}_temperature.png"
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return [out]
