#!/usr/bin/env python
"""The divergence error h|div B|/|B| of the gas around sink particles (issue 13).

For each run folder, every snapshot that holds sinks is read with ``starsph.io`` and the
error ratio of each gas particle, h_a |(div B)_a| / |B_a| (Price et al. 2018, PASA 35, e031,
section 2.10; Tricco, Price & Bate 2016, J. Comput. Phys. 322, 326), is binned by the
particle's distance to the nearest sink, in units of that sink's accretion radius, with
minimum-image distances along the periodic axes of the box.  ``div B`` is the snapshot's
``divB``: the engine's difference operator at the force evaluation that closed the block
(all particles are evaluated at a block's end under individual steps), so no second
divergence formula is written here.

  python tools/divb_near_sinks.py RUN [RUN ...] [--label L ...] [--after 0.002,0.005,0.01]
                                  [--csv CSV] [--png PNG] [--dipole]

Regions of distance d to the nearest sink: ``<1``, ``1-2``, ``2-4``, ``4-10``, ``>10``
(units of r_acc), ``<10`` (all gas within 10 r_acc), ``cloud`` (the cloud's particles,
iorig < problem.n) and ``all`` (all gas).  Each region gets n, the mean, median, 90th
percentile and maximum of the ratio, the |B|-weighted mean sum h|div B| / sum |B| (the
``hdivbbave`` of the ``.ev`` file when taken over all gas), the median h/r_acc, and two
monopole signs: the fraction of particles whose div B has the sign of B.r_hat from the
nearest sink (1/2 without a net magnetic charge there) and sum V B.r_hat / sum V |B|.  The CSV has a row per snapshot
per region, and the same rows (nsinks = 0) for the last snapshot before the first sink, with
d measured from its densest particle (where that sink then forms) in units of the first
sink's r_acc: the error there before any sink exists.  The PNG plots the median and 90th
percentile of the ratio against d/r_acc, one curve per run, in a panel for that snapshot and
one per time after the run's first sink formed (--after, Myr), using the snapshot nearest
each such time.  --dipole also runs the engine's derivative pass on each matched snapshot
with its field replaced by a divergence-free dipole at each sink, and prints the median
h|div B|/|B| per shell: the difference operator's own error on those particle positions.
Docs: docs/divb_near_sinks.md.
"""
from __future__ import annotations

import argparse
import csv
import math
import pathlib
import re
import sys

import numpy as np

from starsph.io import find_snapshots, load_snapshot, read_ev

MYR_S = 3.15576e13                      # Julian megayear in seconds (astropy's u.Myr)
EDGES = (0.0, 1.0, 2.0, 4.0, 10.0, math.inf)
SHELLS = ("<1", "1-2", "2-4", "4-10", ">10")
REGIONS = SHELLS + ("<10", "cloud", "all")
STATS = ("n", "mean", "mean_Bweighted", "median", "p90", "max", "h_over_racc", "same_sign",
         "net_radial")
PROFILE_EDGES = np.geomspace(0.5, 64.0, 22)     # d / r_acc bins of the figure


def hdivb_ratio(h, divB, B) -> np.ndarray:
    """h|div B|/|B| per particle; B is (N, 3).  Particles with B = 0 get NaN (no ratio)."""
    bmag = np.sqrt(np.sum(np.asarray(B, np.float64) ** 2, axis=1))
    herr = np.asarray(h, np.float64) * np.abs(np.asarray(divB, np.float64))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(bmag > 0.0, herr / bmag, np.nan)


