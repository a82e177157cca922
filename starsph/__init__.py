"""starsph: smoothed particle magnetohydrodynamics for star-cluster formation.

Public API
----------
load_snapshot(path)   read a snapshot (arrays in code units, unit system attached)
CodeUnits             code units with G = 1 and astropy conversions
ParticleSet           structure-of-arrays particle container
"""
__version__ = "0.1.0"

from .units import CodeUnits  # noqa: E402
from .particles import ParticleSet  # noqa: E402


def load_snapshot(path):
    """Read a starsph snapshot; see :func:`starsph.io.snapshot.load_snapshot`."""
    from .io.snapshot import load_snapshot as _load
    return _load(path)


__all__ = ["__version__", "CodeUnits", "ParticleSet", "load_snapshot"]
