"""Sink mass functions against the reference IMFs, with the statistics to compare them.

Reference forms, as dN/dlog10 m (m in Msun), normalised here to one over [m_lo, m_hi]:

* Chabrier (2003, PASP 115, 763), eq. 17 and Table 1, single objects: a lognormal
  exp[-(log m - log m_c)^2 / (2 sigma^2)] with m_c = 0.079, sigma = 0.69 for m <= 1 and a
  power law m^-1.3 above (Salpeter's slope in log m), joined continuously at 1 Msun;
* Chabrier (2003) eq. 18, systems (unresolved binaries): m_c = 0.22, sigma = 0.57, m^-1.3;
* Chabrier (2005, ASSL 327, 41), the revised form for single objects: m_c = 0.20,
  sigma = 0.55, m^-1.35 above 1 Msun;
* Kroupa (2001, MNRAS 322, 231), eq. 2: dN/dm ~ m^-alpha with alpha = 0.3, 1.3, 2.3 on
  [0.01, 0.08), [0.08, 0.5), [0.5, inf), continuous (dN/dlog m ~ m^(1 - alpha));
* Salpeter (1955, ApJ 121, 161): alpha = 2.35 (used to show what a KS test rejects).

Each form's integral and CDF are exact (erf for the lognormal pieces, closed forms for the
power laws).  Samples are compared with the one-sample Kolmogorov-Smirnov test against each
form, and with each other by the two-sample KS and k-sample Anderson-Darling tests (Scholz &
Stephens 1987, JASA 82, 918) of scipy.stats.  Brown dwarfs are objects below 0.08 Msun.
"""
from __future__ import annotations

import itertools
import logging
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import optimize, special, stats

from .. import constants
from ..io.snapshot import load_snapshot
from ._output import format_table, save_figure, write_csv
from .runs import (AnalysisError, Run, TimeSpec, _matches, default_output_dir, find_runs,
                   param_label)
from .star_formation import SFE_TIMES, star_formation_history

log = logging.getLogger("starsph.analysis")

BROWN_DWARF_LIMIT = 0.08          # Msun, the hydrogen-burning limit
M_LO, M_HI = 0.01, 100.0          # default range of the reference forms, Msun
LN10 = math.log(10.0)


# ------------------------------------------------------------------------------ the forms
@dataclass(frozen=True)
class _Piece:
    start: float                  # log10 m where the piece starts
    kind: str                     # "lognormal" (centre, sigma) or "power" (x: ~ m^-x)
    params: tuple


