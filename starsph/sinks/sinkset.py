"""Structure-of-arrays container for sink particles.

A sink (Bate, Bonnell & Price 1995, MNRAS 277, 362 [BBP95]; Price et al. 2018, PASA 35, e031
section 2.8) is a point mass with an accretion radius.  The arrays follow the particle
convention of :mod:`starsph.particles`: float64, scalars ``(n,)``, vectors ``(3, n)``, code
units with G = 1.  Every rank holds an identical copy of all sinks (they are few), so ``id``
is both the local and the global identifier; ids are never reused within a run.

Arrays
------
``xyz``, ``vxyz``  position and velocity (3, n)
``m``              mass
``r_acc``          accretion radius (Phantom ``h_acc``; snapshot column ``h``)
``h_soft``         sink-gas softening length, 0 = unsoftened point mass (Phantom ``hsoft``)
``spin``           angular momentum about the sink's own centre of mass (3, n)
                   (Phantom ``spinxyz``): accreted orbital angular momentum goes here, so that
                   orbital + spin angular momentum is conserved
``macc``           total mass accreted, including the mass the sink formed from (``maccreted``)
``t_form``         formation time (``tbirth``)
``id``             unique int64 identifier
``dm_window``      mass accreted since ``t_window`` (bookkeeping for the accretion rate)
``t_window``       start of the current accretion-rate window
``mdot``           accretion rate over the last completed window (see :meth:`SinkSet.close_mdot_window`)
"""
from __future__ import annotations

import numpy as np

from ..fields import REQUIRED_SINK_KEYS, SINK_COLUMNS

# The arrays and their snapshot names come from the one sink declaration, fields.SINK_COLUMNS.
SCALARS = tuple(c.attr for c in SINK_COLUMNS if c.field.ncomp == 1 and c.field.dtype == "float64")
VECTORS = tuple(c.attr for c in SINK_COLUMNS if c.field.ncomp == 3)

# SinkSet attribute -> column name in the dict that io.snapshot.write_snapshot takes (Phantom's
# names, ``xyzmh_ptmass_label`` in src/main/part.F90, plus the starsph extras).
SNAPSHOT_NAMES = {c.attr: c.field.name for c in SINK_COLUMNS}


def _check_nonneg(name: str, a: np.ndarray, fix: str) -> None:
    a = np.asarray(a)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"sink {name} must be finite; got {a}")
    if np.any(a < 0.0):
        raise ValueError(f"sink {name} must be >= 0 ({fix}); got {a}")


