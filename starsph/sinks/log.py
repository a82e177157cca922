"""Per-run sink time series: one appendable text file, one row per sink per logged time (the
driver logs with the .ev rows).

Format (version 1): two ``#`` header lines, then whitespace-separated rows

    time id m x y z vx vy vz spinx spiny spinz mdot macc

in code units (G = 1), floats written with 17 significant digits so that reading gives back
the values exactly.  Each :meth:`SinkLog.append` writes all its rows with a single ``write``
on a file opened in append mode, then flushes and (by default) fsyncs, so a crash can at worst
leave one incomplete last line; :func:`read_sink_log` ignores such a line and opening the log
again cuts it off.  For a restart, :meth:`SinkLog.truncate_after` drops the rows later than the
restart time (rewriting the file atomically: temporary file, fsync, rename).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..fields import SINK_COLUMN_BY_ATTR
from ..io.atomic import atomic_write_text
from ..io.evfile import written_by

# The SinkSet arrays the log records, in column order (their shapes and dtypes: the sink
# declaration, fields.SINK_COLUMNS); a vector ``<p>xyz`` or ``<p>`` gives ``<p>x <p>y <p>z``.
LOGGED = ("id", "m", "xyz", "vxyz", "spin", "mdot", "macc")


def _log_names(attr: str) -> tuple[str, ...]:
    if SINK_COLUMN_BY_ATTR[attr].field.ncomp == 1:
        return (attr,)
    stem = attr[:-3] if attr.endswith("xyz") else attr
    return tuple(stem + axis for axis in "xyz")


COLUMNS = ("time",) + tuple(name for attr in LOGGED for name in _log_names(attr))
INT_COLUMNS = tuple(name for attr in LOGGED if SINK_COLUMN_BY_ATTR[attr].field.dtype == "int64"
                    for name in _log_names(attr))
HEADER = ("# starsph sink time series v1 (code units, G = 1)\n"
          "# " + " ".join(COLUMNS) + "\n")


def _format_rows(time: float, sinks) -> str:
    arrays = [getattr(sinks, attr) for attr in LOGGED]
    rows = []
    for j in range(sinks.n):
        cells = [f"{time:.17g}"]
        for a in arrays:
            values = a[:, j] if a.ndim == 2 else a[j:j + 1]
            if a.dtype.kind in "iu":
                cells += [str(int(v)) for v in values]
            else:
                cells += [f"{float(v):.17g}" for v in values]
        rows.append(" ".join(cells))
    return "".join(r + "\n" for r in rows)


class SinkLog:
    """Appendable sink time series at ``path`` (created with its header if absent)."""

    def __init__(self, path, fsync: bool = True):
        self.path = Path(path)
        self.fsync = fsync
        if not self.path.exists() or self.path.stat().st_size == 0:
            atomic_write_text(self.path, HEADER)
        else:
            self._check_and_repair()

    def _check_and_repair(self) -> None:
        with open(self.path, "rb") as f:
            data = f.read()
        if not data.startswith(HEADER.encode()):
            raise ValueError(f"{self.path} is not a starsph sink log (v1 header expected); "
                             f"move it away or choose another file name")
        if not data.endswith(b"\n"):                    # interrupted write: drop the partial row
            cut = data.rfind(b"\n") + 1
            with open(self.path, "r+b") as f:
                f.truncate(cut)
                f.flush()
                os.fsync(f.fileno())

    def append(self, time: float, sinks, sync: bool | None = None) -> None:
        """One row per sink of ``sinks`` (a :class:`~starsph.sinks.SinkSet`) at ``time``;
        ``sync`` (default: the log's ``fsync``) forces the rows to disk, as at a snapshot:
        rows after the last snapshot are dropped on restart anyway."""
        if sinks.n == 0:
            return
        text = _format_rows(float(time), sinks)
        with open(self.path, "a") as f:
            f.write(text)
            f.flush()
            if self.fsync if sync is None else sync:
                os.fsync(f.fileno())

    def truncate_after(self, time: float) -> int:
        """Remove rows with time > ``time`` (restart from a snapshot); returns rows kept."""
        lines = self.path.read_text().splitlines(keepends=True)
        body = [ln for ln in lines[2:] if ln.endswith("\n") and ln.strip()
                and written_by(float(ln.split(None, 1)[0]), time)]
        atomic_write_text(self.path, HEADER + "".join(body))
        return len(body)

    def read(self) -> dict[str, np.ndarray]:
        return read_sink_log(self.path)


def read_sink_log(path, sink_id: int | None = None) -> dict[str, np.ndarray]:
    """The log as {column: array} (``id`` int64, the rest float64); only ``sink_id`` if given.

    An incomplete last line (interrupted write) is ignored.
    """
    path = Path(path)
    text = path.read_text()
    if not text.startswith(HEADER):
        raise ValueError(f"{path} is not a starsph sink log (v1 header expected)")
    lines = text.splitlines(keepends=True)[2:]
    rows = [ln.split() for ln in lines if ln.endswith("\n") and ln.strip()]
    rows = [r for r in rows if len(r) == len(COLUMNS)]
    if rows:
        table = np.array(rows, dtype=object)
        out = {name: table[:, k].astype(np.int64 if name in INT_COLUMNS else np.float64)
               for k, name in enumerate(COLUMNS)}
    else:
        out = {name: np.zeros(0, dtype=np.int64 if name in INT_COLUMNS else np.float64)
               for name in COLUMNS}
    if sink_id is not None:
        sel = out["id"] == sink_id
        out = {k: v[sel] for k, v in out.items()}
    return out