def nearest_sink_distance(xyz, sink_xyz, r_acc, box=None, return_index=False):
    """min over sinks j of |x_a - x_j| / r_acc,j, by minimum image along the periodic axes.

    xyz (N, 3), sink_xyz (M, 3), r_acc (M,); ``box`` a :class:`starsph.state.Box` or None.
    With ``return_index`` also the index j of that nearest sink per particle."""
    xyz = np.asarray(xyz, np.float64)
    sink_xyz = np.atleast_2d(np.asarray(sink_xyz, np.float64))
    r_acc = np.atleast_1d(np.asarray(r_acc, np.float64))
    if sink_xyz.shape[0] == 0:
        raise ValueError("nearest_sink_distance needs at least one sink")
    if np.any(~(r_acc > 0.0)):
        raise ValueError(f"sink accretion radii (snapshot /sinks/h) must be > 0, got {r_acc}")
    size = np.zeros(3)
    if box is not None:
        size = np.where(np.asarray(box.periodic, bool), box.size, 0.0)
    best = np.full(xyz.shape[0], np.inf)
    which = np.zeros(xyz.shape[0], np.int64)
    for j in range(sink_xyz.shape[0]):
        dx = xyz - sink_xyz[j]
        for k in range(3):
            if size[k] > 0.0:
                dx[:, k] -= size[k] * np.round(dx[:, k] / size[k])
        dj = np.sqrt(np.sum(dx * dx, axis=1)) / r_acc[j]
        which[dj < best] = j
        np.minimum(best, dj, out=best)
    return (best, which) if return_index else best


