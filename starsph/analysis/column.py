"""Column-density maps of runs and campaigns: chunked snapshot reading, FITS images with a
linear WCS, and the members-by-times grid figure.

The projection is :func:`starsph.render.maps.column_map_chunks` (the exact line-of-sight
integral of each particle's kernel, Price 2007, PASA 24, 159, section 3; particles smaller than
a pixel keep their mass; periodic boxes wrap the kernels across their edges).  Snapshots are
read ``chunk_size`` particles at a time and checked against their stored sha256 checksums on
the way, so a 10^7-particle map needs the image plus one chunk of memory.  The molecular
column is N(H2) = Sigma / (mu_H2 m_H) with mu_H2 = 2.8, the mean mass per hydrogen molecule
for a hydrogen mass fraction X = 0.71 (Kauffmann et al. 2008, A&A 487, 993, appendix A.1).
"""
from __future__ import annotations

import datetime
import hashlib
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__, constants
from ..io.snapshot import CHECKSUM_ATTR, SnapshotError, _open_snapshot, _text, load_snapshot
from ..kernels.shapes import kernel_info
from ..render.maps import column_map_chunks
from ._output import atomic_path, save_figure
from .runs import MYR, AnalysisError, Run, TimeSpec, find_runs, default_output_dir, parse_times

log = logging.getLogger("starsph.analysis")

AXES = {"x": 0, "y": 1, "z": 2}
LENGTH_UNITS = {"pc": constants.pc, "au": constants.au}
FITS_LENGTH_UNITS = {"pc": "pc", "au": "AU"}       # FITS WCS Paper I spellings
MU_H2 = 2.8
DEFAULT_CHUNK = 1 << 20


# ------------------------------------------------------------------------------- reading
def _digest_start(ds) -> "hashlib._Hash":
    """sha256 state after the dtype and shape, as ``starsph.io.snapshot._digest`` starts."""
    h = hashlib.sha256()
    h.update(np.dtype(ds.dtype).newbyteorder("<").str.encode())
    h.update(repr(ds.shape).encode())
    return h


def iter_particle_chunks(path, names=("xyz", "m", "h"), chunk_size: int = DEFAULT_CHUNK):
    """Yield tuples of ``/particles/<name>`` arrays (code units, vectors (n, 3)), ``chunk_size``
    rows at a time, checking each dataset's checksum once it has been read in full.

    Raises :class:`SnapshotError` naming the file for a missing dataset or a checksum
    mismatch (after the last chunk: a map made from a corrupt file is never returned)."""
    if int(chunk_size) < 1:
        raise ValueError(f"chunk_size must be >= 1, got {chunk_size}")
    chunk_size = int(chunk_size)
    with _open_snapshot(path) as f:
        datasets = []
        for name in names:
            ds = f.get(f"particles/{name}")
            if ds is None:
                raise SnapshotError(f"{path}: missing dataset /particles/{name}")
            datasets.append(ds)
        n = datasets[0].shape[0]
        for name, ds in zip(names, datasets):
            if ds.shape[0] != n:
                raise SnapshotError(f"{path}: /particles/{name} has {ds.shape[0]} rows, "
                                    f"/particles/{names[0]} has {n}")
        hashes = [_digest_start(ds) if CHECKSUM_ATTR in ds.attrs else None for ds in datasets]
        for start in range(0, n, chunk_size):
            stop = min(start + chunk_size, n)
            chunk = []
            for ds, h in zip(datasets, hashes):
                data = np.asarray(ds[start:stop])
                if h is not None:
                    le = np.ascontiguousarray(data.astype(data.dtype.newbyteorder("<"),
                                                          copy=False))
                    h.update(le.reshape(-1).view(np.uint8))
                chunk.append(data)
            yield tuple(chunk)
        for name, ds, h in zip(names, datasets, hashes):
            if h is not None and h.hexdigest() != _text(ds.attrs[CHECKSUM_ATTR]):
                raise SnapshotError(f"{path}: checksum mismatch in /particles/{name}: "
                                    "the file is corrupt")


