"""Star-formation histories: the number of sinks and the star-formation efficiency
SFE = M_sinks / M_cloud against t / t_ff (Price & Bate 2008, MNRAS 385, 1820;
Bate, Bonnell & Bromm 2003, MNRAS 339, 577), from each run's sink log (a row per sink per
.ev row, :mod:`starsph.sinks.log`), with the onset of star formation (the first sink's
formation time ``tbirth``; the first logged sink where no snapshot holds sinks yet).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import constants
from ..io.snapshot import load_snapshot
from ..sinks.log import read_sink_log
from ._output import format_table, save_figure, write_csv
from .runs import AnalysisError, Run, default_output_dir, find_runs

log = logging.getLogger("starsph.analysis")

#: times (in t_ff) at which the tables report the SFE
SFE_TIMES = (1.0, 1.2, 1.5)


@dataclass
class StarFormationHistory:
    """Step functions of time (code units): ``n[k]`` sinks holding ``mass[k]`` (code units)
    from ``time[k]`` until ``time[k + 1]``; the run covers [0, ``t_end``]."""

    run: Run
    time: np.ndarray
    n: np.ndarray
    mass: np.ndarray
    t_end: float
    onset: float | None                   # code units; None if no sink formed
    source: str                           # "sink log" or "snapshots"

    @property
    def sfe(self) -> np.ndarray:
        return self.mass / self.run.cloud_mass

    def at(self, t: float):
        """(N, SFE) at code time ``t``; NaNs past the end of the run."""
        if t > self.t_end * (1 + 1e-9) or t < 0:
            return math.nan, math.nan
        k = np.searchsorted(self.time, t * (1 + 1e-12), side="right") - 1
        if k < 0:
            return 0, 0.0
        return int(self.n[k]), float(self.sfe[k])

    def sfe_at_tff(self, x: float) -> float:
        return math.nan if self.run.t_ff is None else self.at(x * self.run.t_ff)[1]


def _from_log(run: Run):
    data = read_sink_log(run.sink_log)
    if len(data["time"]) == 0:
        return np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0)
    times, inverse = np.unique(data["time"], return_inverse=True)
    n = np.bincount(inverse, minlength=len(times))
    mass = np.bincount(inverse, weights=data["m"], minlength=len(times))
    return times, n, mass


def star_formation_history(run: Run) -> StarFormationHistory:
    """The run's history from its sink log (from its snapshots if it has no log)."""
    last = load_snapshot(run.snapshots[-1].path)
    births = np.asarray(last.sinks.get("tbirth", ()), dtype=np.float64)
    t_end = run.snapshots[-1].time
    if run.sink_log.is_file():
        try:
            times, n, mass = _from_log(run)
        except ValueError as exc:
            raise AnalysisError(f"{run.sink_log}: {exc}; is this a starsph sink log?") from None
        source = "sink log"
    else:
        if len(last.sinks.get("m", ())):
            log.warning("%s: no sink log %s; the history has only the snapshots' times",
                        run.name, run.sink_log.name)
        rows = []
        for info in run.snapshots:
            m = load_snapshot(info.path).sinks.get("m", np.zeros(0))
            rows.append((info.time, len(m), float(np.sum(m))))
        times, n, mass = (np.array(c) for c in zip(*rows))
        keep = n > 0
        times, n, mass = times[keep], n[keep].astype(np.int64), mass[keep]
        source = "snapshots"
    if len(times):
        t_end = max(t_end, float(times[-1]))
    onset = float(births.min()) if births.size else (float(times[0]) if len(times) else None)
    # the history starts with no sinks at t = 0
    if not len(times) or times[0] > 0:
        times = np.concatenate(([0.0], times))
        n = np.concatenate(([0], n))
        mass = np.concatenate(([0.0], mass))
    return StarFormationHistory(run, np.asarray(times, dtype=np.float64),
                                np.asarray(n, dtype=np.int64),
                                np.asarray(mass, dtype=np.float64), float(t_end), onset, source)


def summary_row(hist: StarFormationHistory) -> dict:
    run = hist.run
    units = run.units
    row = {"member": run.name, **run.params,
           "t_ff_Myr": run.t_ff_myr,
           "M_cloud_Msun": run.cloud_mass * units.umass / constants.solar_mass,
           "onset_tff": (hist.onset / run.t_ff if hist.onset is not None and run.t_ff
                         else math.nan),
           "onset_Myr": float(run.myr(hist.onset)) if hist.onset is not None else math.nan,
           "t_end_tff": hist.t_end / run.t_ff if run.t_ff else math.nan,
           "N_sinks_end": int(hist.n[-1]),
           "M_sinks_end_Msun": float(hist.mass[-1]) * units.umass / constants.solar_mass,
           "SFE_end": float(hist.sfe[-1])}
    for x in SFE_TIMES:
        row[f"SFE_{x:g}tff"] = hist.sfe_at_tff(x)
    return row


