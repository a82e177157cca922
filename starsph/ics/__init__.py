"""Initial conditions: particle lattices and the set-ups of the standard test problems."""
from .lattice import cube_lattice, lattice, lattice_spacing_factor

__all__ = ["cube_lattice", "lattice", "lattice_spacing_factor"]
