"""Atomic outputs: every file is written to a hidden temporary file beside it, flushed,
fsynced and renamed into place, so a reader never sees half a figure, map or table."""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from ..io.atomic import atomic_path, atomic_write_text as write_text  # noqa: F401


def save_figure(fig, path, dpi=150) -> Path:
    """``fig.savefig`` to ``path`` atomically (the format from the suffix), then close it."""
    import matplotlib.pyplot as plt
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png")
    finally:
        plt.close(fig)
    return path


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value)           # shortest text that reads back to the same double
    return str(value)


def write_csv(path, columns, rows) -> Path:
    """A CSV table (floats written so that reading them gives the same doubles)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return write_text(path, buf.getvalue())


def format_table(columns, rows, formats=None) -> str:
    """A plain-text table for the terminal (``formats``: column -> format spec of floats)."""
    formats = formats or {}

    def show(c, v):
        if v is None:
            return "-"
        if isinstance(v, float):
            if math.isnan(v):
                return "-"
            return format(v, formats.get(c, ".3g"))
        return str(v)

    cells = [[show(c, r.get(c)) for c in columns] for r in rows]
    widths = [max([len(c)] + [len(row[k]) for row in cells]) for k, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(lines)