def unit_vectors(xyz, centres, box=None) -> np.ndarray:
    """(x_a - c_a)/|x_a - c_a| by minimum image; centres (N, 3), one per particle."""
    dx = np.asarray(xyz, np.float64) - np.asarray(centres, np.float64)
    if box is not None:
        size = np.where(np.asarray(box.periodic, bool), box.size, 0.0)
        for k in range(3):
            if size[k] > 0.0:
                dx[:, k] -= size[k] * np.round(dx[:, k] / size[k])
    r = np.sqrt(np.sum(dx * dx, axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return dx / r[:, None]


def region_stats(ratio, herr, bmag, hr, divB, br, vol) -> dict:
    """n, mean, |B|-weighted mean, median, 90th percentile and max of one region's ratios;
    the median of h / r_acc (``hr``, the resolution there); the monopole signs:
    ``same_sign``, the fraction of particles whose div B has the sign of their radial field
    B.r_hat (``br``, r_hat from the nearest sink; 1/2 without a net charge), and
    ``net_radial`` = sum V B.r_hat / sum V |B| with V = m/rho (``vol``)."""
    ok = np.isfinite(ratio)
    r = ratio[ok]
    if r.size == 0:
        return {"n": 0, **{k: math.nan for k in STATS[1:]}}
    return {"n": int(r.size), "mean": float(np.mean(r)),
            "mean_Bweighted": float(np.sum(herr[ok]) / np.sum(bmag[ok])),
            "median": float(np.median(r)), "p90": float(np.percentile(r, 90.0)),
            "max": float(np.max(r)), "h_over_racc": float(np.median(hr[ok])),
            "same_sign": float(np.mean(np.sign(divB[ok]) == np.sign(br[ok]))),
            "net_radial": float(np.sum(vol[ok] * br[ok]) / np.sum(vol[ok] * bmag[ok]))}


def snapshot_regions(h, divB, B, d, cloud, r_acc=None, rhat=None, vol=None) -> dict:
    """{region: stats} for one snapshot: shells of d (units of r_acc), <10, cloud and all.

    ``cloud`` is a boolean mask of the cloud's particles (the rest is the medium); ``r_acc``
    per particle (its nearest sink's) for the h/r_acc column, ``rhat`` (N, 3) the unit
    vector from that sink and ``vol`` = m/rho for the monopole columns (NaN without)."""
    B = np.asarray(B, np.float64)
    bmag = np.sqrt(np.sum(B ** 2, axis=1))
    herr = np.asarray(h, np.float64) * np.abs(np.asarray(divB, np.float64))
    ratio = hdivb_ratio(h, divB, B)
    hr = np.asarray(h, np.float64) / (np.nan if r_acc is None else np.asarray(r_acc))
    divB = np.asarray(divB, np.float64)
    br = np.full(d.shape, np.nan) if rhat is None else np.sum(B * rhat, axis=1)
    vol = np.full(d.shape, np.nan) if vol is None else np.asarray(vol, np.float64)
    masks = {}
    for name, lo, hi in zip(SHELLS, EDGES[:-1], EDGES[1:]):
        masks[name] = (d >= lo) & (d < hi)
    masks["<10"] = d < 10.0
    masks["cloud"] = np.asarray(cloud, bool)
    masks["all"] = np.ones(d.shape, bool)
    return {name: region_stats(ratio[m], herr[m], bmag[m], hr[m], divB[m], br[m], vol[m])
            for name, m in masks.items()}


def profile(ratio, d, edges=PROFILE_EDGES, min_count=5):
    """Median and 90th percentile of ``ratio`` in bins of d; NaN where < min_count particles."""
    centres = np.sqrt(edges[:-1] * edges[1:])
    med = np.full(centres.size, np.nan)
    p90 = np.full(centres.size, np.nan)
    counts = np.zeros(centres.size, int)
    for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        r = ratio[(d >= lo) & (d < hi) & np.isfinite(ratio)]
        counts[i] = r.size
        if r.size >= min_count:
            med[i], p90[i] = np.median(r), np.percentile(r, 90.0)
    return centres, med, p90, counts


def dipole_field(xyz, sink_xyz, r_acc, box=None, b0=1.0) -> np.ndarray:
    """Sum over sinks of a point dipole along z, B = b0 r_acc^3 [3(z.r)r - z]/r^3 (minimum
    image): divergence-free everywhere outside the sinks, varying on the scale r, as the
    pinched field does near a sink.  xyz (N, 3); returns (N, 3)."""
    xyz = np.asarray(xyz, np.float64)
    size = np.zeros(3) if box is None else np.where(np.asarray(box.periodic, bool), box.size, 0.0)
    B = np.zeros_like(xyz)
    for j in range(np.shape(sink_xyz)[0]):
        dx = xyz - np.asarray(sink_xyz[j], np.float64)
        for k in range(3):
            if size[k] > 0.0:
                dx[:, k] -= size[k] * np.round(dx[:, k] / size[k])
        r = np.sqrt(np.sum(dx * dx, axis=1))
        rhat = dx / r[:, None]
        B += (b0 * r_acc[j] ** 3 / r ** 3)[:, None] * (3.0 * rhat[:, 2:3] * rhat
                                                       - np.array([0.0, 0.0, 1.0]))
    return B


def operator_error(path):
    """h|div B|/|B| that the engine's own derivative pass gives for the divergence-free
    :func:`dipole_field` placed on the particles and sinks of snapshot ``path``: the error
    of the difference operator itself on these positions (docs/divb_near_sinks.md).
    Returns (ratio, d/r_acc, agree) per gas particle, agree = (div B has the sign of
    B.r_hat from the nearest sink)."""
    from starsph.config import restart_config
    from starsph.integrate import Simulation
    from starsph.io import read_snapshot
    from starsph.physics import Physics
    state = read_snapshot(path)
    cfg = restart_config(state.config_yaml, source=str(path))
    sim = Simulation(state, Physics.from_config(cfg))
    p, sinks = state.particles, state.sinks
    r_acc = np.asarray(sinks.r_acc)
    B = dipole_field(p.xyz.T, sinks.xyz.T, r_acc, state.box)
    p.Bevol[:] = (B / p.rho[:, None]).T     # the snapshot's rho: the pass recomputes it
    p.psi[:] = 0.0
    sim.derivatives(0.0)                       # reorders, density, forces: divB, Bxyz
    d, j = nearest_sink_distance(p.xyz.T, sinks.xyz.T, r_acc, state.box, return_index=True)
    rhat = unit_vectors(p.xyz.T, sinks.xyz.T[j], state.box)
    agree = np.sign(p.divB) == np.sign(np.sum(p.Bxyz.T * rhat, axis=1))
    return hdivb_ratio(p.h, p.divB, p.Bxyz.T), d, agree


def _run_name(folder: pathlib.Path) -> str:
    names = {m.group(1) for p in folder.glob("*_[0-9][0-9][0-9][0-9][0-9]*.h5")
             if (m := re.match(r"^(.*)_(\d{5,})\.h5$", p.name))}
    if len(names) != 1:
        raise SystemExit(f"{folder}: expected the snapshots of one run (<name>_NNNNN.h5), found "
                         f"prefixes {sorted(names) or 'none'}; give the run's own folder")
    return names.pop()


def _n_cloud(snap) -> int | None:
    import yaml
    try:
        cfg = yaml.safe_load(snap.config_yaml) or {}
        return int(cfg["problem"]["n"])
    except (KeyError, TypeError, ValueError, yaml.YAMLError):
        return None


class Run:
    """One run folder: its snapshots with sinks, analysed lazily."""

    def __init__(self, folder, label=None):
        self.folder = pathlib.Path(folder)
        if not self.folder.is_dir():
            raise SystemExit(f"run folder {self.folder} does not exist")
        self.name = _run_name(self.folder)
        self.paths = find_snapshots(self.folder, self.name)
        self.with_sinks = []                       # (path, time in Myr, first sink's t_form)
        self.presink = None                        # the last snapshot before the first sink
        for path in self.paths:
            snap = load_snapshot(path)
            if not len(snap.sinks.get("m", ())):
                if not self.with_sinks:
                    self.presink = path
            else:
                myr = snap.units.utime / MYR_S
                born = snap.sinks.get("tbirth")       # absent in old layouts: first seen
                born = snap.time if born is None else float(np.min(born))
                self.with_sinks.append((path, snap.time * myr, born * myr))
        if not self.with_sinks:
            raise SystemExit(f"{self.folder}: no snapshot of run '{self.name}' holds a sink")
        self.t_first = min(t for _, _, t in self.with_sinks)
        first = load_snapshot(self.paths[0])
        self.n_cloud = _n_cloud(first)
        self.label = label or f"N = {self.n_cloud or first.n}"
        self._cache = {}

    def particles(self, path):
        """(ratio, d/r_acc, h, divB, B, cloud mask, snapshot, r_acc of the nearest sink,
        unit vector from it)."""
        if path not in self._cache:
            snap = load_snapshot(path)
            for key in ("h", "divB", "Bxyz", "xyz"):
                if key not in snap:
                    raise SystemExit(f"{path} has no '{key}' dataset: an MHD run's snapshot is "
                                     "needed (mhd.enabled: true)")
            d, j = nearest_sink_distance(snap["xyz"], snap.sinks["xyz"], snap.sinks["h"],
                                         snap.box, return_index=True)
            cloud = (snap["iorig"] < self.n_cloud) if self.n_cloud else np.ones(snap.n, bool)
            ratio = hdivb_ratio(snap["h"], snap["divB"], snap["Bxyz"])
            rhat = unit_vectors(snap["xyz"], np.asarray(snap.sinks["xyz"])[j], snap.box)
            self._cache = {path: (ratio, d, snap["h"], snap["divB"], snap["Bxyz"], cloud, snap,
                                  np.asarray(snap.sinks["h"])[j], rhat)}
        return self._cache[path]

    def presink_particles(self):
        """(ratio, d/r_acc, h, divB, B, cloud, snap, t_Myr, r_acc, r_hat) of the last snapshot before the
        first sink, d measured from its densest gas particle (where the first sink forms) in
        units of the first sink's r_acc; None without such a snapshot."""
        if self.presink is None:
            return None
        snap = load_snapshot(self.presink)
        r_acc = float(np.min(load_snapshot(self.with_sinks[0][0]).sinks["h"]))
        peak = snap["xyz"][int(np.argmax(snap["rho"]))]
        d = nearest_sink_distance(snap["xyz"], peak[None], [r_acc], snap.box)
        cloud = (snap["iorig"] < self.n_cloud) if self.n_cloud else np.ones(snap.n, bool)
        ratio = hdivb_ratio(snap["h"], snap["divB"], snap["Bxyz"])
        rhat = unit_vectors(snap["xyz"], np.broadcast_to(peak, snap["xyz"].shape), snap.box)
        return (ratio, d, snap["h"], snap["divB"], snap["Bxyz"], cloud, snap,
                snap.time * snap.units.utime / MYR_S, r_acc, rhat)

    def rows(self):
        pre = self.presink_particles()
        if pre is not None:                        # distances from the density peak, no sink
            ratio, d, h, divB, B, cloud, snap, t, r_acc, rhat = pre
            stats = snapshot_regions(h, divB, B, d, cloud, r_acc, rhat, snap["m"] / snap["rho"])
            for region in REGIONS:
                yield {"run": str(self.folder), "label": self.label, "n_cloud": self.n_cloud,
                       "n_gas": snap.n, "snapshot": self.presink.name, "t_myr": t,
                       "t_after_first_sink_myr": t - self.t_first, "nsinks": 0,
                       "region": region, **stats[region]}
        for path, t, _ in self.with_sinks:
            ratio, d, h, divB, B, cloud, snap, r_acc, rhat = self.particles(path)
            stats = snapshot_regions(h, divB, B, d, cloud, r_acc, rhat, snap["m"] / snap["rho"])
            for region in REGIONS:
                yield {"run": str(self.folder), "label": self.label, "n_cloud": self.n_cloud,
                       "n_gas": snap.n, "snapshot": path.name, "t_myr": t,
                       "t_after_first_sink_myr": t - self.t_first,
                       "nsinks": len(snap.sinks["m"]), "region": region, **stats[region]}

    def nearest(self, after_myr, tol_myr):
        """The snapshot with sinks nearest t_first + after_myr, or None beyond tol_myr."""
        path, t, _ = min(self.with_sinks, key=lambda item: abs(item[1] - self.t_first - after_myr))
        return (path, t) if abs(t - self.t_first - after_myr) <= tol_myr else None

    def ev_mean(self, t_myr):
        """hdivbbave of the .ev row nearest t_myr (a check of this reading), or None."""
        evs = sorted(self.folder.glob(f"{self.name}[0-9][0-9].ev"))
        if not evs:
            return None
        ev = read_ev(evs[-1])
        if "hdivbbave" not in ev:
            return None
        snap = load_snapshot(self.with_sinks[0][0])
        t = ev["time"] * snap.units.utime / MYR_S
        i = int(np.argmin(np.abs(t - t_myr)))
        return float(ev["hdivbbave"][i]) if abs(t[i] - t_myr) < 1e-6 * t_myr else None


def _fmt(x) -> str:
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return "nan" if not math.isfinite(x) else f"{x:.3g}"


def write_csv(path, rows) -> None:
    fields = ["run", "label", "n_cloud", "n_gas", "snapshot", "t_myr", "t_after_first_sink_myr",
              "nsinks", "region", *STATS]
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def plot(runs, afters, tol, png) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(afters) + 1, figsize=(4.4 * (len(afters) + 1), 4.2),
                             sharey=True, squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    ax = axes[0][0]
    for k, run in enumerate(runs):
        pre = run.presink_particles()
        if pre is None:
            continue
        x, med, p90, _ = profile(pre[0], pre[1])
        c = colours[k % len(colours)]
        ax.plot(x, med, "-o", ms=3, color=c, label=f"{run.label}: median")
        ax.plot(x, p90, "--", color=c)
    ax.set_title("before the first sink: from the density peak")
    for ax, after in zip(axes[0][1:], afters):
        for k, run in enumerate(runs):
            hit = run.nearest(after, tol)
            if hit is None:
                continue
            path, t = hit
            ratio, d, *_ = run.particles(path)
            x, med, p90, _ = profile(ratio, d)
            c = colours[k % len(colours)]
            ax.plot(x, med, "-o", ms=3, color=c)
            ax.plot(x, p90, "--", color=c)
        ax.set_title(f"{after * 1e3:g} kyr after the first sink")
    for ax in axes[0]:
        ax.axvline(1.0, color="0.5", lw=0.8, ls=":")
        ax.axvline(10.0, color="0.5", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("distance to the nearest sink / r$_{acc}$")
        ax.grid(alpha=0.3, which="both", lw=0.4)
    axes[0][0].set_xlabel("distance to the density peak / r$_{acc}$ of the first sink")
    axes[0][0].set_ylabel(r"h |$\nabla\cdot$B| / |B| (gas)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    handles.append(plt.Line2D([], [], color="0.3", ls="--"))
    labels.append("dashed: 90th percentile")
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    png = pathlib.Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Times are Myr; r_acc is each sink's own (/sinks/h).")
    ap.add_argument("runs", nargs="+", help="run folders (one run's snapshots each)")
    ap.add_argument("--label", action="append", default=None,
                    help="a label per run, in order (default 'N = <problem.n>')")
    ap.add_argument("--after", default="0.002,0.005,0.01",
                    help="times after each run's first sink formed for the table and figure, "
                         "Myr, comma-separated (default 0.002,0.005,0.01)")
    ap.add_argument("--tol", type=float, default=0.0006,
                    help="largest mismatch accepted between a requested and a snapshot time, "
                         "Myr (default 0.0006)")
    ap.add_argument("--csv", default=None, help="CSV of every snapshot with sinks")
    ap.add_argument("--png", default=None, help="figure of the profiles at the --after times")
    ap.add_argument("--dipole", action="store_true",
                    help="also put a divergence-free dipole field on each matched snapshot's "
                         "particles and report the engine's h|div B|/|B| for it (the "
                         "operator's own error; one derivative pass per snapshot)")
    args = ap.parse_args(argv)
    if args.label is not None and len(args.label) != len(args.runs):
        ap.error(f"--label given {len(args.label)} times for {len(args.runs)} runs: give one per "
                 "run, in the same order, or none")
    try:
        afters = [float(x) for x in args.after.split(",") if x.strip()]
    except ValueError:
        ap.error(f"--after must be comma-separated numbers of Myr, got {args.after!r}")
    if not afters or any(a < 0 for a in afters):
        ap.error(f"--after needs times >= 0 (Myr), got {args.after!r}")
    if not args.tol > 0:
        ap.error(f"--tol must be > 0 Myr, got {args.tol}")
    runs = [Run(f, None if args.label is None else args.label[i]) for i, f in enumerate(args.runs)]

    rows = [r for run in runs for r in run.rows()]
    if args.csv:
        write_csv(args.csv, rows)
        print(f"wrote {args.csv} ({len(rows)} rows)")
    print("| run | t − t₁ (Myr) | sinks | region (r_acc) | n | mean | median | p90 | max | "
          "h/r_acc | same sign | net radial |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for run in runs:                               # before the first sink, from the peak
        for r in (r for r in rows if r["run"] == str(run.folder) and r["nsinks"] == 0):
            print(f"| {run.label} | {r['t_after_first_sink_myr']:.4f} (peak) | 0 | "
                  f"{r['region']} | {r['n']} | {_fmt(r['mean'])} | {_fmt(r['median'])} | "
                  f"{_fmt(r['p90'])} | {_fmt(r['max'])} | {_fmt(r['h_over_racc'])} | "
                  f"{_fmt(r['same_sign'])} | {_fmt(r['net_radial'])} |")
    for after in afters:
        for run in runs:
            hit = run.nearest(after, args.tol)
            if hit is None:
                print(f"| {run.label} | {after} | – | no snapshot within {args.tol} Myr | | | | | |")
                continue
            for r in (r for r in rows if r["run"] == str(run.folder)
                      and r["snapshot"] == hit[0].name):
                print(f"| {run.label} | {r['t_after_first_sink_myr']:.4f} | {r['nsinks']} | "
                      f"{r['region']} | {r['n']} | {_fmt(r['mean'])} | {_fmt(r['median'])} | "
                      f"{_fmt(r['p90'])} | {_fmt(r['max'])} | {_fmt(r['h_over_racc'])} | "
                      f"{_fmt(r['same_sign'])} | {_fmt(r['net_radial'])} |")
    for run in runs:
        print(f"{run.label}: first sink at {run.t_first:.5f} Myr; {len(run.with_sinks)} "
              f"snapshots with sinks", end="")
        path, t, _ = run.with_sinks[-1]
        ev = run.ev_mean(t)
        if ev is not None:
            mine = next(r["mean_Bweighted"] for r in rows if r["run"] == str(run.folder)
                        and r["snapshot"] == path.name and r["region"] == "all")
            print(f"; at {t:.4f} Myr sum h|divB|/sum |B| = {mine:.6g} here, {ev:.6g} in the "
                  ".ev file", end="")
        print()
    if args.dipole:
        print("| run | t − t₁ (Myr) | dipole field: median h|div B|/|B| (same-sign fraction) "
              "in " + " | ".join(SHELLS[1:]) + " |")
        for after in afters:
            for run in runs:
                hit = run.nearest(after, args.tol)
                if hit is None:
                    continue
                ratio, d, agree = operator_error(hit[0])
                cells = []
                for lo, hi in zip(EDGES[1:-1], EDGES[2:]):
                    m = (d >= lo) & (d < hi)
                    cells.append(f"{_fmt(float(np.median(ratio[m])))} ({np.mean(agree[m]):.2f})"
                                 if np.any(m) else "–")
                print(f"| {run.label} | {hit[1] - run.t_first:.4f} | " + " | ".join(cells) + " |")
    if args.png:
        plot(runs, afters, args.tol, args.png)
        print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
