"""3D Sod (1978) shock tube in a periodic box, equal-mass particles (Price et al. 2018 section 5.1).

The tube spans ``length`` along x around ``x_interface``; the density jump is made by the
lattice spacing.  Periodicity adds a mirrored interface at the wrap, far enough away that the
waves of the two Riemann problems do not meet in the central half, which is what is compared
with the exact solution (Toro 2009 ch. 4) at ``t_end``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..ics.lattice import lattice, lattice_spacing_factor
from ..particles import ParticleSet
from ._report import last_snapshot, pyplot
from ..state import Box, SimState


def initial_conditions(cfg, phys) -> SimState:
    prob = cfg.problem
    p, is_left, rho, box = tube_particles(prob, phys)
    p.vxyz[0] = np.where(is_left, prob.left.v, prob.right.v)
    p.u[:] = np.where(is_left, prob.left.P, prob.right.P) / ((phys.gamma - 1.0) * rho)
    return SimState(particles=p, box=box)


def tube_particles(prob, phys, features=()):
    """Equal-mass lattice particles of a periodic tube: (particles, is_left, rho, box)."""
    left, right = prob.left, prob.right
    x0, half = prob.x_interface, 0.5 * prob.length
    a_left = lattice_spacing_factor(prob.lattice) / prob.resolution
    a_right = a_left * (left.rho / right.rho) ** (1.0 / 3.0)
    width = prob.width * a_right
    n_yz_left = max(1, int(round(width / a_left)))
    nx_left = max(1, int(round(half / a_left)))
    lo_y = -0.5 * width
    xyz_l = lattice(prob.lattice, (x0 - half, lo_y, lo_y), (x0, -lo_y, -lo_y),
                    (nx_left, n_yz_left, n_yz_left))
    mass = left.rho * half * width * width / xyz_l.shape[1]
    # the right cells along x are chosen for the right density with this particle mass, so a
    # density ratio the y-z cell counts cannot represent (e.g. 1.08) is still met to ~1/nx
    per_cell = xyz_l.shape[1] // (nx_left * n_yz_left * n_yz_left)
    nx_right = max(1, int(round(right.rho * half * width * width
                                / (mass * per_cell * prob.width * prob.width))))
    xyz_r = lattice(prob.lattice, (x0, lo_y, lo_y), (x0 + half, -lo_y, -lo_y),
                    (nx_right, prob.width, prob.width))
    xyz = np.concatenate([xyz_l, xyz_r], axis=1)
    is_left = np.arange(xyz.shape[1]) < xyz_l.shape[1]
    rho = np.where(is_left, left.rho, mass * xyz_r.shape[1] / (half * width * width))
    p = ParticleSet.from_arrays(xyz, mass, phys.hfact * (mass / rho) ** (1.0 / 3.0),
                                features=features)
    box = Box((x0 - half, lo_y, lo_y), (x0 + half, -lo_y, -lo_y))
    return p, is_left, rho, box


def exact_profiles(cfg, x, t):
    """Exact (rho, v, P) at positions x, time t for the central interface."""
    from ..exact import riemann
    left, right = cfg.problem.left, cfg.problem.right
    return riemann.sample(x, t, cfg.problem.x_interface, left.rho, left.v, left.P,
                          right.rho, right.v, right.P, cfg.eos.gamma)


def l1_errors(snap, cfg) -> dict:
    """L1 errors of rho, v_x, P over the central half of the tube against the exact Riemann
    solution (Toro 2009, ch. 4; :mod:`starsph.exact.riemann`)."""
    x = snap["xyz"][:, 0]
    sel = np.abs(x - cfg.problem.x_interface) < 0.25 * cfg.problem.length
    rho_ex, v_ex, p_ex = exact_profiles(cfg, x[sel], snap.time)
    return {"rho": float(np.mean(np.abs(snap["rho"][sel] - rho_ex))),
            "v": float(np.mean(np.abs(snap["vxyz"][sel, 0] - v_ex))),
            "P": float(np.mean(np.abs(snap["pressure"][sel] - p_ex)))}


def report(run_dir, cfg) -> list:
    """Density, velocity and pressure against the exact solution at the last snapshot."""
    plt = pyplot()

    snap = last_snapshot(run_dir, cfg)
    if snap is None:
        return []
    x = snap["xyz"][:, 0]
    quarter = 0.25 * cfg.problem.length
    sel = np.abs(x - cfg.problem.x_interface) < quarter
    xs = np.linspace(cfg.problem.x_interface - quarter, cfg.problem.x_interface + quarter, 2000)
    exact = exact_profiles(cfg, xs, snap.time)
    err = l1_errors(snap, cfg)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    for ax, (label, values, ex, key) in zip(axes, [
            (r"$\rho$", snap["rho"], exact[0], "rho"),
            (r"$v_x$", snap["vxyz"][:, 0], exact[1], "v"),
            (r"$P$", snap["pressure"], exact[2], "P")]):
        ax.plot(x[sel], values[sel], ".", ms=1.5, color="tab:blue", alpha=0.5, label="starsph")
        ax.plot(xs, ex, "-", color="k", lw=1, label="exact")
        ax.set_xlabel("x")
        ax.set_ylabel(label)
        ax.set_title(f"{label}   L1 = {err[key]:.2e}")
    axes[0].legend(loc="upper right", markerscale=6)
    fig.suptitle(f"Sod shock tube, t = {snap.time:.3f}, N = {snap.n}, "
                 f"{cfg.kernel.name} kernel, gamma = {cfg.eos.gamma:g}")
    out = Path(run_dir) / f"{cfg.name}_profiles.png"
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return [out]
