"""Kelvin-Helmholtz instability with the smooth initial conditions of McNally, Lyra & Passy
(2012, ApJS 201, 18, eqs. 1-4), in a thin periodic 3D slab of ``layers`` lattice cells.

Equal-mass particles: a uniform lattice in (x, s, z) is stretched along y so that the number
density follows rho(y) (s = cumulative mass fraction).  The seed is v_y = A sin(4 pi x); the
mode amplitude M(t) of McNally et al. eqs. 10-13 grows at sigma = 2.83 (the most unstable mode
of this profile at k = 4 pi, from a compressible inviscid linear-stability eigenvalue solve
computed for starsph).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..ics.lattice import lattice
from ..particles import ParticleSet
from ._report import pyplot, run_snapshots
from ..state import Box, SimState


def profiles(y, prob):
    """McNally et al. (2012) eqs. 1-4: density and v_x across the two smoothed shear layers."""
    rho_m = 0.5 * (prob.rho1 - prob.rho2)
    u_m = 0.5 * (prob.U1 - prob.U2)
    y = np.mod(y, 1.0)
    rho = np.empty_like(y)
    vx = np.empty_like(y)
    a = y < 0.25
    b = (y >= 0.25) & (y < 0.5)
    c = (y >= 0.5) & (y < 0.75)
    d = y >= 0.75
    rho[a] = prob.rho1 - rho_m * np.exp((y[a] - 0.25) / prob.L)
    vx[a] = prob.U1 - u_m * np.exp((y[a] - 0.25) / prob.L)
    rho[b] = prob.rho2 + rho_m * np.exp((0.25 - y[b]) / prob.L)
    vx[b] = prob.U2 + u_m * np.exp((0.25 - y[b]) / prob.L)
    rho[c] = prob.rho2 + rho_m * np.exp((y[c] - 0.75) / prob.L)
    vx[c] = prob.U2 + u_m * np.exp((y[c] - 0.75) / prob.L)
    rho[d] = prob.rho1 - rho_m * np.exp((0.75 - y[d]) / prob.L)
    vx[d] = prob.U1 - u_m * np.exp((0.75 - y[d]) / prob.L)
    return rho, vx


def initial_conditions(cfg, phys) -> SimState:
    prob = cfg.problem
    kind = "cubic"
    ncell = prob.resolution
    a = 1.0 / ncell
    depth = prob.layers * a
    xyz = lattice(kind, (0.0, 0.0, 0.0), (1.0, 1.0, depth), (ncell, ncell, prob.layers))
    yy = np.linspace(0.0, 1.0, 20001)
    rho_y, _ = profiles(yy, prob)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (rho_y[1:] + rho_y[:-1]) * np.diff(yy))])
    total = cum[-1]
    xyz[1] = np.interp(xyz[1] * total, cum, yy)          # stretch: s -> y with M(y) = s M
    n = xyz.shape[1]
    mass = total * depth / n
    rho, vx = profiles(xyz[1], prob)
    p = ParticleSet.from_arrays(xyz, mass, phys.hfact * (mass / rho) ** (1.0 / 3.0))
    p.vxyz[0] = vx
    p.vxyz[1] = prob.amplitude * np.sin(4.0 * np.pi * xyz[0])
    p.u[:] = prob.P / ((phys.gamma - 1.0) * rho)
    return SimState(particles=p, box=Box((0.0, 0.0, 0.0), (1.0, 1.0, depth)))


def mode_amplitude(xyz, vy, h):
    """McNally et al. (2012) eqs. 10-13 with 3D weights h^3."""
    x, y = xyz[:, 0], xyz[:, 1]
    upper = y >= 0.5
    dist = np.where(upper, np.abs((1.0 - y) - 0.25), np.abs(y - 0.25))
    w = h**3 * np.exp(-4.0 * np.pi * dist)
    s = np.sum(vy * w * np.sin(4 * np.pi * x))
    c = np.sum(vy * w * np.cos(4 * np.pi * x))
    d = np.sum(w)
    return 2.0 * np.sqrt((s / d) ** 2 + (c / d) ** 2)


def report(run_dir, cfg) -> list:
    """Density map of the last snapshot and the mode amplitude against time."""
    plt = pyplot()

    from ..io.snapshot import load_snapshot

    paths = run_snapshots(run_dir, cfg)
    if not paths:
        return []
    times, amps = [], []
    for path in paths:
        s = load_snapshot(path)
        times.append(s.time)
        amps.append(mode_amplitude(s["xyz"], s["vxyz"][:, 1], s["h"]))
    snap = load_snapshot(paths[-1])
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    sc = ax0.scatter(snap["xyz"][:, 0], snap["xyz"][:, 1], c=snap["rho"], s=1, cmap="viridis")
    ax0.set_aspect("equal")
    ax0.set_title(f"density, t = {snap.time:.2f}")
    fig.colorbar(sc, ax=ax0, label=r"$\rho$")
    ax1.semilogy(times, amps, "o-", label="starsph")
    t = np.linspace(0.4, 1.2, 10)
    ax1.semilogy(t, 0.0082 * np.exp(2.832 * (t - 0.4)), "k--", label=r"linear theory $\sigma = 2.83$")
    ax1.set_xlabel("t")
    ax1.set_ylabel("mode amplitude M")
    ax1.legend()
    out = Path(run_dir) / f"{cfg.name}_kh.png"
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return [out]