# ------------------------------------------------------------------------------- maps
@dataclass
class ColumnDensityMap:
    """Sigma (g cm^-2) on an (ny, nx) grid; ``extent`` (xmin, xmax, ymin, ymax) in cm of the
    image edges; pixel (i, j) covers [xmin + i dx, xmin + (i + 1) dx] and likewise in y."""

    sigma: np.ndarray
    extent: tuple
    axis: int
    snapshot: Path
    time: float                        # code units
    run: Run | None = None
    sinks_xyz: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))   # cm
    sinks_m: np.ndarray = field(default_factory=lambda: np.zeros(0))          # g
    sinks_id: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    npart: int = 0
    kernel: str = "cubic"
    periodic: tuple = (False, False)
    units: object = None

    @property
    def plane(self) -> tuple[int, int]:
        ia, ib = [k for k in range(3) if k != self.axis]
        return ia, ib

    @property
    def pixel_size(self) -> tuple[float, float]:
        ny, nx = self.sigma.shape
        return ((self.extent[1] - self.extent[0]) / nx, (self.extent[3] - self.extent[2]) / ny)

    @property
    def mass(self) -> float:
        """Mass in the map, g: sum of Sigma times the pixel area."""
        dx, dy = self.pixel_size
        return float(self.sigma.sum() * dx * dy)

    def nh2(self, mu_h2: float = MU_H2) -> np.ndarray:
        """N(H2) in cm^-2 = Sigma / (mu_H2 m_H) (Kauffmann et al. 2008, appendix A)."""
        return self.sigma / (mu_h2 * constants.m_H)

    @property
    def time_myr(self) -> float:
        return self.time * self.units.utime / MYR


