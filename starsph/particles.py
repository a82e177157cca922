"""Structure-of-arrays particle container.

Every array named in :data:`starsph.fields.PARTICLE_FIELDS` is an attribute: scalars have
shape ``(N,)``, vectors ``(3, N)`` (each component contiguous), all float64 except ids and
types.  A ParticleSet holds the particles of *this* process; ``iorig`` identifies a particle
globally, so nothing assumes that one rank holds every particle.
"""
from __future__ import annotations

import numpy as np

from . import fields as _fields
from .fields import allocate, fields_for


class ParticleSet:
    """Gas particles as a structure of arrays (one attribute per registry field).

    ``features`` (e.g. ``("mhd",)``) add the fields of that physics; without them the
    attributes do not exist, so a hydro run carries no magnetic arrays.
    """

    def __init__(self, n: int, features=()):
        if n < 0:
            raise ValueError("number of particles must be >= 0")
        self.features = frozenset(features)
        self.fields = fields_for(self.features)
        for field in self.fields:
            setattr(self, field.name, allocate(field, n))
        self.iorig[:] = np.arange(n, dtype=np.int64)
        self.itype[:] = 1

    @classmethod
    def from_arrays(cls, xyz, m, h, vxyz=None, u=None, features=()) -> "ParticleSet":
        """Build from positions (3, N), masses and smoothing lengths; other fields zeroed."""
        xyz = np.ascontiguousarray(xyz, dtype=np.float64)
        if xyz.ndim != 2 or xyz.shape[0] != 3:
            raise ValueError(f"positions must have shape (3, N), got {xyz.shape}")
        p = cls(xyz.shape[1], features)
        p.xyz[:] = xyz
        p.m[:] = m
        p.h[:] = h
        if vxyz is not None:
            p.vxyz[:] = vxyz
        if u is not None:
            p.u[:] = u
        return p

    def add_feature(self, feature: str) -> None:
        """Allocate (zeroed) the fields of ``feature`` that these particles lack."""
        features = self.features | {feature}
        fields = fields_for(features)
        for field in fields:
            if field not in self.fields:
                setattr(self, field.name, allocate(field, self.n))
        self.features, self.fields = frozenset(features), fields

    @property
    def n(self) -> int:
        return self.h.shape[0]

    def arrays(self):
        """(field, array) pairs in registry order."""
        return [(f, getattr(self, f.name)) for f in self.fields]

    def reorder(self, perm: np.ndarray) -> None:
        """Permute every array by ``perm`` (e.g. the space-filling-curve order)."""
        from .tree.morton import take_particles      # the snapshot readers load no Numba
        for f in self.fields:
            a = getattr(self, f.name)
            setattr(self, f.name, take_particles(a, perm))

    def set(self, name: str, values) -> None:
        """Assign a registry field by name, with a clear error for an unknown name."""
        registry = _fields.FIELD_BY_NAME          # the declared physics' fields included
        if name not in registry:
            raise KeyError(f"unknown particle field {name!r}; known: {sorted(registry)}")
        if registry[name] not in self.fields:
            raise KeyError(f"particle field {name!r} needs the {registry[name].feature!r} "
                           f"feature, which these particles do not have")
        getattr(self, name)[...] = values

    def copy(self) -> "ParticleSet":
        p = ParticleSet.__new__(ParticleSet)
        p.features, p.fields = self.features, self.fields
        for f in self.fields:
            setattr(p, f.name, getattr(self, f.name).copy())
        return p
