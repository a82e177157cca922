"""What every problem's report needs: a headless pyplot and the run's snapshots."""
from __future__ import annotations


def pyplot():
    """matplotlib.pyplot on the Agg backend (runs write PNGs; no display is assumed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def run_snapshots(run_dir, cfg) -> list:
    """The run's snapshot paths, oldest first."""
    from ..io.snapshot import find_snapshots
    return find_snapshots(run_dir, cfg.name)


def last_snapshot(run_dir, cfg):
    """The run's newest snapshot, loaded, or None when there is none."""
    from ..io.snapshot import load_snapshot
    snaps = run_snapshots(run_dir, cfg)
    return load_snapshot(snaps[-1]) if snaps else None
