"""The user-facing reader: :func:`load_snapshot` opens a snapshot for analysis as a
:class:`Snapshot` (arrays as stored, read lazily and checksum-checked; astropy quantities in cgs).
"""
from __future__ import annotations

from pathlib import Path

import astropy.units as u
import numpy as np

from ..fields import FIELD_BY_NAME, PARTICLE_FIELDS
from .layout import TYPE_ATTR, _read_dataset, _text
from .restart import (_open_snapshot, _particle_count, _read_box, _read_config, _read_sinks,
                      _read_state_value, _read_time, _read_units)


def _python_scalar(value):
    if isinstance(value, (bytes, np.bytes_)):
        return _text(value)
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value.item()
    if isinstance(value, np.generic):
        return value.item()
    return value


class Snapshot:
    """A snapshot opened for analysis (the dual-view layout of :mod:`.layout`).

    ``snap["rho"]`` is the code-unit array as stored (vectors (N, 3)), read lazily and checked
    against its checksum; ``snap.quantity("rho")`` is the same as an astropy Quantity in cgs.
    Attributes: ``path``, ``time`` (code units), ``step``, ``units`` (:class:`CodeUnits`),
    ``header`` (every ``/header`` dataset), ``config_yaml``, ``box``, ``n``, ``sinks``
    ({name: array}, vectors (M, 3); empty without sinks), ``attrs`` (root attributes).
    """

    def __init__(self, path):
        self.path = Path(path)
        with _open_snapshot(self.path) as f:
            self.attrs = {k: _python_scalar(v) for k, v in f.attrs.items()}
            self.units = _read_units(f, self.path)
            self.time = _read_time(f, self.path)
            self.step = int(_read_state_value(f, "step", self.path, 0))
            self.config_yaml = _read_config(f, self.path)
            self.box = _read_box(f, self.path)
            self.n = _particle_count(f, self.path)
            self.header = {}
            for key in f["header"]:
                value = _read_dataset(f, f"header/{key}", self.path)
                if _text(f[f"header/{key}"].attrs.get(TYPE_ATTR, b"")) == "bool":
                    value = bool(value)
                self.header[key] = _python_scalar(value)
            names = list(f["particles"].keys())
            self._dataset_attrs = {name: dict(f[f"particles/{name}"].attrs) for name in names}
            registry = [fd.name for fd in PARTICLE_FIELDS if fd.name in names]
            self._keys = registry + sorted(set(names) - set(registry))
            self.sinks = _read_sinks(f, self.path, user_layout=True)
        self._cache: dict[str, np.ndarray] = {}

    def keys(self) -> list[str]:
        """Names of the per-particle datasets (registry fields first)."""
        return list(self._keys)

    def __contains__(self, name) -> bool:
        return name in self._keys

    def __iter__(self):
        return iter(self._keys)

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._keys:
            raise KeyError(f"{name!r} is not in {self.path}; available: {self._keys}")
        if name not in self._cache:
            with _open_snapshot(self.path) as f:
                data = np.asarray(_read_dataset(f, f"particles/{name}", self.path))
            data.flags.writeable = False
            self._cache[name] = data
        return self._cache[name]

    def quantity(self, name: str) -> u.Quantity:
        """``snap[name]`` converted to cgs, as an astropy Quantity."""
        values = np.asarray(self[name], dtype=np.float64)
        field = FIELD_BY_NAME.get(name)
        if field is not None:
            q = self.units.to_quantity(values, field.dims)
            return q.to(u.Unit(field.unit)) if field.unit else q
        attrs = self._dataset_attrs[name]
        factor = float(attrs.get("cgs_conversion_factor", 1.0))
        unit_text = _text(attrs.get("units", b""))
        try:
            unit = u.Unit(unit_text)
        except ValueError:
            unit = (u.cm ** float(attrs.get("U_L exponent", 0)) * u.g ** float(
                attrs.get("U_M exponent", 0)) * u.s ** float(attrs.get("U_t exponent", 0)))
        return values * factor * unit

    def __repr__(self) -> str:
        return (f"Snapshot({str(self.path)!r}, time={self.time!r}, n={self.n}, "
                f"nsinks={len(self.sinks.get('m', ()))})")


def load_snapshot(path) -> Snapshot:
    """Open a snapshot for analysis; see :class:`Snapshot`."""
    return Snapshot(path)
