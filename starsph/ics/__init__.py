"""Initial conditions: particle lattices and the set-ups of the standard test problems."""
from .lattice import lattice, lattice_spacing_factor

__all__ = ["lattice", "lattice_spacing_factor"]
