"""Snapshot and time-series I/O.

* The dual-view HDF5 snapshot (Phantom-style ``/header``, ``/particles``, ``/sinks`` plus
  GADGET-style ``/Header``, ``/Units``, ``/PartType0``, ``/PartType5`` made of hard links),
  written atomically and read back bitwise for restarts (docs/design.md, Field registry and
  snapshots; Restarts), one module per job: :mod:`.layout` (names, versions, checksums, unit
  attributes), :mod:`.writer`, :mod:`.restart` (the restart reader), :mod:`.api`
  (``load_snapshot`` for analysis), :mod:`.discovery` (numbered files) and :mod:`.info`
  (``starsph info``); :mod:`.snapshot` re-exports them all.
* :mod:`starsph.io.evfile`: Phantom-compatible ``.ev`` ASCII time series.
* :mod:`starsph.io.readers`: a snapshot opened in yt, pynbody, plonk or sarracen with its
  units, box and smoothing lengths right (``to_yt``, ``to_pynbody``, ``to_plonk``,
  ``to_sarracen``; docs/readers.md).
"""
from .evfile import EvFile, read_ev
from .readers import to_plonk, to_pynbody, to_sarracen, to_yt
from .snapshot import (
    LAYOUT_VERSION,
    Snapshot,
    SnapshotError,
    describe,
    find_snapshots,
    latest_valid_snapshot,
    load_snapshot,
    read_sinks,
    read_snapshot,
    snapshot_path,
    write_snapshot,
)

__all__ = [
    "EvFile",
    "read_ev",
    "LAYOUT_VERSION",
    "Snapshot",
    "SnapshotError",
    "describe",
    "find_snapshots",
    "latest_valid_snapshot",
    "load_snapshot",
    "read_sinks",
    "read_snapshot",
    "snapshot_path",
    "write_snapshot",
    "to_plonk",
    "to_pynbody",
    "to_sarracen",
    "to_yt",
]
