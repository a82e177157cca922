"""The snapshot layout: names, versions, checksummed datasets and the memory-to-disk mapping.

One file, two views of the same data (layout version 1; docs/design.md, Field registry and
snapshots):

* Phantom-style view: ``/header`` (scalar and 1-D datasets: ``fileident``, ``nparttot``,
  ``massoftype``, ``hfact``, ``udist`` ...), ``/particles/<field>`` (vectors stored (N, 3)) and
  ``/sinks/<name>``; this is what plonk reads.
* GADGET-style view: ``/Header`` and ``/Units`` (attributes), ``/PartType0`` and ``/PartType5``
  made of HDF5 hard links to the Phantom-view datasets, plus a separate ``SmoothingLength``
  = 2h (the support radius the GADGET readers assume); this is what yt, pynbody and splash's
  GADGET reader read.

Every per-particle dataset is generated from :data:`starsph.fields.PARTICLE_FIELDS`, every
sink column from :data:`starsph.fields.SINK_COLUMNS`.  ``/starsph_state`` holds the rest of
:class:`~starsph.state.SimState` (step, dt_next, exact time, box, extras) so that every
snapshot is a full restartable dump (docs/design.md, Restarts).  Each dataset carries a
``checksum_sha256`` attribute so that corruption is detected on reading.

This module holds what the writer (:mod:`.writer`) and the readers (:mod:`.restart`,
:mod:`.api`) share: the constants, :class:`SnapshotError`, checksummed dataset I/O, the unit
attributes, the (ncomp, N) <-> (N, ncomp) conversion and the encoding of generic state values.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json

import h5py
import numpy as np

from ..constants import year
from ..fields import Field
from ..state import SimState
from ..units import CodeUnits

LAYOUT_VERSION = 1
READABLE_LAYOUT_VERSIONS = (1,)
NTYPES = 8                       # Phantom's maxtypes
GADGET_NTYPES = 6
CHECKSUM_ATTR = "checksum_sha256"
TYPE_ATTR = "python_type"        # how a /starsph_state or /header value maps back to Python
MAX_ATTRIBUTE_BYTES = 60_000     # HDF5 compact attributes are limited to 64 kB
SNAPSHOT_SUFFIX = ".h5"
GYR_S = 1.0e9 * year                # Julian years, as pynbody (its yr is 31.5576e6 s)

# Written when state.header lacks them, because plonk requires them (its Phantom-HDF5 reader,
# src/plonk/snap/readers/phantom.py in dmentipl/plonk).
PHANTOM_HEADER_DEFAULTS = {"hfact": 1.2, "gamma": 1.0, "ieos": 1, "polyk": 0.0}
RESERVED_HEADER_NAMES = frozenset({
    "fileident", "nparttot", "ntypes", "npartoftype", "nblocks", "massoftype", "nptmass",
    "ndustsmall", "ndustlarge", "idust", "idustbound", "time", "udist", "umass", "utime",
    "umagfd", "xmin", "xmax", "ymin", "ymax", "zmin", "zmax",
    "periodicx", "periodicy", "periodicz",
})
# SimState attributes handled explicitly; any other dataclass field goes to /starsph_state/extra.
EXPLICIT_STATE_FIELDS = frozenset({
    "particles", "units", "time", "step", "dt_next", "box", "config_yaml", "header", "sinks",
})


class SnapshotError(ValueError):
    """A snapshot that is missing, unreadable, truncated, corrupt or of an unknown layout."""


# --------------------------------------------------------------------------------------------
# checksummed datasets, units, memory <-> disk


def _bytes(text: str) -> np.bytes_:
    """Fixed-length byte string (yt's GADGET frontend calls ``.decode()`` on string attributes,
    yt/frontends/gadget/data_structures.py)."""
    return np.bytes_(text.encode("utf-8"))


def _text(value) -> str:
    if isinstance(value, (bytes, np.bytes_)):
        return bytes(value).decode("utf-8")
    if isinstance(value, np.ndarray) and value.dtype.kind == "S":
        return bytes(value.item()).decode("utf-8")
    return str(value)


def _digest(array) -> str:
    """sha256 of an array's dtype, shape and little-endian bytes."""
    a = np.asarray(array)
    a = np.ascontiguousarray(a.astype(a.dtype.newbyteorder("<"), copy=False))
    h = hashlib.sha256()
    h.update(a.dtype.str.encode())
    h.update(repr(a.shape).encode())
    h.update(a.reshape(-1).view(np.uint8))
    return h.hexdigest()


def _is_numeric(array) -> bool:
    return np.asarray(array).dtype.kind in "biuf"


def _write_dataset(group: h5py.Group, name: str, data) -> h5py.Dataset:
    """Create a dataset and record its checksum (strings are hashed as read back)."""
    ds = group.create_dataset(name, data=data)
    if not isinstance(data, h5py.Empty):
        ds.attrs[CHECKSUM_ATTR] = np.bytes_(_digest(data if _is_numeric(data) else ds[()]))
    return ds


def _read_dataset(f: h5py.File, path: str, filename) -> np.ndarray:
    """Read ``path`` and check it against its stored checksum."""
    ds = f.get(path)
    if ds is None or not isinstance(ds, h5py.Dataset):
        raise SnapshotError(f"{filename}: missing dataset /{path}")
    data = ds[()]
    stored = ds.attrs.get(CHECKSUM_ATTR)
    if stored is not None and not isinstance(data, h5py.Empty) and _digest(data) != _text(stored):
        raise SnapshotError(f"{filename}: checksum mismatch in /{path}: the file is corrupt")
    return data


