"""Dual-view HDF5 snapshots: the names of the snapshot modules in one place.

The layout itself is described in :mod:`.layout`; the jobs live in their own modules:

* :mod:`.layout`: constants, :class:`SnapshotError`, checksummed datasets, unit attributes;
* :mod:`.writer`: :func:`write_snapshot` (atomic);
* :mod:`.restart`: :func:`read_snapshot`, :func:`read_sinks` (bitwise for restarts);
* :mod:`.api`: :class:`Snapshot`, :func:`load_snapshot` (the analysis view);
* :mod:`.discovery`: :func:`snapshot_path`, :func:`find_snapshots`,
  :func:`latest_valid_snapshot`;
* :mod:`.info`: :func:`describe` (``starsph info``).

Everything importable from ``starsph.io.snapshot`` before the split still is.
"""
from __future__ import annotations

from ..fields import REQUIRED_SINK_KEYS, SINK_FIELD_BY_NAME, SINK_FIELDS
from .api import Snapshot, load_snapshot
from .discovery import find_snapshots, latest_valid_snapshot, snapshot_path
from .info import LENGTH_UNITS, MASS_UNITS, TIME_UNITS, describe
from .layout import (CHECKSUM_ATTR, EXPLICIT_STATE_FIELDS, GADGET_NTYPES, GYR_S, LAYOUT_VERSION,
                     MAX_ATTRIBUTE_BYTES, NTYPES, PHANTOM_HEADER_DEFAULTS,
                     READABLE_LAYOUT_VERSIONS, RESERVED_HEADER_NAMES, SNAPSHOT_SUFFIX, TYPE_ATTR,
                     SnapshotError, _digest, _read_dataset, _text)
from .restart import _open_snapshot, read_sinks, read_snapshot
from .writer import write_snapshot

__all__ = [
    "CHECKSUM_ATTR", "EXPLICIT_STATE_FIELDS", "GADGET_NTYPES", "GYR_S", "LAYOUT_VERSION",
    "LENGTH_UNITS", "MASS_UNITS", "MAX_ATTRIBUTE_BYTES", "NTYPES", "PHANTOM_HEADER_DEFAULTS",
    "READABLE_LAYOUT_VERSIONS", "REQUIRED_SINK_KEYS", "RESERVED_HEADER_NAMES",
    "SINK_FIELD_BY_NAME", "SINK_FIELDS", "SNAPSHOT_SUFFIX", "TIME_UNITS", "TYPE_ATTR",
    "Snapshot", "SnapshotError", "describe", "find_snapshots", "latest_valid_snapshot",
    "load_snapshot", "read_sinks", "read_snapshot", "snapshot_path", "write_snapshot",
    # helpers used outside starsph.io before the split (analysis.column)
    "_digest", "_open_snapshot", "_read_dataset", "_text",
]
