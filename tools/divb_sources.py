#!/usr/bin/env python
"""Where the div B next to sinks comes from (docs/divb_near_sinks.md, "Diagnosis").

For one snapshot with sinks, per shell of distance to the nearest sink (units of r_acc):

1. **Is the charge in the particle field or in the operator?**  div B from weighted
   least-squares fits of B over each particle's kernel neighbours (linear and quadratic in
   the offsets, cubic-spline weights), independent of the engine's difference operator, with
   the fraction whose sign is that of B.r_hat (1/2 without a net charge).
2. **Which term makes it?**  The engine's d(B/rho)/dt with the cleaning and the resistivity
   switched off in turn gives dB/dt = rho d(B/rho)/dt - B div v of the induction, the
   cleaning and the resistivity.  The linear fit's divergence of each, times the cleaning time
   h/c_h, in units of |B|/h, is the change each makes to h|div B|/|B| per cleaning time; the
   fraction with the sign of div B itself says whether it builds the divergence up (> 1/2)
   or removes it.

  python tools/divb_sources.py SNAPSHOT.h5 [--shells 1,2,4] [--compression F]

--compression sets mhd.cleaning.compression for the rates (default: the snapshot's own run
configuration; 0 gives the cleaning speed of runs made before that term existed).
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import pathlib

import numpy as np
from scipy.spatial import cKDTree

_spec = importlib.util.spec_from_file_location(
    "divb_near_sinks", pathlib.Path(__file__).resolve().parent / "divb_near_sinks.py")
near = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(near)


def cubic_weight(q):
    """The M4 cubic spline's shape (unnormalised), support q < 2."""
    return np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q)**3, 0.0))


def fitted_divergence(x, F, h, idx, box_side=None, order=1, tree=None):
    """div F at particles ``idx`` from a weighted least-squares fit of F (N, 3) over the
    neighbours within 2h (a constant plus linear, or plus quadratic, terms in the offsets).
    ``box_side``: periodic cube of that side (x in [0, side)), else open; ``tree``: a cKDTree
    of ``x`` with that box, built here if not given."""
    if tree is None:
        tree = cKDTree(x, boxsize=box_side)
    out = np.full(len(idx), np.nan)
    for k, a in enumerate(idx):
        nb = np.asarray(tree.query_ball_point(x[a], 2.0 * h[a]))
        dx = x[nb] - x[a]
        if box_side is not None:
            dx -= box_side * np.round(dx / box_side)
        s = dx / h[a]
        cols = [np.ones(len(nb)), s[:, 0], s[:, 1], s[:, 2]]
        if order == 2:
            cols += [s[:, 0]**2, s[:, 1]**2, s[:, 2]**2,
                     s[:, 0] * s[:, 1], s[:, 0] * s[:, 2], s[:, 1] * s[:, 2]]
        if len(nb) < 2 * len(cols):
            continue
        w = np.sqrt(cubic_weight(np.sqrt(np.sum(s**2, axis=1))) + 1e-3)
        coef, *_ = np.linalg.lstsq(np.array(cols).T * w[:, None], F[nb] * w[:, None],
                                   rcond=None)
        out[k] = (coef[1, 0] + coef[2, 1] + coef[3, 2]) / h[a]
    return out


def _field_rates(path, compression=None, **changes):
    """dB/dt (N, 3) in iorig order from the engine with the MHD parameter ``changes``, and the
    particles (also in iorig order) of that evaluation."""
    from starsph.config import restart_config
    from starsph.integrate import Simulation
    from starsph.io import read_snapshot
    from starsph.physics import Physics
    state = read_snapshot(path)
    cfg = restart_config(state.config_yaml, source=str(path))
    phys = Physics.from_config(cfg)
    if compression is not None:
        changes["clean_compression"] = compression
    sim = Simulation(state, phys.replace(mhd=dataclasses.replace(phys.mhd, **changes)))
    sim.derivatives(0.0)
    p = state.particles
    o = np.argsort(p.iorig)
    rate = (p.rho[o] * p.dBevoldt[:, o] - p.Bevol[:, o] * p.rho[o] * p.divv[o]).T
    return rate, state, o


