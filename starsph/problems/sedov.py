"""Sedov-Taylor blast wave in a periodic box (Sedov 1959; Price et al. 2018 section 5.1.3).

Energy ``E_blast`` is deposited as heat with cubic-spline weights among the particles within
``r_blast_cells`` lattice spacings of the centre; the shock radius follows
R_s = xi0 (E t^2 / rho0)^(1/5) (xi0 = 1.15167 for gamma = 5/3, the classical value, from
:func:`starsph.exact.sedov.sedov_xi0`).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..ics.lattice import cube_lattice
from ..particles import ParticleSet
from ._report import last_snapshot, pyplot
from ..state import Box, SimState


def initial_conditions(cfg, phys) -> SimState:
    prob = cfg.problem
    half = 0.5 * prob.box_size
    xyz = cube_lattice(prob.lattice, prob.box_size, prob.resolution)
    n = xyz.shape[1]
    mass = prob.rho0 * prob.box_size**3 / n
    dx = prob.box_size / n ** (1.0 / 3.0)
    p = ParticleSet.from_arrays(xyz, mass, phys.hfact * dx)
    r = np.sqrt(np.sum(xyz**2, axis=0))
    r_blast = prob.r_blast_cells * dx
    q = 2.0 * r / r_blast
    weight = np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    if weight.sum() == 0:
        weight[np.argmin(r)] = 1.0
    u_ambient = prob.P0 / ((phys.gamma - 1.0) * prob.rho0)
    p.u[:] = u_ambient + prob.E_blast * weight / (mass * weight.sum())
    return SimState(particles=p, box=Box((-half,) * 3, (half,) * 3))


def radial_profile(snap, nbins=60, rmax=None):
    """Mass-weighted mean density in spherical shells around the centre."""
    r = np.sqrt(np.sum(snap["xyz"] ** 2, axis=1))
    rmax = rmax or 0.5 * float(np.min(snap.box.size))
    edges = np.linspace(0.0, rmax, nbins + 1)
    idx = np.digitize(r, edges) - 1
    ok = (idx >= 0) & (idx < nbins)
    counts = np.bincount(idx[ok], minlength=nbins)
    rho_sum = np.bincount(idx[ok], weights=snap["rho"][ok], minlength=nbins)
    centres = 0.5 * (edges[1:] + edges[:-1])
    with np.errstate(invalid="ignore"):
        return centres, np.where(counts > 0, rho_sum / np.maximum(counts, 1), np.nan)


def shock_radius(snap, nbins=60):
    """Radius of the peak of the shell-averaged density."""
    centres, rho = radial_profile(snap, nbins)
    return float(centres[np.nanargmax(rho)])


def report(run_dir, cfg) -> list:
    plt = pyplot()

    from ..exact import sedov
    snap = last_snapshot(run_dir, cfg)
    if snap is None:
        return []
    prob = cfg.problem
    r = np.sqrt(np.sum(snap["xyz"] ** 2, axis=1))
    rr = np.linspace(1e-3, 0.5 * prob.box_size, 500)
    rho_ex, _, _ = sedov.profile(rr, snap.time, prob.E_blast, prob.rho0, cfg.eos.gamma)
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    ax.plot(r, snap["rho"], ".", ms=1, alpha=0.3, label="starsph particles")
    centres, prof = radial_profile(snap)
    ax.plot(centres, prof, "o-", ms=3, color="tab:orange", label="shell average")
    ax.plot(rr, rho_ex, "k-", lw=1, label="Sedov-Taylor")
    ax.set_xlabel("r")
    ax.set_ylabel(r"$\rho$")
    ax.set_title(f"Sedov blast, t = {snap.time:.3f}, N = {snap.n}: "
                 f"R_s = {shock_radius(snap):.3f} (exact {sedov.shock_radius(snap.time, prob.E_blast, prob.rho0, cfg.eos.gamma):.3f})")
    ax.legend()
    out = Path(run_dir) / f"{cfg.name}_radial.png"
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return [out]