class MassFunction:
    """A piecewise lognormal / power-law dN/dlog10 m, continuous, normalised to one over
    [m_lo, m_hi] (Msun).  ``pdf_log(l)`` is per unit log10 m; ``cdf(m)``; ``sample(n)``."""

    def __init__(self, name, label, pieces, m_lo=M_LO, m_hi=M_HI, peak=None):
        if not (0 < m_lo < m_hi and math.isfinite(m_hi)):
            raise ValueError(f"{name}: need 0 < m_lo < m_hi, got {m_lo}, {m_hi}")
        self.name, self.label = name, label
        self.m_lo, self.m_hi = float(m_lo), float(m_hi)
        self.l_lo, self.l_hi = math.log10(m_lo), math.log10(m_hi)
        self.pieces = tuple(pieces)
        self.peak = peak                          # stated mode of dN/dlog m, Msun
        amps = [1.0]                              # continuity fixes each later amplitude
        for prev, piece in zip(self.pieces[:-1], self.pieces[1:]):
            left = amps[-1] * self._unit(prev, piece.start)
            amps.append(left / self._unit(piece, piece.start))
        self._amps = tuple(amps)
        self._norm = 1.0
        self._norm = float(self._cumulative(np.array(self.l_hi)))

    # shape of one piece with unit amplitude, and its integral from a to b
    @staticmethod
    def _unit(piece, l):
        if piece.kind == "lognormal":
            centre, sigma = piece.params
            return np.exp(-0.5 * ((np.asarray(l) - centre) / sigma) ** 2)
        (x,) = piece.params
        return 10.0 ** (-x * np.asarray(l))

    @staticmethod
    def _unit_integral(piece, a, b):
        if piece.kind == "lognormal":
            centre, sigma = piece.params
            s = sigma * math.sqrt(2.0)
            return sigma * math.sqrt(math.pi / 2.0) * (special.erf((b - centre) / s)
                                                        - special.erf((a - centre) / s))
        (x,) = piece.params
        if x == 0.0:
            return b - a
        return (10.0 ** (-x * a) - 10.0 ** (-x * b)) / (x * LN10)

    def _bounds(self, k):
        lo = max(self.pieces[k].start, self.l_lo) if k else self.l_lo
        hi = self.pieces[k + 1].start if k + 1 < len(self.pieces) else self.l_hi
        return lo, min(hi, self.l_hi)

    def pdf_log(self, logm):
        """dN/dlog10 m per object at log10 m (zero outside [m_lo, m_hi])."""
        l = np.asarray(logm, dtype=np.float64)
        out = np.zeros_like(l)
        for k, piece in enumerate(self.pieces):
            lo, hi = self._bounds(k)
            sel = (l >= lo) & ((l < hi) | ((k == len(self.pieces) - 1) & (l <= hi)))
            out[sel] = self._amps[k] * self._unit(piece, l[sel])
        return out / self._norm

    def _cumulative(self, l):
        l = np.clip(np.asarray(l, dtype=np.float64), self.l_lo, self.l_hi)
        total = np.zeros_like(l)
        for k, piece in enumerate(self.pieces):
            lo, hi = self._bounds(k)
            if hi <= lo:
                continue
            top = np.clip(l, lo, hi)
            total += self._amps[k] * self._unit_integral(piece, lo, top)
        return total / self._norm

    def cdf(self, m):
        """Fraction of objects below mass ``m`` (Msun)."""
        m = np.asarray(m, dtype=np.float64)
        with np.errstate(divide="ignore"):
            return self._cumulative(np.log10(np.maximum(m, 1e-300)))

    def ppf(self, u):
        """Mass (Msun) below which a fraction ``u`` lies (inverse of :meth:`cdf`)."""
        grid = np.linspace(self.l_lo, self.l_hi, 1 << 15)
        c = self._cumulative(grid)
        u = np.asarray(u, dtype=np.float64)
        l0 = np.interp(u, c, grid)
        # one Newton step on the exact CDF removes the interpolation error
        f = self.pdf_log(l0)
        l1 = np.where(f > 0, l0 - (self._cumulative(l0) - u) / np.where(f > 0, f, 1.0), l0)
        return 10.0 ** np.clip(l1, self.l_lo, self.l_hi)

    def sample(self, n, rng=None):
        """``n`` masses (Msun) drawn by inverse transform."""
        rng = np.random.default_rng(rng)
        return self.ppf(rng.uniform(0.0, 1.0, int(n)))

    def truncated(self, m_lo, m_hi) -> "MassFunction":
        return MassFunction(self.name, self.label, self.pieces, m_lo, m_hi, self.peak)

    def __repr__(self):
        return f"MassFunction({self.name!r}, m in [{self.m_lo:g}, {self.m_hi:g}] Msun)"


def chabrier_form(name, label, m_c, sigma, x, m_lo=M_LO, m_hi=M_HI) -> MassFunction:
    """Lognormal (m_c, sigma in dex) up to 1 Msun, ~ m^-x in dN/dlog m above it."""
    return MassFunction(name, label, (_Piece(-np.inf, "lognormal", (math.log10(m_c), sigma)),
                                      _Piece(0.0, "power", (x,))), m_lo, m_hi, peak=m_c)


def power_law_form(name, label, breaks, alphas, m_lo=M_LO, m_hi=M_HI, peak=None):
    """dN/dm ~ m^-alpha_k between ``breaks`` (Msun), i.e. dN/dlog m ~ m^(1 - alpha_k)."""
    starts = (-np.inf, *(math.log10(b) for b in breaks))
    return MassFunction(name, label, tuple(_Piece(s, "power", (a - 1.0,))
                                           for s, a in zip(starts, alphas)), m_lo, m_hi, peak)


def reference_imfs(m_lo=M_LO, m_hi=M_HI) -> dict[str, MassFunction]:
    """The four references the figures and tables use, normalised over [m_lo, m_hi]."""
    return {
        "chabrier03_single": chabrier_form("chabrier03_single", "Chabrier (2003) single",
                                           0.079, 0.69, 1.3, m_lo, m_hi),
        "chabrier03_system": chabrier_form("chabrier03_system", "Chabrier (2003) systems",
                                           0.22, 0.57, 1.3, m_lo, m_hi),
        "chabrier05": chabrier_form("chabrier05", "Chabrier (2005)", 0.20, 0.55, 1.35,
                                    m_lo, m_hi),
        "kroupa01": power_law_form("kroupa01", "Kroupa (2001)", (0.08, 0.5), (0.3, 1.3, 2.3),
                                   m_lo, m_hi, peak=0.08),
    }


