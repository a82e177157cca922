"""The typed argument groups of the jitted neighbour passes.

Every pair loop (density, zeta, force, limiter, CSR lists) walks the same :class:`Tree`
(:mod:`.build`, a NamedTuple of its arrays, passed whole) and reads the gas through one
:class:`Gas` tuple, so that a pass takes a handful of arguments instead of one per array.
Numba types a NamedTuple of arrays by its fields, so these compile, and cache, like the arrays
themselves; an empty array stands in for a field a pass does not read (:meth:`Gas.of`).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class KernelArgs(NamedTuple):
    """The kernel as the loops use it: id, support radius in h, 3D normalisation."""

    kid: int
    radkern: float
    cnorm: float

    @classmethod
    def of(cls, info) -> "KernelArgs":
        """From a :class:`starsph.kernels.shapes.KernelInfo`."""
        return cls(int(info.kid), float(info.radkern), float(info.cnorm))


class Gas(NamedTuple):
    """Per-particle arrays of the gas in tree order; vectors are (3, N)."""

    xyz: np.ndarray
    vxyz: np.ndarray
    axyz: np.ndarray       # acceleration: read by density (d(div v)/dt), added to by forces
    u: np.ndarray
    m: np.ndarray
    h: np.ndarray
    rho: np.ndarray
    omega: np.ndarray
    pressure: np.ndarray
    cs: np.ndarray
    alpha: np.ndarray
    divv: np.ndarray
    curlv: np.ndarray
    dudt: np.ndarray

    @classmethod
    def of(cls, **arrays) -> "Gas":
        """A Gas with the given fields; the others are empty (for passes that do not read
        them)."""
        unknown = set(arrays) - set(cls._fields)
        if unknown:
            raise TypeError(f"Gas has no field(s) {sorted(unknown)}")
        vectors = ("xyz", "vxyz", "axyz", "curlv")
        empty = {f: np.zeros((3, 0)) if f in vectors else np.zeros(0) for f in cls._fields}
        return cls(**{**empty, **arrays})

    @classmethod
    def from_particles(cls, p) -> "Gas":
        """The arrays of a :class:`starsph.particles.ParticleSet`."""
        return cls(p.xyz, p.vxyz, p.axyz, p.u, p.m, p.h, p.rho, p.omega, p.pressure, p.cs,
                   p.alpha, p.divv, p.curlvxyz, p.dudt)
