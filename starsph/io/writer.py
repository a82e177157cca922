"""Writing a snapshot: :func:`write_snapshot` builds both views of :mod:`.layout` atomically.

The file is written to a hidden temporary file, fsynced and renamed into place
(:func:`starsph.io.atomic.atomic_path`), so a crash never leaves a half-written snapshot.
"""
from __future__ import annotations

import dataclasses
import datetime
import functools
import json
import subprocess
from pathlib import Path

import h5py
import numpy as np

from .. import __version__
from ..fields import FIELD_BY_NAME, REQUIRED_SINK_KEYS, SINK_FIELD_BY_NAME, SINK_FIELDS
from ..particles import ParticleSet
from ..state import SimState
from ..units import CodeUnits
from .atomic import atomic_path
from .layout import (EXPLICIT_STATE_FIELDS, GADGET_NTYPES, GYR_S, LAYOUT_VERSION,
                     MAX_ATTRIBUTE_BYTES, NTYPES, PHANTOM_HEADER_DEFAULTS, RESERVED_HEADER_NAMES,
                     TYPE_ATTR, _bytes, _memory_shape, _state_field_names, _to_disk,
                     _write_dataset, _write_unit_attributes, _write_value)


def _count_dtype(n: int):
    return np.int32 if n <= np.iinfo(np.int32).max else np.int64


@functools.lru_cache(maxsize=1)
def _git_commit() -> bytes:
    """HEAD of the repository holding the package, or b"unknown" (read-only git call)."""
    try:
        result = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).resolve().parent,
                                capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return b"unknown"
    return result.stdout.strip().encode() or b"unknown"


def _check_particles(particles: ParticleSet) -> int:
    n = particles.n
    for field in particles.fields:
        shape = np.shape(getattr(particles, field.name))
        if shape != _memory_shape(field, n):
            raise ValueError(f"particle field {field.name!r} has shape {shape}, "
                             f"expected {_memory_shape(field, n)} for {n} particles")
    return n


def _prepare_sinks(sinks) -> dict[str, np.ndarray]:
    """Validate a sink dict {name: (M,) or (k, M) array} and return it in disk layout."""
    if sinks is None or len(sinks) == 0:
        return {}
    missing = [k for k in REQUIRED_SINK_KEYS if k not in sinks]
    if missing:
        raise ValueError(f"sinks lack the keys {missing} (need {list(REQUIRED_SINK_KEYS)})")
    nsinks = np.shape(sinks["xyz"])[-1]
    columns = dict(sinks)
    columns.setdefault("spinxyz", np.zeros((3, nsinks)))
    columns.setdefault("id", np.arange(nsinks, dtype=np.int64))
    on_disk = {}
    for name, values in columns.items():
        if "/" in name:
            raise ValueError(f"sink column name {name!r} may not contain '/'")
        field = SINK_FIELD_BY_NAME.get(name)
        if field is not None:
            on_disk[name] = _to_disk(field, values, nsinks)
            continue
        a = np.asarray(values)
        if a.ndim not in (1, 2) or a.shape[-1] != nsinks:
            raise ValueError(f"sink column {name!r} has shape {a.shape}; expected ({nsinks},) "
                             f"or (k, {nsinks})")
        on_disk[name] = np.ascontiguousarray(a.T if a.ndim == 2 else a)
    return on_disk


def _header_entry(value):
    """(python_type, data) for a /header dataset, or None if the value is not number/string."""
    if isinstance(value, (bool, np.bool_)):
        return "bool", np.int32(value)
    if isinstance(value, (int, np.integer)):
        v = int(value)
        if np.iinfo(np.int32).min <= v <= np.iinfo(np.int32).max:
            return "int", np.int32(v)
        if -2**63 <= v < 2**63:
            return "int", np.int64(v)
        return None
    if isinstance(value, (float, np.floating)):
        return "float", np.float64(value)
    if isinstance(value, str):
        return "str", _bytes(value)
    return None


def _write_root_attributes(f: h5py.File, state: SimState) -> None:
    f.attrs["starsph_layout_version"] = np.int32(LAYOUT_VERSION)
    f.attrs["starsph_version"] = _bytes(__version__)
    f.attrs["git_commit"] = np.bytes_(_git_commit())
    f.attrs["created_utc"] = _bytes(datetime.datetime.now(datetime.timezone.utc).isoformat())
    config = state.config_yaml.encode("utf-8")
    if len(config) > MAX_ATTRIBUTE_BYTES:
        config = b"# too long for an attribute: see the dataset /starsph_state/config_yaml\n"
    f.attrs["config_yaml"] = np.bytes_(config)
    f.attrs["checksum_algorithm"] = np.bytes_(b"sha256 per dataset (attribute checksum_sha256)")