def salpeter(m_lo=0.1, m_hi=M_HI) -> MassFunction:
    return power_law_form("salpeter55", "Salpeter (1955)", (), (2.35,), m_lo, m_hi)


# ------------------------------------------------------------------------------ statistics
def fit_lognormal(masses, m_lo=M_LO, m_break=1.0):
    """Maximum-likelihood (m_c, sigma) of a lognormal in log10 m fitted to the masses in
    [m_lo, m_break] (a normal truncated to that interval): the Chabrier body without the
    power-law tail.  Returns (nan, nan) with fewer than 10 masses there."""
    l = np.log10(np.asarray(masses, dtype=np.float64))
    a, b = math.log10(m_lo), math.log10(m_break)
    l = l[(l >= a) & (l <= b)]
    if l.size < 10:
        return math.nan, math.nan

    def nll(p):
        mu, log_s = p
        s = math.exp(log_s)
        z = special.ndtr((b - mu) / s) - special.ndtr((a - mu) / s)
        if not z > 0:
            return 1e300
        return -(np.sum(-0.5 * ((l - mu) / s) ** 2) - l.size * (math.log(s) + math.log(z)))

    start = (float(np.mean(l)), math.log(max(float(np.std(l)), 1e-3)))
    res = optimize.minimize(nll, start, method="Nelder-Mead",
                            options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": 4000})
    return 10.0 ** res.x[0], math.exp(res.x[1])


def sample_statistics(masses) -> dict:
    """N, median, mean and sigma of log10 m, brown-dwarf fraction (m < 0.08 Msun), the
    stars-to-brown-dwarfs ratio and a lognormal fit (:func:`fit_lognormal`)."""
    m = np.asarray(masses, dtype=np.float64)
    n = int(m.size)
    if n == 0:
        nan = math.nan
        return {"N": 0, "median_Msun": nan, "mean_logm": nan, "sigma_logm": nan,
                "f_BD": nan, "stars_per_BD": nan, "mc_fit_Msun": nan, "sigma_fit": nan}
    l = np.log10(m)
    nbd = int(np.sum(m < BROWN_DWARF_LIMIT))
    mc, sigma = fit_lognormal(m)
    return {"N": n, "median_Msun": float(np.median(m)), "mean_logm": float(l.mean()),
            "sigma_logm": float(l.std(ddof=1)) if n > 1 else math.nan,
            "f_BD": nbd / n, "stars_per_BD": (n - nbd) / nbd if nbd else math.inf,
            "mc_fit_Msun": mc, "sigma_fit": sigma}


def ks_against(masses, form: MassFunction):
    """One-sample KS test of the masses against ``form``: (D, p); NaNs without masses."""
    m = np.asarray(masses, dtype=np.float64)
    if m.size == 0:
        return math.nan, math.nan
    res = stats.kstest(m, form.cdf)
    return float(res.statistic), float(res.pvalue)


def two_sample_tests(a, b) -> dict:
    """Two-sample KS (D, p) and k-sample Anderson-Darling (statistic, p) of two mass
    samples; the AD p-value is scipy's interpolation, limited to [0.001, 0.25]."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    out = {"N_a": int(a.size), "N_b": int(b.size), "KS_D": math.nan, "KS_p": math.nan,
           "AD_stat": math.nan, "AD_p": math.nan}
    if a.size < 1 or b.size < 1:
        return out
    ks = stats.ks_2samp(a, b)
    out["KS_D"], out["KS_p"] = float(ks.statistic), float(ks.pvalue)
    if a.size >= 2 and b.size >= 2 and np.unique(np.concatenate((a, b))).size > 1:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")     # "p-value capped/floored": the limits above
            ad = stats.anderson_ksamp([a, b])
        out["AD_stat"], out["AD_p"] = float(ad.statistic), float(ad.pvalue)
    return out


def log_bins(masses, width=0.2):
    """Edges in log10 m, multiples of ``width`` dex, covering the masses."""
    if not (width > 0 and math.isfinite(width)):
        raise AnalysisError(f"bad bin width {width!r}: give a positive number of dex")
    l = np.log10(np.asarray(masses, dtype=np.float64))
    if l.size == 0:
        return np.array([-1.0, -1.0 + width])
    lo = math.floor(l.min() / width + 1e-9) * width
    hi = max(math.ceil(l.max() / width - 1e-9) * width, lo + width)
    if np.any(l >= hi):
        hi += width
    return lo + width * np.arange(round((hi - lo) / width) + 1)


def histogram(masses, edges):
    """dN/dlog10 m in each bin and its Poisson error sqrt(N)/dlog m."""
    counts, _ = np.histogram(np.log10(np.asarray(masses, dtype=np.float64)), edges)
    width = np.diff(edges)
    return counts, counts / width, np.sqrt(counts) / width


# ------------------------------------------------------------------------------ campaign
@dataclass
class Sample:
    """Sink masses (Msun) of one member at one snapshot, or pooled over several."""

    name: str
    label: str
    masses: np.ndarray
    runs: list = field(default_factory=list)
    sinks: list = field(default_factory=list)        # rows for the sink CSV
    sfe: dict = field(default_factory=dict)          # t/t_ff -> SFE
    time_tff: float = math.nan
    time_myr: float = math.nan


def member_sample(run: Run, spec: TimeSpec) -> Sample:
    """The sinks of ``run``'s snapshot nearest ``spec`` (masses exactly as stored)."""
    info = run.snapshot_at(spec)
    snap = load_snapshot(info.path)
    units = snap.units
    sinks = snap.sinks
    m_code = np.asarray(sinks.get("m", np.zeros(0)), dtype=np.float64)
    ids = np.asarray(sinks.get("id", np.arange(m_code.size)), dtype=np.int64)
    births = np.asarray(sinks.get("tbirth", np.full(m_code.size, np.nan)), dtype=np.float64)
    m_msun = m_code * units.umass / constants.solar_mass
    t_tff = snap.time / run.t_ff if run.t_ff else math.nan
    rows = [{"member": run.name, **run.params, "snapshot": info.path.name,
             "t_code": float(snap.time), "t_tff": t_tff, "t_Myr": float(run.myr(snap.time)),
             "sink_id": int(i), "m_code": float(mc), "m_Msun": float(ms),
             "tbirth_tff": float(tb / run.t_ff) if run.t_ff else math.nan}
            for i, mc, ms, tb in zip(ids, m_code, m_msun, births)]
    hist = star_formation_history(run)
    return Sample(run.name, run.label if run.params else run.name, m_msun, [run], rows,
                  {x: hist.sfe_at_tff(x) for x in SFE_TIMES}, t_tff,
                  float(run.myr(snap.time)))


def pooled_sample(name, label, samples) -> Sample:
    """Masses of several members together; SFE = sum M_sinks / sum M_cloud."""
    masses = np.concatenate([s.masses for s in samples]) if samples else np.zeros(0)
    runs = [r for s in samples for r in s.runs]
    sfe = {}
    for x in SFE_TIMES:
        total = sum(s.runs[0].cloud_mass * s.runs[0].units.umass for s in samples)
        msink = [s.sfe[x] * s.runs[0].cloud_mass * s.runs[0].units.umass for s in samples]
        sfe[x] = sum(msink) / total if total > 0 else math.nan
    return Sample(name, label, masses, runs, [], sfe)


def _stat_row(sample: Sample, refs) -> dict:
    row = {"sample": sample.name, "label": sample.label, "members": len(sample.runs),
           "t_tff": sample.time_tff, "t_Myr": sample.time_myr,
           **sample_statistics(sample.masses)}
    for x in SFE_TIMES:
        row[f"SFE_{x:g}tff"] = sample.sfe.get(x, math.nan)
    for key, form in refs.items():
        d, p = ks_against(sample.masses, form)
        row[f"KS_D_{key}"], row[f"KS_p_{key}"] = d, p
    return row


def _mass_axis(ax, lo, hi):
    """Log mass axis from 10^lo to 10^hi Msun labelled 0.01, 0.1, 1, 10."""
    from matplotlib.ticker import FuncFormatter, NullFormatter
    ax.set_xscale("log")
    ax.set_xlim(10 ** lo, 10 ** hi)
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())