def _cgs_factor(units: CodeUnits, dims) -> float:
    """Code-to-cgs factor; ``("B", ...)`` marks magnetic fields (gauss, mu_0 = 1 code units)."""
    return units.cgs_factor(tuple(dims))


def _dim_exponents(dims) -> tuple[float, float, float]:
    if dims[0] == "K":
        return (0.0, 0.0, 0.0)          # kelvin: U_T exponent 1 (see _write_unit_attributes)
    if dims[0] == "B":                  # gauss = g^1/2 cm^-1/2 s^-1 (up to the 4 pi of umagfd)
        a, b, c = dims[1:] or (0, 0, 0)
        return (a - 0.5, b + 0.5, c - 1.0)
    return tuple(float(x) for x in dims)


def _unit_string(field: Field) -> str:
    if field.unit:
        return field.unit
    if field.dims[0] not in ("B", "K") and not any(field.dims):
        return ""
    return CodeUnits.cgs_unit(tuple(field.dims)).to_string()


def _write_unit_attributes(ds: h5py.Dataset, field: Field, units: CodeUnits) -> None:
    """Per-dataset unit attributes as SWIFT writes them (SWIFTSIM/SWIFT src/distributed_io.c)."""
    lexp, mexp, texp = _dim_exponents(field.dims)
    ds.attrs["units"] = _bytes(_unit_string(field))
    ds.attrs["cgs_conversion_factor"] = float(_cgs_factor(units, field.dims))
    ds.attrs["U_L exponent"] = lexp
    ds.attrs["U_M exponent"] = mexp
    ds.attrs["U_t exponent"] = texp
    ds.attrs["U_I exponent"] = 0.0
    ds.attrs["U_T exponent"] = 1.0 if field.dims[0] == "K" else 0.0
    ds.attrs["Description"] = _bytes(field.description)


def _memory_shape(field: Field, n: int) -> tuple:
    return (n,) if field.ncomp == 1 else (field.ncomp, n)


def _to_disk(field: Field, array, n: int) -> np.ndarray:
    """Memory layout (ncomp, N) to disk layout (N, ncomp) in the stored dtype."""
    a = np.asarray(array)
    if a.shape != _memory_shape(field, n):
        raise ValueError(f"field {field.name!r} has shape {a.shape}, "
                         f"expected {_memory_shape(field, n)}")
    if field.ncomp > 1:
        a = a.T
    return np.ascontiguousarray(a, dtype=field.stored_dtype)


def _from_disk(field: Field, data: np.ndarray, n: int, where: str) -> np.ndarray:
    """Disk layout (N, ncomp) back to memory layout (ncomp, N) in the memory dtype."""
    expected = (n,) if field.ncomp == 1 else (n, field.ncomp)
    if data.shape != expected:
        raise SnapshotError(f"{where} has shape {data.shape}, expected {expected}")
    if field.ncomp > 1:
        data = data.T
    return np.ascontiguousarray(data, dtype=field.dtype)


def _state_field_names() -> set[str]:
    return {f.name for f in dataclasses.fields(SimState)}


# --------------------------------------------------------------------------------------------
# generic values (header entries that are not numbers or strings, extra SimState attributes)


def _json_default(obj):
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def _encode_value(name: str, value):
    """(python_type tag, HDF5-storable data) for one state value."""
    if value is None:
        return "none", h5py.Empty("f8")
    if isinstance(value, (bool, np.bool_)):
        return "bool", np.int8(value)
    if isinstance(value, (int, np.integer)) and -2**63 <= int(value) < 2**63:
        return "int", np.int64(value)
    if isinstance(value, (float, np.floating)):
        return "float", np.float64(value)
    if isinstance(value, str):
        return "str", _bytes(value)
    if isinstance(value, bytes):
        return "bytes", np.frombuffer(value, dtype=np.uint8)
    if isinstance(value, np.ndarray) and value.dtype.kind in "biufc":
        return "ndarray", value
    try:
        text = json.dumps(value, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"cannot store state item {name!r} of type {type(value).__name__} "
                        f"in a snapshot: {exc}") from exc
    return ("tuple" if isinstance(value, tuple) else "json"), _bytes(text)


def _decode_value(kind: str, data):
    if kind == "none":
        return None
    if kind == "bool":
        return bool(data)
    if kind == "int":
        return int(data)
    if kind == "float":
        return float(data)
    if kind == "str":
        return _text(data)
    if kind == "bytes":
        return np.asarray(data, dtype=np.uint8).tobytes()
    if kind == "ndarray":
        return np.array(data)
    if kind == "json":
        return json.loads(_text(data))
    if kind == "tuple":
        return tuple(json.loads(_text(data)))
    raise ValueError(f"unknown stored value type {kind!r}")


def _write_value(group: h5py.Group, name: str, value) -> None:
    kind, data = _encode_value(name, value)
    ds = _write_dataset(group, name, data)
    ds.attrs[TYPE_ATTR] = np.bytes_(kind.encode())


def _read_value(f: h5py.File, path: str, filename):
    data = _read_dataset(f, path, filename)
    kind = _text(f[path].attrs.get(TYPE_ATTR, b"ndarray"))
    try:
        return _decode_value(kind, data)
    except (ValueError, TypeError) as exc:
        raise SnapshotError(f"{filename}: cannot decode /{path}: {exc}") from exc