def _write_phantom_header(f: h5py.File, state: SimState, nsinks: int) -> list[str]:
    """``/header`` datasets (Phantom's names; docs/design.md); returns state.header keys stored
    elsewhere."""
    p = state.particles
    n = p.n
    g = f.create_group("header")
    itype = np.asarray(p.itype, dtype=np.int64)
    in_range = itype[(itype >= 1) & (itype <= NTYPES)]
    npartoftype = np.bincount(in_range, minlength=NTYPES + 1)[1:NTYPES + 1]
    massoftype = np.zeros(NTYPES)
    for k in range(1, NTYPES + 1):
        masses = p.m[itype == k]
        if masses.size and masses.min() == masses.max():
            massoftype[k - 1] = masses[0]
    count = _count_dtype(n)

    _write_dataset(g, "fileident", _bytes(f"FT:starsph {__version__}"))
    _write_dataset(g, "nparttot", count(n))
    _write_dataset(g, "ntypes", np.int32(NTYPES))
    _write_dataset(g, "npartoftype", npartoftype.astype(count))
    _write_dataset(g, "nblocks", np.int32(1))
    _write_dataset(g, "massoftype", massoftype)
    _write_dataset(g, "nptmass", np.int32(nsinks))
    _write_dataset(g, "ndustsmall", np.int32(0))
    _write_dataset(g, "ndustlarge", np.int32(0))
    _write_dataset(g, "idust", np.int32(7))
    _write_dataset(g, "idustbound", np.int32(8))
    _write_dataset(g, "time", np.float64(state.time))

    stored_keys, elsewhere = [], []
    for key, value in state.header.items():
        if not isinstance(key, str) or not key or "/" in key:
            raise ValueError(f"state.header key {key!r} must be a non-empty string without '/'")
        if key in RESERVED_HEADER_NAMES:
            raise ValueError(f"state.header key {key!r} collides with the /header dataset of the "
                             "same name, which write_snapshot fills itself")
        entry = _header_entry(value)
        if entry is None:
            elsewhere.append(key)
            continue
        kind, data = entry
        ds = _write_dataset(g, key, data)
        ds.attrs[TYPE_ATTR] = np.bytes_(kind.encode())
        stored_keys.append(key)
    for key, value in PHANTOM_HEADER_DEFAULTS.items():
        if key not in state.header:
            default = np.int32(value) if isinstance(value, int) else np.float64(value)
            _write_dataset(g, key, default)
    if "RK2" not in state.header:
        polyk = state.header.get("polyk", PHANTOM_HEADER_DEFAULTS["polyk"])
        if isinstance(polyk, (int, float, np.integer, np.floating)):
            _write_dataset(g, "RK2", np.float64(1.5 * polyk))   # Phantom: RK2 = 3/2 polyk

    units = state.units
    _write_dataset(g, "udist", np.float64(units.udist))
    _write_dataset(g, "umass", np.float64(units.umass))
    _write_dataset(g, "utime", np.float64(units.utime))
    _write_dataset(g, "umagfd", np.float64(units.umagfd))
    if state.box is not None:
        for axis, letter in enumerate("xyz"):
            _write_dataset(g, f"{letter}min", np.float64(state.box.lo[axis]))
            _write_dataset(g, f"{letter}max", np.float64(state.box.hi[axis]))
            _write_dataset(g, f"periodic{letter}", np.int32(bool(state.box.periodic[axis])))
    g.attrs["starsph_header_keys"] = _bytes(json.dumps(stored_keys))
    return elsewhere


def _write_particles(f: h5py.File, state: SimState) -> None:
    """``/particles/<name>`` for every registry field, with unit attributes."""
    g = f.create_group("particles")
    n = state.particles.n
    for field in state.particles.fields:
        data = _to_disk(field, getattr(state.particles, field.name), n)
        ds = _write_dataset(g, field.name, data)
        _write_unit_attributes(ds, field, state.units)


def _write_sinks(f: h5py.File, units: CodeUnits, sinks_on_disk: dict) -> None:
    if not sinks_on_disk:
        return
    g = f.create_group("sinks")
    for name, data in sinks_on_disk.items():
        ds = _write_dataset(g, name, data)
        if name in SINK_FIELD_BY_NAME:
            _write_unit_attributes(ds, SINK_FIELD_BY_NAME[name], units)


