"""Evrard (1988) collapse of a cold gas sphere: a test of self-gravity with hydrodynamics.

rho(r) = M/(2 pi R^2 r) (M(r) = M r^2/R^2), u = 0.05 GM/R, at rest, gamma = 5/3, G = M = R = 1.
The energies against time are compared with a 1D spherical Lagrangian solution computed for
starsph: a von Neumann-Richtmyer scheme with the enclosed mass's gravity, artificial viscosity
q = rho (2 du^2 - 0.5 c_s du) and 1200 log-spaced shells, which keeps the total energy to
7e-4 by t = 3; resolutions of 300-2000 shells agree to a few per cent up to the bounce
(t ~ 1.1) and by up to ~30 % after it (docs/validation.md).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..ics.sphere import uniform_sphere
from ..particles import ParticleSet
from ..state import SimState
from ._report import pyplot

# t, E_kin, E_th, E_pot of the 1200-shell 1D solution (see the module docstring)
REFERENCE = np.array([
    (0.0, 0.000, 0.050, -0.667), (0.2, 0.017, 0.051, -0.685), (0.4, 0.075, 0.060, -0.752),
    (0.6, 0.207, 0.120, -0.944), (0.7, 0.308, 0.231, -1.156), (0.8, 0.407, 0.464, -1.487),
    (0.9, 0.432, 0.903, -1.952), (1.0, 0.254, 1.551, -2.421), (1.1, 0.108, 1.689, -2.413),
    (1.2, 0.111, 1.381, -2.108), (1.3, 0.174, 1.051, -1.842)])


def initial_conditions(cfg, phys) -> SimState:
    prob = cfg.problem
    if prob.placement == "lattice":
        xyz = uniform_sphere(prob.n, 1.0, 1.0, placement="lattice").xyz
    else:
        xyz = uniform_sphere(prob.n, 1.0, 1.0, placement="random", seed=prob.seed).xyz
    r = np.sqrt(np.sum(xyz**2, axis=0))
    r_max = r.max()
    # M(r) ~ r^3 for the uniform ball; stretch to M(r) ~ r^2: r -> r^(3/2) (in units of r_max)
    scale = np.where(r > 0, (r / r_max) ** 0.5, 1.0)
    xyz = xyz / r_max * scale
    n = xyz.shape[1]
    rnew = np.maximum(np.sqrt(np.sum(xyz**2, axis=0)), 0.5 / n ** (1 / 3))
    rho = 1.0 / (2.0 * math.pi * rnew)
    mass = 1.0 / n
    p = ParticleSet.from_arrays(xyz, mass, phys.hfact * (mass / rho) ** (1.0 / 3.0),
                                features=("gravity",))
    p.u[:] = prob.u0
    return SimState(particles=p, box=None)


def report(run_dir, cfg) -> list:
    """Kinetic, thermal, potential and total energy against the 1D reference."""
    from ..io.evfile import read_ev
    ev_path = Path(run_dir) / f"{cfg.name}01.ev"
    if not ev_path.exists():
        return []
    ev = read_ev(ev_path)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    for key, col, label in (("ekin", "tab:blue", "kinetic"), ("etherm", "tab:red", "thermal"),
                            ("epot", "tab:green", "potential"), ("etot", "k", "total")):
        ax.plot(ev["time"], ev[key], color=col, label=f"{label} (starsph)")
    ref = REFERENCE
    for k, col in ((1, "tab:blue"), (2, "tab:red"), (3, "tab:green")):
        ax.plot(ref[:, 0], ref[:, k], "o", ms=4, mfc="none", color=col)
    ax.plot(ref[:, 0], ref[:, 1:].sum(axis=1), "o", ms=4, mfc="none", color="k",
            label="1D Lagrangian reference")
    ax.set_xlabel("t")
    ax.set_ylabel("energy")
    ax.legend(fontsize=8)
    n = int(cfg.problem.n)
    ax.set_title(f"Evrard collapse, N = {n}")
    out = Path(run_dir) / f"{cfg.name}_energies.png"
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return [out]
