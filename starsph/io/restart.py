"""Reading a snapshot back for a restart: :func:`read_snapshot` gives the :class:`SimState`
bitwise for every restart field (docs/design.md, Restarts).

:func:`_open_snapshot` checks the file and its layout version; the per-group readers here are
shared with the analysis view (:mod:`.api`).
"""
from __future__ import annotations

import contextlib
import json
import logging
from pathlib import Path

import h5py
import numpy as np

from .. import __version__
from ..fields import PARTICLE_FIELDS, SINK_FIELD_BY_NAME
from ..particles import ParticleSet
from ..state import Box, SimState
from ..units import CodeUnits
from .layout import (EXPLICIT_STATE_FIELDS, READABLE_LAYOUT_VERSIONS, SnapshotError, _from_disk,
                     _read_dataset, _read_value, _state_field_names, _text)

log = logging.getLogger("starsph.io.snapshot")      # the logger name of before the split


@contextlib.contextmanager
def _open_snapshot(path):
    """Open a snapshot read-only, turning every failure into a SnapshotError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise SnapshotError(f"{path}: no such snapshot file")
    try:
        if not h5py.is_hdf5(path):
            raise SnapshotError(f"{path}: not an HDF5 file")
        f = h5py.File(path, "r")
    except SnapshotError:
        raise
    except Exception as exc:
        raise SnapshotError(f"{path}: cannot open as HDF5 (truncated or corrupt file?): {exc}") \
            from exc
    try:
        version = f.attrs.get("starsph_layout_version")
        if version is None:
            raise SnapshotError(f"{path}: not a starsph snapshot "
                                "(no root attribute starsph_layout_version)")
        if int(version) not in READABLE_LAYOUT_VERSIONS:
            raise SnapshotError(f"{path}: snapshot layout version {int(version)}; starsph "
                                f"{__version__} reads versions {list(READABLE_LAYOUT_VERSIONS)}")
        yield f
    except SnapshotError:
        raise
    except (OSError, KeyError, RuntimeError, TypeError, ValueError) as exc:
        raise SnapshotError(f"{path}: cannot read ({type(exc).__name__}: {exc}); "
                            "truncated or corrupt file?") from exc
    finally:
        with contextlib.suppress(Exception):
            f.close()


def _read_units(f: h5py.File, filename) -> CodeUnits:
    source = "starsph_state" if "starsph_state/udist" in f else "header"
    udist = float(_read_dataset(f, f"{source}/udist", filename))
    umass = float(_read_dataset(f, f"{source}/umass", filename))
    try:
        return CodeUnits(udist=udist, umass=umass)
    except ValueError as exc:
        raise SnapshotError(f"{filename}: invalid units: {exc}") from exc


def _particle_count(f: h5py.File, filename) -> int:
    xyz = f.get("particles/xyz")
    if xyz is None:
        raise SnapshotError(f"{filename}: missing dataset /particles/xyz")
    n = int(xyz.shape[0])
    if "header/nparttot" in f and int(f["header/nparttot"][()]) != n:
        raise SnapshotError(f"{filename}: /header/nparttot = {int(f['header/nparttot'][()])} "
                            f"but /particles/xyz has {n} rows")
    return n


def _read_particles(f: h5py.File, filename) -> ParticleSet:
    n = _particle_count(f, filename)
    features = {fd.feature for fd in PARTICLE_FIELDS
                if fd.feature and f"particles/{fd.name}" in f}
    particles = ParticleSet(n, features)
    for field in particles.fields:
        dpath = f"particles/{field.name}"
        if dpath not in f:
            if field.restart:
                raise SnapshotError(f"{filename}: missing dataset /{dpath}, needed to restart")
            continue                                  # optional: stays zero (older layouts)
        data = _read_dataset(f, dpath, filename)
        setattr(particles, field.name, _from_disk(field, data, n, f"{filename}: /{dpath}"))
    return particles


def _read_sinks(f: h5py.File, filename, user_layout: bool) -> dict[str, np.ndarray]:
    """/sinks as a dict: (k, M) vectors for the code, (M, k) for users."""
    group = f.get("sinks")
    if group is None:
        return {}
    sinks = {}
    for name in group:
        data = np.asarray(_read_dataset(f, f"sinks/{name}", filename))
        field = SINK_FIELD_BY_NAME.get(name)
        if field is not None:
            data = data.astype(field.dtype, copy=False)
        if data.ndim == 2 and not user_layout:
            data = data.T
        sinks[name] = np.ascontiguousarray(data)
    return sinks


def _read_header(f: h5py.File, filename) -> dict:
    """state.header: the /header entries written from it plus /starsph_state/header_extra."""
    group = f.get("header")
    if group is None:
        raise SnapshotError(f"{filename}: missing group /header")
    keys = json.loads(_text(group.attrs.get("starsph_header_keys", b"[]")))
    header = {key: _read_value(f, f"header/{key}", filename) for key in keys}
    extra = f.get("starsph_state/header_extra")
    if extra is not None:
        for key in extra:
            header[key] = _read_value(f, f"starsph_state/header_extra/{key}", filename)
    return header


def _read_box(f: h5py.File, filename) -> Box | None:
    if "starsph_state/box" not in f:
        return None
    lo = _read_dataset(f, "starsph_state/box/lo", filename)
    hi = _read_dataset(f, "starsph_state/box/hi", filename)
    periodic = tuple(bool(p) for p in _read_dataset(f, "starsph_state/box/periodic", filename))
    return Box(lo=np.array(lo, dtype=np.float64), hi=np.array(hi, dtype=np.float64),
               periodic=periodic)


def _read_state_value(f: h5py.File, name: str, filename, default):
    path = f"starsph_state/{name}"
    return _read_value(f, path, filename) if path in f else default


def _read_config(f: h5py.File, filename) -> str:
    if "starsph_state/config_yaml" in f:
        return _read_value(f, "starsph_state/config_yaml", filename)
    return _text(f.attrs.get("config_yaml", b""))


def _read_time(f: h5py.File, filename) -> float:
    if "starsph_state/time" in f:
        return float(_read_value(f, "starsph_state/time", filename))
    return float(_read_dataset(f, "header/time", filename))


def read_snapshot(path) -> SimState:
    """Read a snapshot back into a :class:`SimState`, bitwise for every restart field.

    Raises :class:`SnapshotError` (naming the file) for a missing, non-HDF5, truncated or
    corrupt file (checksum mismatch), a missing restart dataset or an unknown layout version.
    Optional fields (``restart=False``) and state items missing from older files default.
    """
    with _open_snapshot(path) as f:
        if "starsph_state" not in f:
            raise SnapshotError(f"{path}: missing group /starsph_state")
        particles = _read_particles(f, path)
        kwargs = dict(
            particles=particles,
            units=_read_units(f, path),
            time=_read_time(f, path),
            box=_read_box(f, path),
            config_yaml=_read_config(f, path),
            header=_read_header(f, path),
        )
        for name in ("step", "dt_next"):
            if f"starsph_state/{name}" in f:
                kwargs[name] = _read_value(f, f"starsph_state/{name}", path)
        known = _state_field_names()
        extra = f.get("starsph_state/extra")
        for name in (extra if extra is not None else ()):
            if name in known and name not in EXPLICIT_STATE_FIELDS:
                kwargs[name] = _read_value(f, f"starsph_state/extra/{name}", path)
            else:
                log.warning("%s: ignoring state item %r unknown to this starsph", path, name)
        if "sinks" in known:
            columns = _read_sinks(f, path, user_layout=False)
            if columns:
                from ..sinks import SinkSet
                kwargs["sinks"] = SinkSet.from_snapshot_dict(columns)
    return SimState(**kwargs)


def read_sinks(path) -> dict[str, np.ndarray]:
    """The sinks of a snapshot as {name: array}, vectors (3, M) as in memory; {} if none."""
    with _open_snapshot(path) as f:
        return _read_sinks(f, path, user_layout=False)
