"""Atomic files: written to a hidden temporary file beside the target, fsynced and renamed
over it, so a reader (or a restart after a crash) never sees half a snapshot, log or figure.

Every writer in starsph (snapshots, the .ev file and sink log when rewritten, campaign records,
analysis figures and tables) goes through :func:`atomic_path`.
"""
from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path


def fsync_path(path) -> None:
    """fsync a file or a folder (a folder makes a rename in it durable); best effort."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path ``.<name>.<pid>.<random>.tmp`` beside ``path``; when the block
    succeeds the temporary file is fsynced and renamed over ``path`` (and the folder fsynced),
    otherwise it is removed and ``path`` is left as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        yield tmp
        fsync_path(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()
    fsync_path(path.parent)


def atomic_write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)
    return Path(path)