def diagnose(path, shell_edges=(1.0, 2.0, 4.0), compression=None):
    """The rows of the module docstring's two tables, one dict per shell."""
    rate_all, state, o = _field_rates(path, compression)
    rate_ideal, _, _ = _field_rates(path, compression, alpha_B=0.0, overclean=0.0)
    rate_clean, _, _ = _field_rates(path, compression, alpha_B=0.0)
    p, sinks, box = state.particles, state.sinks, state.box
    xyz, h, B = p.xyz[:, o].T, p.h[o], p.Bxyz[:, o].T
    ch = np.sqrt(p.cs[o]**2 + np.sum(B**2, axis=1) / p.rho[o])   # h/c_h with the fast speed
    r_acc = np.asarray(sinks.r_acc)
    d, j = near.nearest_sink_distance(xyz, sinks.xyz.T, r_acc, box, return_index=True)
    b_r = np.sum(B * near.unit_vectors(xyz, sinks.xyz.T[j], box), axis=1)
    side = None
    x = xyz
    if box is not None and all(box.periodic):
        side = float(box.hi[0] - box.lo[0])
        x = (xyz - np.asarray(box.lo)) % side
    tree = cKDTree(x, boxsize=side)
    rows = []
    for lo, hi in zip(shell_edges[:-1], shell_edges[1:]):
        idx = np.where((d >= lo) & (d < hi))[0]
        if len(idx) == 0:
            continue
        bmag = np.linalg.norm(B[idx], axis=1)
        row = {"shell": f"{lo:g}-{hi:g}", "n": len(idx),
               "engine": float(np.mean(h[idx] * np.abs(p.divB[o][idx]) / bmag)),
               "engine_same_sign": float(np.mean(np.sign(p.divB[o][idx]) == np.sign(b_r[idx])))}
        div1 = None
        for order in (1, 2):
            div = fitted_divergence(x, B, h, idx, side, order, tree)
            ok = np.isfinite(div)
            row[f"fit{order}"] = float(np.mean(h[idx][ok] * np.abs(div[ok]) / bmag[ok]))
            row[f"fit{order}_same_sign"] = float(np.mean(np.sign(div[ok]) == np.sign(b_r[idx][ok])))
            if order == 1:
                div1 = div
        for name, rate in (("induction", rate_ideal), ("cleaning", rate_clean - rate_ideal),
                           ("resistivity", rate_all - rate_clean)):
            ddiv = fitted_divergence(x, rate, h, idx, side, 1, tree)
            ok = np.isfinite(ddiv) & np.isfinite(div1)
            per_clean = h[idx][ok] * np.abs(ddiv[ok]) / bmag[ok] * h[idx][ok] / ch[idx][ok]
            row[name] = float(np.mean(per_clean))
            row[f"{name}_builds"] = float(np.mean(np.sign(ddiv[ok]) == np.sign(div1[ok])))
        rows.append(row)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("snapshot")
    ap.add_argument("--shells", default="1,2,4", help="shell edges in r_acc (default 1,2,4)")
    ap.add_argument("--compression", type=float, default=None,
                    help="mhd.cleaning.compression for the rates (default: the run's)")
    args = ap.parse_args(argv)
    rows = diagnose(args.snapshot, tuple(float(v) for v in args.shells.split(",")),
                    args.compression)
    print("| shell (r_acc) | n | engine | linear fit | quadratic fit |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['shell']} | {r['n']} | {r['engine']:.3f} ({r['engine_same_sign']:.2f}) | "
              f"{r['fit1']:.3f} ({r['fit1_same_sign']:.2f}) | "
              f"{r['fit2']:.3f} ({r['fit2_same_sign']:.2f}) |")
    print("\n| shell (r_acc) | induction | cleaning | resistivity |")
    print("|---|---|---|---|")
    for r in rows:
        print(f"| {r['shell']} | " + " | ".join(
            f"{r[k]:.2f} ({r[k + '_builds']:.2f})" for k in ("induction", "cleaning", "resistivity"))
            + " |")


if __name__ == "__main__":
    main()