def _bounds(path, chunk_size, radkern):
    """Lower and upper corners (code units) of every particle's kernel support."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for xyz, h in iter_particle_chunks(path, ("xyz", "h"), chunk_size):
        support = radkern * h[:, None]
        lo = np.minimum(lo, (xyz - support).min(axis=0))
        hi = np.maximum(hi, (xyz + support).max(axis=0))
    return lo, hi


def snapshot_column_density(path, extent_cm=None, npix=512, axis=2, run: Run | None = None,
                            chunk_size: int = DEFAULT_CHUNK) -> ColumnDensityMap:
    """The column density of one snapshot along ``axis`` over ``extent_cm`` (cm; default the
    periodic box, else the particles' bounds), with the box's periodic in-plane axes wrapped."""
    snap = load_snapshot(path)
    units = snap.units
    ia, ib = [k for k in range(3) if k != axis]
    box = snap.box
    kernel = str(snap.header.get("kernel", "cubic"))
    period = (0.0, 0.0)
    periodic = (False, False)
    if box is not None:
        periodic = (bool(box.periodic[ia]), bool(box.periodic[ib]))
        period = tuple(float(box.size[k]) if p else 0.0 for k, p in zip((ia, ib), periodic))
    if extent_cm is None:
        if box is not None:
            extent = (box.lo[ia], box.hi[ia], box.lo[ib], box.hi[ib])
        else:
            lo, hi = _bounds(path, chunk_size, kernel_info(kernel).radkern)
            extent = (lo[ia], hi[ia], lo[ib], hi[ib])
    else:
        extent = tuple(float(e) / units.udist for e in extent_cm)

    def chunks():
        for xyz, m, h in iter_particle_chunks(path, ("xyz", "m", "h"), chunk_size):
            yield xyz.T, m, h

    sigma = column_map_chunks(chunks(), extent, npix, axis=axis, kernel=kernel, period=period)
    sinks = snap.sinks
    nsinks = len(sinks.get("m", ()))
    return ColumnDensityMap(
        sigma=sigma * (units.umass / units.udist**2),
        extent=tuple(float(e) * units.udist for e in extent), axis=axis, snapshot=Path(path),
        time=float(snap.time), run=run,
        sinks_xyz=np.asarray(sinks["xyz"]).reshape(nsinks, 3) * units.udist if nsinks
        else np.zeros((0, 3)),
        sinks_m=np.asarray(sinks["m"]) * units.umass if nsinks else np.zeros(0),
        sinks_id=np.asarray(sinks.get("id", np.arange(nsinks)), dtype=np.int64),
        npart=snap.n, kernel=kernel, periodic=periodic, units=units)


# ------------------------------------------------------------------------------- extents
def parse_extent(text, unit: str = "pc"):
    """``None`` (default), ``'box'``, a full width ``'0.12'`` centred on the origin, or
    ``'xmin,xmax,ymin,ymax'``; numbers in ``unit`` (pc or au).  Returns cm or a keyword."""
    if text is None or str(text).strip() == "":
        return None
    text = str(text).strip()
    if text.lower() == "box":
        return "box"
    scale = LENGTH_UNITS[unit]
    try:
        values = [float(v) for v in text.replace(" ", ",").split(",") if v]
    except ValueError:
        values = []
    if len(values) == 1 and values[0] > 0 and math.isfinite(values[0]):
        w = 0.5 * values[0] * scale
        return (-w, w, -w, w)
    if len(values) == 4 and values[1] > values[0] and values[3] > values[2] \
            and all(math.isfinite(v) for v in values):
        return tuple(v * scale for v in values)
    raise AnalysisError(f"bad --extent {text!r}: give a width (0.12), four numbers "
                        f"xmin,xmax,ymin,ymax with max > min (in {unit}), or 'box'")


def default_extent(runs) -> tuple | None:
    """+-1.1 R of the largest cloud, centred on the origin (cm); None without a radius."""
    radii = [r.cloud_radius * r.units.udist for r in runs if r.cloud_radius is not None]
    if not radii:
        return None
    w = 1.1 * max(radii)
    return (-w, w, -w, w)


# ------------------------------------------------------------------------------- FITS
def _fits_value(value):
    if value is None:
        return "null"
    if isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def write_fits(cmap: ColumnDensityMap, path, unit: str = "pc", nh2: bool = False,
               mu_h2: float = MU_H2) -> Path:
    """The map as a FITS image with a linear WCS (CRPIX/CRVAL/CDELT/CUNIT in ``unit``: pixel
    centre i (1-based) at CRVAL + (i - CRPIX) CDELT, edges half a CDELT either side), BUNIT
    g cm-2, and the projection axis, time, run and its swept parameters; an optional 'NH2'
    image (cm-2) and a 'SINKS' table (positions in ``unit``, masses in Msun)."""
    from astropy.io import fits
    scale = LENGTH_UNITS[unit]
    ny, nx = cmap.sigma.shape
    dx, dy = cmap.pixel_size
    names = "xyz"
    ia, ib = cmap.plane
    run = cmap.run
    units = cmap.units
    hdr = fits.Header()
    hdr["WCSAXES"] = 2
    for k, (name, lo, d, n) in enumerate(((names[ia], cmap.extent[0], dx, nx),
                                          (names[ib], cmap.extent[2], dy, ny)), start=1):
        hdr[f"CTYPE{k}"] = (name.upper(), f"linear {name} coordinate")
        hdr[f"CUNIT{k}"] = FITS_LENGTH_UNITS[unit]
        hdr[f"CRPIX{k}"] = (1.0, "reference pixel: the centre of the first")
        hdr[f"CRVAL{k}"] = ((lo + 0.5 * d) / scale, f"{name} of the first pixel centre")
        hdr[f"CDELT{k}"] = (d / scale, "pixel size")
    hdr["BUNIT"] = ("g cm-2", "column density")
    hdr["BTYPE"] = "column density"
    hdr["PROJAXIS"] = (names[cmap.axis], "line of sight (projection axis)")
    hdr["PERIODIC"] = (bool(any(cmap.periodic)), "kernels wrapped across periodic edges")
    hdr["TIME"] = (cmap.time_myr, "[Myr] time of the snapshot")
    hdr["TIMEUNIT"] = "Myr"
    hdr["TCODE"] = (cmap.time, "time in code units")
    if run is not None and run.t_ff is not None:
        hdr["TFF"] = (run.t_ff_myr, "[Myr] free-fall time of the cloud")
        hdr["TTFF"] = (cmap.time / run.t_ff, "time in free-fall times")
    if run is not None:
        hdr["RUN"] = (run.name, "run (campaign member) name")
        hdr["MCLOUD"] = (run.cloud_mass * units.umass / constants.solar_mass,
                         "[Msun] cloud mass")
        for key, value in run.params.items():
            hdr[f"HIERARCH PARAM {key}"] = _fits_value(value)
    hdr["SNAPSHOT"] = (cmap.snapshot.name, "source snapshot")
    hdr["NPART"] = (int(cmap.npart), "gas particles")
    hdr["NSINKS"] = (int(len(cmap.sinks_m)), "sink particles")
    hdr["MSINKS"] = (float(cmap.sinks_m.sum() / constants.solar_mass), "[Msun] sink mass")
    hdr["MMAP"] = (cmap.mass / constants.solar_mass, "[Msun] gas mass in the map")
    hdr["KERNEL"] = (cmap.kernel, "SPH kernel of the projection")
    hdr["UDIST"] = (units.udist, "[cm] code length unit")
    hdr["UMASS"] = (units.umass, "[g] code mass unit")
    hdr["UTIME"] = (units.utime, "[s] code time unit")
    hdr["ORIGIN"] = f"starsph {__version__}"
    hdr["DATE"] = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S")
    hdus = [fits.PrimaryHDU(cmap.sigma.astype(np.float64), header=hdr)]
    if nh2:
        h2 = hdr.copy()
        h2["BUNIT"] = ("cm-2", "H2 column density")
        h2["BTYPE"] = "N(H2)"
        h2["MUH2"] = (mu_h2, "mean mass per H2 molecule / m_H (Kauffmann+08)")
        h2["EXTNAME"] = "NH2"
        hdus.append(fits.ImageHDU(cmap.nh2(mu_h2), header=h2, name="NH2"))
    cols = [fits.Column("id", "K", array=cmap.sinks_id)]
    for k, name in enumerate("xyz"):
        cols.append(fits.Column(name, "D", unit=FITS_LENGTH_UNITS[unit],
                                array=cmap.sinks_xyz[:, k] / scale))
    cols.append(fits.Column("m", "D", unit="solMass",
                            array=cmap.sinks_m / constants.solar_mass))
    hdus.append(fits.BinTableHDU.from_columns(cols, name="SINKS"))
    with atomic_path(path) as tmp:
        fits.HDUList(hdus).writeto(tmp, output_verify="exception")
    return Path(path)


# ------------------------------------------------------------------------------- figures
def _nice_length(width: float) -> float:
    """1, 2 or 5 times a power of ten, near a quarter of ``width``."""
    target = 0.25 * width
    power = 10.0 ** math.floor(math.log10(target))
    for step in (5.0, 2.0, 1.0):
        if step * power <= target * (1 + 1e-9):
            return step * power
    return power


def _format_length(value: float, unit: str) -> str:
    return f"{value:g} {unit}"


def shared_norm(maps, vmin=None, vmax=None, dynamic_range=1e4):
    """One logarithmic colour scale for all maps: the largest Sigma down to the 1st
    percentile of the positive pixels (no more than ``dynamic_range`` below the top)."""
    from matplotlib.colors import LogNorm
    values = [m.sigma[m.sigma > 0] for m in maps if m is not None]
    values = np.concatenate(values) if values else np.zeros(0)
    if values.size == 0:
        return LogNorm(vmin or 1e-4, vmax or 1.0)
    top = vmax if vmax is not None else float(values.max())
    bottom = vmin if vmin is not None else max(float(np.percentile(values, 1.0)),
                                               top / dynamic_range)
    if not bottom < top:
        bottom = top / 10.0
    return LogNorm(bottom, top)


def column_grid_figure(grid, runs, specs, path, unit="pc", nh2=False, mu_h2=MU_H2,
                       vmin=None, vmax=None, title=None, cmap="inferno") -> Path:
    """Members in rows, times in columns, one shared log colour scale and colour bar, sinks
    as circles, a scale bar in each row's first panel and the parameters in each row label.
    ``grid[i][j]`` is the map of ``runs[i]`` at ``specs[j]`` or None (past the run's end)."""
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    from ..problems._report import pyplot
    plt = pyplot()
    nrow, ncol = len(runs), len(specs)
    maps = [m for row in grid for m in row if m is not None]
    norm = shared_norm(maps, vmin, vmax)
    panel = 2.5
    fig, axes = plt.subplots(nrow, ncol, figsize=(panel * ncol + 1.6, panel * nrow + 0.7),
                             squeeze=False, layout="constrained")
    scale = LENGTH_UNITS[unit]
    image = None
    for i, run in enumerate(runs):
        for j, spec in enumerate(specs):
            ax = axes[i][j]
            ax.set_xticks([])
            ax.set_yticks([])
            cmapd = grid[i][j]
            if i == 0:
                ax.set_title("last snapshot" if spec.last else f"t = {spec}", fontsize=10)
            if j == 0:
                label = run.name if not run.params else f"{run.label}\n({run.name})"
                ax.set_ylabel(label, fontsize=9)
            if cmapd is None:
                ax.set_facecolor("0.85")
                ax.text(0.5, 0.5, "past the end\nof this run", ha="center", va="center",
                        transform=ax.transAxes, fontsize=8, color="0.3")
                continue
            ext = [e / scale for e in cmapd.extent]
            image = ax.imshow(np.where(cmapd.sigma > 0, cmapd.sigma, np.nan), origin="lower",
                              extent=ext, norm=norm, cmap=cmap, interpolation="nearest")
            ax.set_facecolor(plt.get_cmap(cmap)(0.0))
            ia, ib = cmapd.plane
            if len(cmapd.sinks_m):
                sx, sy = cmapd.sinks_xyz[:, ia] / scale, cmapd.sinks_xyz[:, ib] / scale
                inside = (sx >= ext[0]) & (sx <= ext[1]) & (sy >= ext[2]) & (sy <= ext[3])
                ax.scatter(sx[inside], sy[inside], s=16, facecolors="none",
                           edgecolors="#40e0ff", linewidths=0.9)
            ax.set_xlim(ext[0], ext[1])
            ax.set_ylim(ext[2], ext[3])
            text = f"{cmapd.time_myr:.3f} Myr"
            if run.t_ff is not None:
                text = f"{cmapd.time / run.t_ff:.2f} " + r"$t_{\rm ff}$" + "\n" + text
            nsink = len(cmapd.sinks_m)
            if nsink:
                text += f"\n{nsink} sink{'s' if nsink > 1 else ''}"
            ax.text(0.97, 0.97, text, ha="right", va="top", transform=ax.transAxes,
                    color="white", fontsize=7)
            if j == 0:
                length = _nice_length(ext[1] - ext[0])
                bar = AnchoredSizeBar(ax.transData, length, _format_length(length, unit),
                                      "lower left", pad=0.4, color="white", frameon=False,
                                      size_vertical=0.012 * (ext[3] - ext[2]),
                                      fontproperties={"size": 7})
                ax.add_artist(bar)
    if image is not None:
        cbar = fig.colorbar(image, ax=axes, location="right", shrink=min(1.0, 0.95),
                            aspect=25 * max(1, nrow) ** 0.5, pad=0.02)
        cbar.set_label(r"$\Sigma$ [g cm$^{-2}$]")
        if nh2:
            f = mu_h2 * constants.m_H
            sec = cbar.ax.secondary_yaxis(-0.2, functions=(lambda s: s / f, lambda n: n * f))
            sec.set_yscale("log")
            sec.set_ylabel(r"$N({\rm H_2})$ [cm$^{-2}$]")
    if title:
        fig.suptitle(title, fontsize=11)
    return save_figure(fig, path)


# ------------------------------------------------------------------------------- driver
@dataclass
class ColumnResult:
    figure: Path
    fits: list
    grid: list
    runs: list
    specs: list


def default_times(runs, n=4) -> list[TimeSpec]:
    """The times of ``n`` snapshots of the shortest run spread evenly to its end (in t_ff,
    rounded to 0.01, when every run has one; in Myr otherwise)."""
    shortest = min(runs, key=lambda r: r.snapshots[-1].time)
    snaps = shortest.snapshots
    picks = sorted({int(round(k)) for k in np.linspace(0, len(snaps) - 1, n + 1)[1:]})
    if all(r.t_ff is not None for r in runs):
        return [TimeSpec(round(snaps[k].time / shortest.t_ff, 2), "tff", "") for k in picks]
    return [TimeSpec(round(float(shortest.myr(snaps[k].time)), 4), "myr", "") for k in picks]


def column_density_maps(path, times=(), axis="z", npix=512, extent=None, unit="pc",
                        out=None, nh2=False, mu_h2=MU_H2, select=(), name=None,
                        chunk_size=DEFAULT_CHUNK, vmin=None, vmax=None) -> ColumnResult:
    """``analysis/column_density.py`` and ``starsph analyse column``: the maps of a run or a
    campaign at ``times`` (strings: '1.0' in t_ff, '0.1Myr', 'last'), one FITS image per map
    in ``OUT/fits/`` and the grid figure ``OUT/column_density_<axis>.png``."""
    if axis not in AXES:
        raise AnalysisError(f"bad axis {axis!r}: choose x, y or z")
    if unit not in LENGTH_UNITS:
        raise AnalysisError(f"bad unit {unit!r}: choose pc or au")
    if int(npix) < 8 or int(npix) > 16384:
        raise AnalysisError(f"npix = {npix}: choose between 8 and 16384")
    iaxis = AXES[axis]
    runs = find_runs(path, select, name)
    specs = parse_times(times) if times else default_times(runs)
    ext = parse_extent(extent, unit)
    if ext is None:
        ext = default_extent(runs)
    elif ext == "box":
        ext = None
    out = Path(out) if out is not None else default_output_dir(path)
    grid, fits_paths, errors = [], [], []
    for run in runs:
        row = []
        for spec in specs:
            try:
                info = run.snapshot_at(spec)
            except AnalysisError as exc:
                errors.append(str(exc))
                row.append(None)
                continue
            cmapd = snapshot_column_density(info.path, ext, int(npix), iaxis, run, chunk_size)
            fits_paths.append(write_fits(
                cmapd, out / "fits" / f"{info.path.stem}_column_{axis}.fits", unit, nh2,
                mu_h2))
            row.append(cmapd)
        grid.append(row)
    if errors and (len(runs) == 1 or all(m is None for row in grid for m in row)):
        raise AnalysisError("; ".join(dict.fromkeys(errors)))
    for message in dict.fromkeys(errors):
        log.warning("%s (its panel is left empty)", message)
    what = Path(path).resolve().name
    figure = column_grid_figure(grid, runs, specs, out / f"column_density_{axis}.png", unit,
                                nh2, mu_h2, vmin, vmax,
                                title=f"{what}: column density along {axis}")
    return ColumnResult(figure, fits_paths, grid, runs, specs)