def star_formation_figure(histories, path, title=None) -> Path:
    """N_sinks and SFE (per cent) against t / t_ff for every member on one figure, the onset
    of each marked; a top axis in Myr when the members share one t_ff."""
    from ..problems._report import pyplot
    plt = pyplot()
    fig, (ax_n, ax_e) = plt.subplots(2, 1, sharex=True, figsize=(7.0, 6.2), layout="constrained")
    tffs = [h.run.t_ff for h in histories]
    use_tff = all(t is not None for t in tffs)
    colours = plt.get_cmap("tab10" if len(histories) <= 10 else "viridis")
    for k, h in enumerate(histories):
        run = h.run
        colour = colours(k if len(histories) <= 10 else k / max(1, len(histories) - 1))
        scale = (1.0 / run.t_ff) if use_tff else run.units.utime / (1e6 * constants.year)
        t = np.append(h.time, h.t_end) * scale
        label = run.label if run.params else run.name
        if h.onset is not None:
            onset = h.onset * scale
            label += f" (onset {onset:.2f}" + (r" $t_{\rm ff}$)" if use_tff else " Myr)")
        ax_n.step(t, np.append(h.n, h.n[-1]), where="post", color=colour, label=label)
        ax_e.step(t, 100 * np.append(h.sfe, h.sfe[-1]), where="post", color=colour)
        if h.onset is not None:
            ax_n.plot([h.onset * scale], [0], marker="^", color=colour, ms=7, clip_on=False,
                      zorder=5)
    ax_n.set_ylabel(r"number of sinks")
    ax_n.yaxis.get_major_locator().set_params(integer=True)
    ax_n.set_ylim(-0.03 * max(1, max(int(h.n.max()) for h in histories)),
                  1.08 * max(1, max(int(h.n.max()) for h in histories)))
    ax_e.set_ylabel(r"SFE = $M_{\rm sinks}/M_{\rm cloud}$ [%]")
    top = 100 * max(float(h.sfe.max()) for h in histories)
    ax_e.set_ylim(-0.03 * max(top, 1.0), 1.08 * max(top, 1.0))
    ax_e.set_xlabel(r"$t / t_{\rm ff}$" if use_tff else "t [Myr]")
    ax_e.set_xlim(left=0)
    for x in SFE_TIMES if use_tff else ():
        ax_e.axvline(x, color="0.8", lw=0.8, zorder=0)
    if use_tff and np.allclose(tffs, tffs[0], rtol=1e-6):
        tff_myr = histories[0].run.t_ff_myr
        top = ax_n.secondary_xaxis("top", functions=(lambda x: x * tff_myr,
                                                     lambda m: m / tff_myr))
        top.set_xlabel(rf"t [Myr]   ($t_{{\rm ff}}$ = {tff_myr:.4g} Myr)")
    ax_n.legend(fontsize=8, loc="upper left", frameon=False)
    if title:
        fig.suptitle(title, fontsize=11)
    return save_figure(fig, path)


@dataclass
class StarFormationResult:
    figure: Path
    table: Path
    series: Path
    histories: list
    rows: list
    text: str


def star_formation(path, out=None, select=(), name=None) -> StarFormationResult:
    """``analysis/star_formation.py`` and ``starsph analyse star-formation``: the figure
    ``OUT/star_formation.png``, the table ``OUT/star_formation.csv`` (one row per member) and
    the time series ``OUT/star_formation_history.csv``."""
    runs = find_runs(path, select, name)
    out = Path(out) if out is not None else default_output_dir(path)
    histories = [star_formation_history(r) for r in runs]
    rows = [summary_row(h) for h in histories]
    params = list(dict.fromkeys(k for r in runs for k in r.params))
    columns = ["member", *params, "t_ff_Myr", "M_cloud_Msun", "onset_tff", "onset_Myr",
               "t_end_tff", "N_sinks_end", "M_sinks_end_Msun", "SFE_end",
               *[f"SFE_{x:g}tff" for x in SFE_TIMES]]
    table = write_csv(out / "star_formation.csv", columns, rows)
    series_rows = []
    for h in histories:
        run = h.run
        for t, n, m, e in zip(h.time, h.n, h.mass, h.sfe):
            series_rows.append({"member": run.name, "t_code": float(t),
                                "t_tff": float(t / run.t_ff) if run.t_ff else math.nan,
                                "t_Myr": float(run.myr(t)), "N_sinks": int(n),
                                "M_sinks_Msun": float(m) * run.units.umass / constants.solar_mass,
                                "SFE": float(e)})
    series = write_csv(out / "star_formation_history.csv",
                       ["member", "t_code", "t_tff", "t_Myr", "N_sinks", "M_sinks_Msun", "SFE"],
                       series_rows)
    figure = star_formation_figure(histories, out / "star_formation.png",
                                   title=f"{Path(path).resolve().name}: star formation")
    shown = ["member", *params, "onset_tff", "onset_Myr", "N_sinks_end", "SFE_end",
             *[f"SFE_{x:g}tff" for x in SFE_TIMES]]
    text = format_table(shown, rows, {"onset_Myr": ".4f"})
    return StarFormationResult(figure, table, series, histories, rows, text)