class SinkSet:
    """Sink particles as a structure of arrays (see the module docstring for the fields)."""

    def __init__(self, n: int = 0):
        if n < 0:
            raise ValueError("number of sinks must be >= 0")
        for name in SCALARS:
            setattr(self, name, np.zeros(n, dtype=np.float64))
        for name in VECTORS:
            setattr(self, name, np.zeros((3, n), dtype=np.float64))
        self.id = np.arange(n, dtype=np.int64)
        self.next_id = int(n)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_arrays(cls, xyz, vxyz, m, r_acc, h_soft=0.0, spin=None, macc=None, t_form=0.0,
                    ids=None) -> "SinkSet":
        """Build from positions/velocities (3, n), masses and accretion radii (scalars broadcast)."""
        xyz = np.asarray(xyz, dtype=np.float64)
        if xyz.ndim != 2 or xyz.shape[0] != 3:
            raise ValueError(f"sink positions must have shape (3, n), got {xyz.shape}")
        n = xyz.shape[1]
        s = cls(n)
        s.xyz[:] = xyz
        s.vxyz[:] = vxyz
        s.m[:] = m
        s.r_acc[:] = r_acc
        s.h_soft[:] = h_soft
        if spin is not None:
            s.spin[:] = spin
        s.macc[:] = s.m if macc is None else macc
        s.t_form[:] = t_form
        s.t_window[:] = t_form
        if ids is not None:
            s.id[:] = ids
            s.next_id = int(s.id.max()) + 1 if n else 0
        s.validate()
        return s

    @property
    def n(self) -> int:
        return self.m.shape[0]

    def __len__(self) -> int:
        return self.n

    def __repr__(self) -> str:
        return f"SinkSet(n={self.n}, total mass={self.m.sum():.6g})"

    def validate(self) -> None:
        """Raise ValueError for shapes or values a sink cannot have."""
        n = self.n
        for names, shape in ((SCALARS, (n,)), (VECTORS, (3, n))):
            for name in names:
                got = getattr(self, name).shape
                if got != shape:
                    raise ValueError(f"sink array {name} has shape {got}, expected {shape}")
        if self.id.shape != (n,):
            raise ValueError(f"sink ids have shape {self.id.shape}, expected ({n},)")
        if len(np.unique(self.id)) != n:
            raise ValueError(f"sink ids must be unique; got {self.id}")
        _check_nonneg("mass m", self.m, "a sink cannot have negative mass")
        _check_nonneg("softening h_soft", self.h_soft, "use 0 for an unsoftened point mass")
        _check_nonneg("accreted mass macc", self.macc, "it only grows")
        if np.any(~(self.r_acc > 0.0)):
            raise ValueError(f"sink accretion radius r_acc must be > 0; got {self.r_acc}")

    # ------------------------------------------------------------------ editing
    def append(self, xyz, vxyz, m, r_acc, h_soft=0.0, spin=(0.0, 0.0, 0.0), macc=None,
               t_form=0.0, id=None) -> int:
        """Add one sink; returns its index.  ``id`` defaults to the next unused identifier."""
        if not (r_acc > 0.0):
            raise ValueError(f"r_acc must be > 0 (the accretion radius); got {r_acc}")
        if not (m >= 0.0):
            raise ValueError(f"sink mass m must be >= 0; got {m}")
        if not (h_soft >= 0.0):
            raise ValueError(f"h_soft must be >= 0 (0 = unsoftened); got {h_soft}")
        if id is None:
            id = self.next_id
        if id in self.id:
            raise ValueError(f"sink id {id} already exists")
        row = {"m": m, "r_acc": r_acc, "h_soft": h_soft, "macc": m if macc is None else macc,
               "t_form": t_form, "dm_window": 0.0, "t_window": t_form, "mdot": 0.0}
        for name in SCALARS:
            setattr(self, name, np.append(getattr(self, name), np.float64(row[name])))
        for name, v in (("xyz", xyz), ("vxyz", vxyz), ("spin", spin)):
            v = np.asarray(v, dtype=np.float64).reshape(3, 1)
            setattr(self, name, np.ascontiguousarray(np.concatenate([getattr(self, name), v], axis=1)))
        self.id = np.append(self.id, np.int64(id))
        self.next_id = max(self.next_id, int(id) + 1)
        return self.n - 1

    def remove(self, indices) -> None:
        """Delete the sinks at ``indices`` (e.g. after a merger); ids are not reused."""
        keep = np.ones(self.n, dtype=bool)
        keep[np.asarray(indices, dtype=np.int64)] = False
        self.select(keep)

    def select(self, keep) -> None:
        """Keep only the sinks where boolean ``keep`` is True (or at the given indices)."""
        for name in SCALARS:
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[keep]))
        for name in VECTORS:
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[:, keep]))
        self.id = np.ascontiguousarray(self.id[keep])

    def copy(self) -> "SinkSet":
        s = SinkSet.__new__(SinkSet)
        for name in SCALARS + VECTORS + ("id",):
            setattr(s, name, getattr(self, name).copy())
        s.next_id = self.next_id
        return s

    def index_of(self, sink_id: int) -> int:
        """Index of the sink with identifier ``sink_id``."""
        hit = np.flatnonzero(self.id == sink_id)
        if hit.size == 0:
            raise KeyError(f"no sink with id {sink_id}")
        return int(hit[0])

    # ------------------------------------------------------------------ accretion rate
    def close_mdot_window(self, time: float) -> None:
        """Set ``mdot = dm_window / (time - t_window)`` and start a new window at ``time``.

        The accretion routines add to ``dm_window``; call this e.g. at every sink-log output
        so that ``mdot`` is the mean rate since the previous output.
        """
        dt = time - self.t_window
        ok = dt > 0.0
        self.mdot[ok] = self.dm_window[ok] / dt[ok]
        self.dm_window[ok] = 0.0
        self.t_window[ok] = time

    # ------------------------------------------------------------------ diagnostics
    def total_mass(self) -> float:
        return float(self.m.sum())

    def momentum(self) -> np.ndarray:
        return (self.m * self.vxyz).sum(axis=1)

    def angular_momentum(self, include_spin: bool = True) -> np.ndarray:
        """Total angular momentum about the origin: orbital (+ spin)."""
        L = (self.m * np.cross(self.xyz, self.vxyz, axis=0)).sum(axis=1)
        if include_spin:
            L = L + self.spin.sum(axis=1)
        return L

    # ------------------------------------------------------------------ snapshot dict
    def to_snapshot_dict(self) -> dict[str, np.ndarray]:
        """The ``sinks`` argument of :func:`starsph.io.snapshot.write_snapshot`.

        Keys are Phantom's ``xyzmh_ptmass`` names: ``xyz``, ``vxyz`` (3, n), ``m``, ``h``
        (= r_acc), ``hsoft``, ``maccreted``, ``spinxyz`` (3, n), ``tbirth``, ``id`` (int64),
        plus the starsph bookkeeping columns ``mdot``, ``dm_window``, ``t_window``
        (:data:`starsph.fields.SINK_COLUMNS`; the last two are written without unit
        attributes).  Arrays are copies.
        """
        return {col: getattr(self, attr).copy() for attr, col in SNAPSHOT_NAMES.items()}

    @classmethod
    def from_snapshot_dict(cls, d: dict) -> "SinkSet":
        """Inverse of :meth:`to_snapshot_dict`; accepts what ``io.snapshot.read_sinks`` returns.

        Columns other than ``xyz``, ``vxyz``, ``m``, ``h`` are optional (defaults: zero spin and
        softening, macc = m, id = 0..n-1).  An empty dict gives an empty set.
        """
        if not d:
            return cls(0)
        missing = [k for k in REQUIRED_SINK_KEYS if k not in d]
        if missing:
            raise ValueError(f"sink dict lacks {missing}; need {', '.join(REQUIRED_SINK_KEYS)}")
        xyz = np.asarray(d["xyz"], dtype=np.float64)
        if xyz.ndim == 2 and xyz.shape[0] != 3 and xyz.shape[1] == 3:
            raise ValueError("sink vectors must be (3, n) as in memory (read_sinks), not (n, 3)")
        n = xyz.shape[1]
        s = cls(n)
        for attr, col in SNAPSHOT_NAMES.items():
            if col in d:
                a = np.asarray(d[col])
                target = getattr(s, attr)
                target[...] = a.astype(target.dtype, copy=False)
        if "maccreted" not in d:
            s.macc[:] = s.m
        s.next_id = int(s.id.max()) + 1 if n else 0
        s.validate()
        return s
