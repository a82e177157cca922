#!/usr/bin/env python
"""Gas temperature against density in a collapsing cloud run with radiation (issue 10).

Reads every snapshot of a run folder with ``starsph.io`` (the snapshots of a radiation run
carry ``temperature`` = u/c_v, K) and draws the cloud's particles (iorig < header n_cloud, so
a medium held at its warm temperature is left out) in the (rho, T) plane as a 2D histogram
over all snapshots before the first sink forms (``--all``: every snapshot), with

- the median T in bins of 0.25 dex in rho, and the densest particle of each snapshot;
- the barotropic EOS curves that stand in for radiation without it (starsph.eos.barotropic:
  ``phantom_ieos8``, isothermal to 1e-14 g/cm3 then T ~ rho^0.4, as ``price_bate_2008``; and
  ``bate_bonnell_bromm_2003``, the break at 1e-13 g/cm3), at the run's T0;
- the adiabatic slope T ~ rho^(gamma - 1) of the run's ideal gas.

It prints the densities where the binned median T first reaches 1.5 T0 and 2 T0 (log
interpolation), against the same crossings of each barotropic curve, and the slope
d ln T / d ln rho fitted to the median above the 2 T0 crossing.  The first-core behaviour the
curves encode: isothermal at ~10 K while the core is optically thin, adiabatic once it is
optically thick (Masunaga & Inutsuka 2000, ApJ 531, 350; Whitehouse & Bate 2006, MNRAS 367,
32).  Docs: docs/radiation.md ("The cloud with radiation").

  python tools/rad_cloud_temperature.py RUN [--name NAME] [--png PNG] [--csv CSV] [--all]
                                        [--compare RUN2 ...]

``--compare`` adds the binned median of other runs (same --name) to the figure and prints their
crossings, e.g. the same cloud at another resolution.
"""
from __future__ import annotations

import argparse
import math
import pathlib
import sys

import numpy as np

from starsph.eos.barotropic import BarotropicTable
from starsph.io import find_snapshots, load_snapshot

BIN_DEX = 0.25
CURVES = (("phantom_ieos8", "barotropic phantom_ieos8 / price_bate_2008 (1e-14)", "C1", "-"),
          ("bate_bonnell_bromm_2003", "barotropic BBB03 (1e-13)", "C2", "--"))


def collect(run: pathlib.Path, name: str | None, every: bool):
    """(rho [g/cm3], T [K]) of the cloud particles of every snapshot used, the densest
    particle's (time [Myr], rho, T) per snapshot, the run's units, header and T0."""
    snaps = (find_snapshots(run, name) if name
             else sorted(run.glob("*_[0-9][0-9][0-9][0-9][0-9].h5")))
    if not snaps:
        raise SystemExit(f"{run}: no snapshots found (give --name if the folder holds "
                         "several runs)")
    rho_all, T_all, track = [], [], []
    first = load_snapshot(snaps[0])
    try:
        first["temperature"]
    except KeyError:
        raise SystemExit(f"{snaps[0]}: no temperature field (not a radiation run)") from None
    units = first.units
    for path in snaps:
        s = load_snapshot(path)
        nsink = len(s.sinks.get("m", ())) if s.sinks else 0
        if nsink and not every:
            break
        rho = np.asarray(s["rho"], np.float64) * units.udens
        T = np.asarray(s["temperature"], np.float64)
        ncloud = s.header.get("n_cloud")
        cloud = np.asarray(s["iorig"]) < ncloud if ncloud is not None else np.ones(rho.size, bool)
        rho, T = rho[cloud], T[cloud]
        rho_all.append(rho)
        T_all.append(T)
        k = int(np.argmax(rho))
        track.append((s.time * units.utime / 3.15576e13, rho[k], T[k]))
    return (np.concatenate(rho_all), np.concatenate(T_all), np.array(track), units,
            first.header, len(rho_all))


def binned_median(rho, T):
    lo = math.floor(np.log10(rho.min()) / BIN_DEX) * BIN_DEX
    edges = np.arange(lo, np.log10(rho.max()) + BIN_DEX, BIN_DEX)
    idx = np.digitize(np.log10(rho), edges) - 1
    out = []
    for b in range(edges.size - 1):
        sel = idx == b
        if np.count_nonzero(sel) >= 3:
            out.append((10 ** (0.5 * (edges[b] + edges[b + 1])), float(np.median(T[sel])),
                        int(np.count_nonzero(sel))))
    return np.array(out)


