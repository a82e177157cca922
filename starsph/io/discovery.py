"""Finding snapshots: ``<name>_NNNNN.h5`` names, the numbered files of a run folder and the
newest one that reads (``--restart latest``).
"""
from __future__ import annotations

import logging
import re
from pathlib import Path

from .layout import SNAPSHOT_SUFFIX, SnapshotError
from .restart import read_snapshot

log = logging.getLogger("starsph.io.snapshot")      # the logger name of before the split


def snapshot_path(directory, name: str, index: int) -> Path:
    """``<directory>/<name>_<NNNNN>.h5`` (Phantom's dump numbering)."""
    if int(index) < 0:
        raise ValueError(f"snapshot index must be >= 0, got {index}")
    return Path(directory) / f"{name}_{int(index):05d}{SNAPSHOT_SUFFIX}"


def _numbered_snapshots(directory, name: str | None) -> list[tuple[int, Path]]:
    directory = Path(directory)
    if not directory.is_dir():
        return []
    prefix = re.escape(name) if name is not None else r"[^.].*"
    pattern = re.compile(rf"^({prefix})_(\d{{5,}}){re.escape(SNAPSHOT_SUFFIX)}$")
    found = []
    for entry in directory.iterdir():
        match = pattern.match(entry.name)
        if match and entry.is_file():
            found.append((int(match.group(2)), entry))
    found.sort(key=lambda item: (item[0], item[1].stat().st_mtime, item[1].name))
    return found


def find_snapshots(directory, name: str) -> list[Path]:
    """Files ``<name>_NNNNN.h5`` in ``directory``, sorted by number."""
    return [p for _, p in _numbered_snapshots(directory, name)]


def latest_valid_snapshot(directory, name: str | None = None) -> Path | None:
    """The highest-numbered snapshot that reads without error (for ``--restart latest``).

    Corrupt or truncated files are skipped with a warning; hidden ``*.tmp`` files of
    interrupted writes never match.  ``name=None`` considers every prefix.
    """
    for _, path in reversed(_numbered_snapshots(directory, name)):
        try:
            read_snapshot(path)
        except SnapshotError as exc:
            log.warning("skipping unreadable snapshot: %s", exc)
            continue
        return path
    return None