def _plot_range(samples, refs):
    """log10 m limits: the references' lower end (brown dwarfs in view) to above the data."""
    allm = np.concatenate([s.masses for s in samples])
    first = next(iter(refs.values()))
    top = max(1.0, math.log10(allm.max()) + 0.5) if allm.size else 1.0
    return first.l_lo, min(first.l_hi, top)


def imf_histogram_figure(samples, refs, path, width=0.2, title=None) -> Path:
    """dN/dlog10 m per sample with Poisson error bars sqrt(N)/dlog m, and the reference forms
    scaled to the sample's number of objects (linear axes, as in Price & Bate 2008)."""
    from ..problems._report import pyplot
    plt = pyplot()
    n = len(samples)
    ncol = min(3, n)
    nrow = math.ceil(n / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.4 * nrow), squeeze=False,
                             layout="constrained", sharex=True)
    allm = np.concatenate([s.masses for s in samples])
    edges = log_bins(allm if allm.size else np.array([0.1]), width)
    lo, hi = _plot_range(samples, refs)
    grid = np.linspace(lo, hi, 800)
    styles = ["-", "--", "-.", ":"]
    for k, sample in enumerate(samples):
        ax = axes[k // ncol][k % ncol]
        counts, dn, err = histogram(sample.masses, edges)
        nobj = sample.masses.size
        top = float(np.max(dn + err)) if dn.size else 1.0
        for (key, form), ls in zip(refs.items(), itertools.cycle(styles)):
            curve = nobj * form.pdf_log(grid)
            top = max(top, float(curve.max()))
            ax.plot(10 ** grid, curve, ls, color="0.35", lw=1.0, label=form.label)
        ax.stairs(dn, 10 ** edges, color="C0", lw=1.6, label="sinks")
        has = counts > 0
        centres = 10 ** (0.5 * (edges[1:] + edges[:-1]))
        ax.errorbar(centres[has], dn[has], yerr=err[has], fmt="none", ecolor="C0", capsize=2,
                    lw=1.0)
        ax.axvline(BROWN_DWARF_LIMIT, color="0.6", lw=0.8, ls=":")
        _mass_axis(ax, lo, hi)
        ax.set_ylim(0, 1.12 * max(top, 1e-9))
        ax.set_title(f"{sample.label}  (N = {nobj})", fontsize=9)
        if k % ncol == 0:
            ax.set_ylabel(r"$dN/d\log_{10} m$")
        if k + ncol >= n:
            ax.set_xlabel(r"$m$ [M$_\odot$]")
            ax.xaxis.set_tick_params(labelbottom=True)
        if k == 0:
            ax.legend(fontsize=7, loc="upper right", frameon=False)
    for k in range(n, nrow * ncol):
        axes[k // ncol][k % ncol].set_visible(False)
    if title:
        fig.suptitle(title, fontsize=11)
    return save_figure(fig, path)


def imf_cumulative_figure(samples, refs, path, title=None) -> Path:
    """Cumulative mass distributions of every sample beside the references' CDFs."""
    from ..problems._report import pyplot
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.6, 4.6), layout="constrained")
    lo, hi = _plot_range(samples, refs)
    grid = np.linspace(lo, hi, 800)
    for (key, form), ls in zip(refs.items(), itertools.cycle(["-", "--", "-.", ":"])):
        ax.plot(10 ** grid, form.cdf(10 ** grid), ls, color="0.45", lw=1.0, label=form.label)
    colours = plt.get_cmap("tab10")
    for k, sample in enumerate(samples):
        m = np.sort(sample.masses)
        if m.size == 0:
            continue
        pooled = len(sample.runs) > 1
        y = np.arange(1, m.size + 1) / m.size
        ax.step(np.concatenate(([10 ** lo], m, [10 ** hi])), np.concatenate(([0], y, [1])),
                where="post", color="k" if pooled else colours(k % 10),
                lw=2.2 if pooled else 1.3, label=f"{sample.label} (N = {m.size})",
                zorder=1 if pooled else 2)
    ax.axvline(BROWN_DWARF_LIMIT, color="0.6", lw=0.8, ls=":")
    _mass_axis(ax, lo, hi)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel(r"$m$ [M$_\odot$]")
    ax.set_ylabel(r"$N(<m)/N$")
    ax.legend(fontsize=7, loc="lower right", frameon=False)
    if title:
        ax.set_title(title, fontsize=10)
    return save_figure(fig, path)


