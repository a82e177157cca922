"""Diffusion of a Gaussian pulse of radiation energy in a static, optically thick, uniform
periodic box (the analytic solution of dE/dt = D lap E with D = c / (3 kappa rho), the
optically thick limit lambda = 1/3 of flux-limited diffusion; e.g. Whitehouse & Bate 2004,
MNRAS 350, 1078, section 2).

E0 [1 + A exp(-r^2 / 2 sigma0^2)] becomes E0 [1 + A (sigma0/sigma)^3 exp(-r^2 / 2 sigma^2)]
with sigma^2 = sigma0^2 + 2 D t, summed over the 27 nearest periodic images (sigma0 <= box/4,
so farther images are below 1e-17 of the peak).  The comparison uses m xi per particle volume
V/N (the radiation energy per particle over its share of the box), which follows that
solution exactly as the SPH operator does (uniform SPH density: xi obeys the same linear
equation as E), independent of the 0.1 % by which the lattice's SPH density exceeds M/V.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import constants
from ..config import DENSITY, LENGTH, to_code
from ..ics.lattice import cube_lattice
from ..particles import ParticleSet
from ..state import Box, SimState
from ._report import pyplot, run_snapshots


def _temperature(q) -> float:
    return float(getattr(q, "value", q))


def parameters(cfg) -> dict:
    """side (code), E0 (code energy density), D (code), sigma0 (code length), A."""
    prob, units = cfg.problem, cfg.units.code_units()
    side = to_code(prob.box_size, units, LENGTH)
    rho = to_code(prob.rho, units, DENSITY)
    kappa = float(to_code(cfg.radiation.opacity.kappa, units, (2, -1, 0)))
    e_unit = units.umass / (units.udist * units.utime ** 2)
    E0 = constants.a_rad * _temperature(prob.temperature) ** 4 / e_unit
    c = constants.c / units.uvel
    return {"side": side, "rho": rho, "E0": E0, "D": c / (3.0 * kappa * rho),
            "sigma0": prob.sigma0 * side, "A": prob.amplitude}


def exact_energy_density(cfg, xyz, t):
    """The analytic E at positions ``xyz`` (3, N) and time ``t`` (code units)."""
    q = parameters(cfg)
    var = q["sigma0"] ** 2 + 2.0 * q["D"] * t
    total = np.zeros(xyz.shape[1])
    for shift in np.ndindex(3, 3, 3):
        d = xyz - (q["side"] * (np.array(shift) - 1.0))[:, None]
        total += np.exp(-0.5 * np.sum(d * d, axis=0) / var)
    return q["E0"] * (1.0 + q["A"] * (q["sigma0"] ** 2 / var) ** 1.5 * total)


def initial_conditions(cfg, phys) -> SimState:
    q = parameters(cfg)
    xyz = cube_lattice("cubic", q["side"], cfg.problem.resolution)
    n = xyz.shape[1]
    p = ParticleSet.from_arrays(xyz, q["rho"] * q["side"] ** 3 / n,
                                phys.hfact * q["side"] / n ** (1.0 / 3.0),
                                features=("radiation",))
    E = exact_energy_density(cfg, xyz, 0.0)
    p.xi[:] = E / q["rho"]
    setup = phys.radiation
    p.u[:] = setup.gas.u_of_temperature((E / setup.a_rad) ** 0.25)          # gas at the radiation's T
    half = 0.5 * q["side"]
    return SimState(particles=p, box=Box((-half,) * 3, (half,) * 3))


def pulse_error(cfg, snap) -> float:
    """L1 error of m xi / (V/N) against the analytic E, relative to the pulse's peak at that
    time, A E0 (sigma0/sigma)^3."""
    q = parameters(cfg)
    p = snap.particles
    E = p.m * p.xi / (q["side"] ** 3 / p.n)
    var = q["sigma0"] ** 2 + 2.0 * q["D"] * snap.time
    peak = q["A"] * q["E0"] * (q["sigma0"] ** 2 / var) ** 1.5
    return float(np.mean(np.abs(E - exact_energy_density(cfg, p.xyz, snap.time))) / peak)


def report(run_dir, cfg) -> list:
    """E against radius at each snapshot, with the analytic solution."""
    from ..io.snapshot import read_snapshot
    plt = pyplot()
    snaps = run_snapshots(run_dir, cfg)
    if not snaps:
        return []
    q = parameters(cfg)
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    rr = np.linspace(0.0, 0.5 * q["side"], 300)
    line = np.zeros((3, rr.size))
    line[0] = rr
    errors = []
    for k, path in enumerate(snaps):
        snap = read_snapshot(path)
        p = snap.particles
        r = np.sqrt(np.sum(p.xyz ** 2, axis=0))
        colour = f"C{k % 10}"
        ax.plot(r / q["side"], p.m * p.xi / (q["side"] ** 3 / p.n) / q["E0"], ".", ms=1.5,
                color=colour, alpha=0.5)
        ax.plot(rr / q["side"], exact_energy_density(cfg, line, snap.time) / q["E0"], "-",
                lw=1, color=colour, label=f"t = {snap.time / snaps_t_end(cfg):.2f} t_end")
        errors.append(pulse_error(cfg, snap))
    ax.set_xlabel("r / box side (along x for the lines)")
    ax.set_ylabel("E / E0")
    ax.set_title(f"Gaussian pulse, N = {p.n}: L1 error / peak at the end = {errors[-1]:.2g}",
                 fontsize=9)
    ax.legend(fontsize=8)
    out = Path(run_dir) / f"{cfg.name}_pulse.png"
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return [out]


def snaps_t_end(cfg) -> float:
    from ..config import TIME
    return to_code(cfg.time.t_end, cfg.units.code_units(), TIME)