def crossing(rho, T, level):
    """First density (log interpolation) where T rises through ``level``; nan if never."""
    above = np.flatnonzero(T >= level)
    if above.size == 0:
        return math.nan
    j = above[0]
    if j == 0:
        return float(rho[0])
    x0, x1 = np.log10(rho[j - 1]), np.log10(rho[j])
    y0, y1 = np.log10(T[j - 1]), np.log10(T[j])
    return float(10 ** (x0 + (math.log10(level) - y0) * (x1 - x0) / (y1 - y0)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=pathlib.Path)
    ap.add_argument("--name", default=None, help="run name (snapshot prefix)")
    ap.add_argument("--png", type=pathlib.Path, default=None)
    ap.add_argument("--csv", type=pathlib.Path, default=None)
    ap.add_argument("--all", action="store_true", help="also snapshots after the first sink")
    ap.add_argument("--compare", type=pathlib.Path, nargs="*", default=[],
                    help="other runs whose binned median is drawn and whose crossings are printed")
    args = ap.parse_args(argv)

    rho, T, track, units, header, nsnap = collect(args.run, args.name, args.all)
    gamma = float(header.get("gamma", 5.0 / 3.0))
    T0 = float(np.median(T[rho < 10 * np.percentile(rho, 10)]))     # the diffuse cloud gas
    med = binned_median(rho, T)
    grid = np.geomspace(max(rho.min(), 1e-22), max(rho.max(), 1e-11), 300)
    print(f"{args.run}: {nsnap} snapshots, {rho.size} particle samples, rho_max "
          f"{rho.max():.3g} g/cm3 (T there {T[np.argmax(rho)]:.3g} K), T0 = {T0:.3f} K, "
          f"gamma = {gamma:g}")
    rows = [("run (binned median)", med[:, 0], med[:, 1])]
    for preset, label, _, _ in CURVES:
        table = BarotropicTable.from_preset(preset, units, temperature=T0)
        rows.append((label, grid, table.temperature(grid / units.udens)))
    others = []
    for run in args.compare:
        r2, t2, _, _, _, n2 = collect(run, args.name, args.all)
        m2 = binned_median(r2, t2)
        others.append((run, m2))
        rows.append((f"{run.name} (binned median, {n2} snapshots)", m2[:, 0], m2[:, 1]))
    for label, r, t in rows:
        c15, c2 = crossing(r, t, 1.5 * T0), crossing(r, t, 2.0 * T0)
        print(f"  {label:48s} T = 1.5 T0 at {c15:.3g} g/cm3, 2 T0 at {c2:.3g} g/cm3")
    c2 = crossing(med[:, 0], med[:, 1], 2.0 * T0)
    hot = med[:, 0] > c2 if math.isfinite(c2) else np.zeros(len(med), bool)
    if np.count_nonzero(hot) >= 2:
        slope = np.polyfit(np.log10(med[hot, 0]), np.log10(med[hot, 1]), 1)[0]
        print(f"  slope d ln T / d ln rho above 2 T0: {slope:.3f} over {np.count_nonzero(hot)} "
              f"bins (adiabatic gamma - 1 = {gamma - 1:.3f})")
    lowT = med[med[:, 0] < 1e-15, 1]
    if lowT.size:
        print(f"  median T below 1e-15 g/cm3: {lowT.min():.3f} to {lowT.max():.3f} K")
    if args.csv:
        np.savetxt(args.csv, med, delimiter=",", header="rho_gcm3,T_median_K,count",
                   comments="")
    if args.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.colors import LogNorm
        fig, ax = plt.subplots(figsize=(6.6, 5.0), constrained_layout=True)
        xe = np.arange(np.floor(np.log10(rho.min())), np.log10(rho.max()) + 0.1, 0.1)
        ye = np.arange(np.log10(max(T.min(), 1.0)) - 0.02, np.log10(T.max()) + 0.03, 0.01)
        hist, _, _ = np.histogram2d(np.log10(rho), np.log10(T), bins=(xe, ye))
        im = ax.pcolormesh(10 ** xe, 10 ** ye, hist.T, norm=LogNorm(vmin=1), cmap="Greys",
                           shading="flat")
        fig.colorbar(im, ax=ax, label="particle samples")
        for (preset, label, color, ls), (_, r, t) in zip(CURVES, rows[1:1 + len(CURVES)]):
            ax.plot(r, t, color=color, ls=ls, lw=1.5, label=label)
        ax.plot(med[:, 0], med[:, 1], "o", color="C0", ms=3.5,
                label=f"median of {args.run.name}")
        for k, (run, m2) in enumerate(others):
            ax.plot(m2[:, 0], m2[:, 1], "s", mfc="none", color=f"C{4 + k}", ms=4,
                    label=f"median of {run.name}")
        ax.plot(track[:, 1], track[:, 2], "-", color="C3", lw=1.0,
                label="densest particle per snapshot")
        r_ad = np.geomspace(1e-13, grid[-1], 20)
        ax.plot(r_ad, T0 * 2 * (r_ad / 1e-13) ** (gamma - 1), ":", color="k", lw=1.0,
                label=rf"$\rho^{{{gamma - 1:.2g}}}$ (adiabatic, $\gamma$ = {gamma:.3g})")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\rho$ [g cm$^{-3}$]")
        ax.set_ylabel(r"$T_{\rm gas}$ [K]")
        ax.set_title(f"{args.run.name}: {nsnap} snapshots before the first sink"
                     if not args.all else f"{args.run.name}: {nsnap} snapshots", fontsize=10)
        ax.legend(fontsize=7.5, loc="upper left")
        fig.savefig(args.png, dpi=130)
        print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