@dataclass
class IMFResult:
    histograms: Path
    cumulative: Path
    sinks_csv: Path
    statistics_csv: Path
    two_sample_csv: Path
    samples: list
    rows: list
    pairs: list
    text: str


def _groups(runs, samples, group_by):
    """Pooled samples: one per value of ``group_by`` (with more than one member) and all."""
    pooled = []
    if group_by:
        for key in group_by:
            if not all(key in r.params for r in runs):
                columns = sorted({k for r in runs for k in r.params})
                raise AnalysisError(f"--group-by {key}: not a swept parameter of this campaign "
                                    f"(swept: {', '.join(columns) or 'none'})")
        values = []
        for r in runs:
            v = tuple(r.params[k] for k in group_by)
            if not any(all(_matches(a, b) for a, b in zip(v, w)) for w in values):
                values.append(v)
        for v in values:
            members = [s for s, r in zip(samples, runs)
                       if all(_matches(r.params[k], x) for k, x in zip(group_by, v))]
            if len(members) > 1:
                label = ", ".join(param_label(k, x) for k, x in zip(group_by, v))
                name = "+".join(s.name for s in members)
                pooled.append(pooled_sample(name, f"{label} (pooled)", members))
    if len(samples) > 1:
        pooled.append(pooled_sample("combined", "all members (pooled)", samples))
    return pooled