def _write_gadget_view(f: h5py.File, state: SimState, sinks_on_disk: dict) -> None:
    """``/Header``, ``/Units`` attributes and the ``/PartType0``, ``/PartType5`` hard links."""
    n = state.particles.n
    nsinks = len(sinks_on_disk["xyz"]) if sinks_on_disk else 0
    numpart = np.zeros(GADGET_NTYPES, dtype=np.uint64)
    numpart[0], numpart[5] = n, nsinks
    low_word = (numpart & np.uint64(0xFFFFFFFF)).astype(np.uint32)
    high_word = (numpart >> np.uint64(32)).astype(np.uint32)

    hdr = f.create_group("Header")
    hdr.attrs["NumPart_ThisFile"] = numpart.astype(np.uint32) if not high_word.any() else numpart
    hdr.attrs["NumPart_Total"] = low_word
    hdr.attrs["NumPart_Total_HighWord"] = high_word
    hdr.attrs["MassTable"] = np.zeros(GADGET_NTYPES)    # per-particle Masses (splash hfact check)
    hdr.attrs["Time"] = np.float64(state.time)
    # pynbody takes the time from Time_GYR, or else the age of a default cosmology at the
    # redshift (13.8 Gyr; pynbody/snapshot/gadgethdf.py, _init_unit_information).
    hdr.attrs["Time_GYR"] = np.float64(state.time * state.units.utime / GYR_S)
    hdr.attrs["Redshift"] = np.float64(0.0)
    if state.box is None:
        hdr.attrs["BoxSize"] = np.float64(0.0)
    else:
        size = state.box.size
        hdr.attrs["BoxSize"] = np.float64(size[0]) if np.all(size == size[0]) else size
    hdr.attrs["NumFilesPerSnapshot"] = np.int32(1)
    hdr.attrs["Dimension"] = np.int32(3)
    hdr.attrs["Flag_Entropy_ICs"] = np.int32(0)
    hdr.attrs["Code"] = np.bytes_(b"starsph")

    units = state.units
    ug = f.create_group("Units")
    for name, value in (("UnitLength_in_cm", units.udist), ("UnitMass_in_g", units.umass),
                        ("UnitTime_in_s", units.utime), ("UnitVelocity_in_cm_per_s", units.uvel),
                        ("Unit length in cgs (U_L)", units.udist),
                        ("Unit mass in cgs (U_M)", units.umass),
                        ("Unit time in cgs (U_t)", units.utime),
                        ("Unit current in cgs (U_I)", 1.0),
                        ("Unit temperature in cgs (U_T)", 1.0),
                        # the name yt's GADGET frontend takes in unit_base (starsph.io.to_yt)
                        ("UnitMagneticField_in_gauss", units.cgs_factor(("B",)))):
        ug.attrs[name] = np.float64(value)

    gas = f.create_group("PartType0")
    for field in state.particles.fields:
        if field.gadget:
            gas[field.gadget] = f[f"particles/{field.name}"]          # hard link, no copy
    h_field = FIELD_BY_NAME["h"]
    support = _write_dataset(gas, "SmoothingLength",
                             np.ascontiguousarray(2.0 * state.particles.h,
                                                  dtype=h_field.stored_dtype))
    _write_unit_attributes(support, dataclasses.replace(
        h_field, description="2h: the kernel support radius in the GADGET convention readers "
                             "assume (the true support is radkern*h)"), units)

    if nsinks:
        sinks = f.create_group("PartType5")
        for field in SINK_FIELDS:
            if field.gadget and field.name in sinks_on_disk:
                sinks[field.gadget] = f[f"sinks/{field.name}"]


def _write_state_group(f: h5py.File, state: SimState, header_elsewhere: list[str]) -> None:
    """``/starsph_state``: everything of SimState that is not a particle field (docs/design.md,
    Restarts)."""
    g = f.create_group("starsph_state")
    _write_value(g, "time", float(state.time))
    _write_value(g, "step", int(state.step))
    _write_value(g, "dt_next", float(state.dt_next))
    _write_value(g, "config_yaml", state.config_yaml)
    _write_value(g, "udist", float(state.units.udist))
    _write_value(g, "umass", float(state.units.umass))
    if state.box is not None:
        box = g.create_group("box")
        _write_dataset(box, "lo", np.asarray(state.box.lo, dtype=np.float64))
        _write_dataset(box, "hi", np.asarray(state.box.hi, dtype=np.float64))
        _write_dataset(box, "periodic", np.array([bool(p) for p in state.box.periodic]))
    extra_header = g.create_group("header_extra")
    for key in header_elsewhere:
        _write_value(extra_header, key, state.header[key])
    extra = g.create_group("extra")
    for name in sorted(_state_field_names() - EXPLICIT_STATE_FIELDS):
        _write_value(extra, name, getattr(state, name))


def write_snapshot(path, state: SimState, sinks=None) -> Path:
    """Write ``state`` (and ``sinks``) as one dual-view HDF5 snapshot, atomically.

    ``sinks``: None, or a dict of arrays ``xyz`` (3, M), ``vxyz`` (3, M), ``m``, ``h``
    (accretion radius) and optionally ``spinxyz`` (3, M), ``id`` and further Phantom-named
    columns.  The file is written to ``.<name>.<random>.tmp`` in the target directory, flushed,
    fsynced and renamed over ``path``; on any error the temporary file is removed and an
    existing ``path`` is left untouched.  Returns the path written.
    """
    path = Path(path)
    if sinks is None:
        sinks = getattr(state, "sinks", None)
    if hasattr(sinks, "to_snapshot_dict"):
        sinks = sinks.to_snapshot_dict() if sinks.n else None
    _check_particles(state.particles)
    sinks_on_disk = _prepare_sinks(sinks)
    nsinks = len(sinks_on_disk["xyz"]) if sinks_on_disk else 0
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "x") as f:
            _write_root_attributes(f, state)
            header_elsewhere = _write_phantom_header(f, state, nsinks)
            _write_particles(f, state)
            _write_sinks(f, state.units, sinks_on_disk)
            _write_gadget_view(f, state, sinks_on_disk)
            _write_state_group(f, state, header_elsewhere)
            f.flush()
    return path
