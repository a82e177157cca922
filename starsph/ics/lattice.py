"""Regular particle lattices filling a box.

``cubic``: one particle per cell of side a.  ``close_packed``: face-centred cubic, 4 particles
per cubic cell of side a (nearest-neighbour distance a/sqrt 2), the densest packing, stable
for SPH (Price 2012, JCP 231, 759, section 3.3) and periodic with a whole number of cells.
The lattice is set by the mean interparticle spacing dx = (volume per particle)^(1/3).
"""
from __future__ import annotations

import numpy as np

_BASIS = {
    "cubic": np.array([[0.25, 0.25, 0.25]]),
    "close_packed": np.array([[0.25, 0.25, 0.25], [0.75, 0.75, 0.25],
                              [0.75, 0.25, 0.75], [0.25, 0.75, 0.75]]),
}


def lattice_spacing_factor(kind: str) -> float:
    """Cell side a in units of the mean spacing dx: a = dx * npercell^(1/3)."""
    return len(_basis(kind)) ** (1.0 / 3.0)


def _basis(kind: str) -> np.ndarray:
    try:
        return _BASIS[kind]
    except KeyError:
        raise ValueError(f"unknown lattice {kind!r}; choose one of {sorted(_BASIS)}") from None


def lattice(kind: str, lo, hi, ncells) -> np.ndarray:
    """Positions (3, N) of a lattice with ``ncells`` (3 ints) cubic cells spanning [lo, hi)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    ncells = np.asarray(ncells, dtype=int)
    if np.any(ncells < 1):
        raise ValueError(f"a lattice needs at least one cell per axis, got {ncells}")
    basis = _basis(kind)
    cell = (hi - lo) / ncells
    grids = np.meshgrid(*[np.arange(n) for n in ncells], indexing="ij")
    corners = np.stack([g.ravel() for g in grids], axis=1).astype(float)
    pts = (corners[:, None, :] + basis[None, :, :]).reshape(-1, 3)
    return np.ascontiguousarray((lo + pts * cell).T)


def cube_lattice(kind: str, box_size: float, resolution: int) -> np.ndarray:
    """A lattice filling the cube [-L/2, L/2)^3 with about ``resolution`` particles per side."""
    ncell = max(1, int(round(resolution / lattice_spacing_factor(kind))))
    half = 0.5 * box_size
    return lattice(kind, (-half,) * 3, (half,) * 3, (ncell,) * 3)