def _when(spec: TimeSpec) -> str:
    return "the last snapshot" if spec.last else f"t = {spec}"


def imf_analysis(path, time="last", out=None, select=(), group_by=(), name=None,
                 bin_width=0.2, m_range=(M_LO, M_HI)) -> IMFResult:
    """``analysis/imf.py`` and ``starsph analyse imf``: sink mass functions per member (at the
    snapshot nearest ``time``) and pooled, against the reference IMFs; writes
    ``OUT/imf_histograms.png``, ``OUT/imf_cumulative.png``, ``OUT/imf_sinks.csv`` (every sink,
    masses as stored), ``OUT/imf_statistics.csv`` and ``OUT/imf_two_sample.csv``."""
    m_lo, m_hi = (float(v) for v in m_range)
    if not (0 < m_lo < m_hi):
        raise AnalysisError(f"bad mass range {m_range}: need 0 < m_lo < m_hi (Msun)")
    spec = time if isinstance(time, TimeSpec) else TimeSpec.parse(time)
    runs = find_runs(path, select, name)
    out = Path(out) if out is not None else default_output_dir(path)
    refs = reference_imfs(m_lo, m_hi)
    samples = [member_sample(r, spec) for r in runs]
    pooled = _groups(runs, samples, tuple(group_by))
    everything = samples + pooled
    params = list(dict.fromkeys(k for r in runs for k in r.params))
    sink_rows = [row for s in samples for row in s.sinks]
    sinks_csv = write_csv(out / "imf_sinks.csv",
                          ["member", *params, "snapshot", "t_code", "t_tff", "t_Myr",
                           "sink_id", "m_code", "m_Msun", "tbirth_tff"], sink_rows)
    rows = [_stat_row(s, refs) for s in everything]
    columns = ["sample", "label", "members", "t_tff", "t_Myr", "N", "median_Msun",
               "mean_logm", "sigma_logm", "f_BD", "stars_per_BD", "mc_fit_Msun", "sigma_fit",
               *[f"SFE_{x:g}tff" for x in SFE_TIMES],
               *[f"KS_{w}_{k}" for k in refs for w in ("D", "p")]]
    stats_csv = write_csv(out / "imf_statistics.csv", columns, rows)
    pairs = []
    for a, b in itertools.combinations(everything, 2):
        if set(r.name for r in a.runs) & set(r.name for r in b.runs):
            continue                  # a member against a pool holding it: not independent
        pairs.append({"sample_a": a.name, "sample_b": b.name, **two_sample_tests(a.masses,
                                                                                  b.masses)})
    two_csv = write_csv(out / "imf_two_sample.csv",
                        ["sample_a", "sample_b", "N_a", "N_b", "KS_D", "KS_p", "AD_stat", "AD_p"],
                        pairs)
    what = Path(path).resolve().name
    hist_png = imf_histogram_figure(everything, refs, out / "imf_histograms.png", bin_width,
                                    title=f"{what}: sink mass functions at {_when(spec)}")
    cum_png = imf_cumulative_figure(everything, refs, out / "imf_cumulative.png",
                                    title=f"{what}: cumulative sink mass functions at {_when(spec)}")
    shown = ["sample", "N", "median_Msun", "mean_logm", "sigma_logm", "f_BD", "stars_per_BD",
             *[f"SFE_{x:g}tff" for x in SFE_TIMES], *[f"KS_p_{k}" for k in refs]]
    text = format_table(shown, rows)
    if pairs:
        text += "\n\n" + format_table(["sample_a", "sample_b", "N_a", "N_b", "KS_D", "KS_p",
                                       "AD_stat", "AD_p"], pairs)
    return IMFResult(hist_png, cum_png, sinks_csv, stats_csv, two_csv, everything, rows, pairs,
                     text)
