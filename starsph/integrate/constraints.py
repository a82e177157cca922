"""The timestep constraints: each gives every evaluated particle an allowed dt and a name.

A particle's step is the smallest of them (Price et al. 2018, PASA 35, e031, section 2.3):
``Courant`` C_cour h/v_sig, with v_sig the largest signal speed over its neighbours (the fast
magnetosonic speed with MHD, and at least the cleaning speed c_h, so that the cleaning wave
is resolved),
and ``force`` C_force sqrt(h/|a|), both computed inside the force loop; ``dt_max`` the
configured ceiling.  A physics that declares itself (:mod:`starsph.physics_registry`) adds its
constraints through its declaration and fills their ``dt`` in its stage (the sinks' ``sink``,
C_force sqrt(h/|a_sink|) on their pull, :class:`starsph.sinks.coupling.SinkForce`); the
steppers read only the combined :attr:`Timestep.dt`.
"""
from __future__ import annotations

import math

import numpy as np

from ..physics_registry import enabled
from .errors import SimulationError


class Constraint:
    """Per-particle allowed dt (``dt``, valid for the particles of the last evaluation)."""

    name = ""

    def __init__(self, n: int):
        self.dt = np.full(n, math.inf)

    def values(self, act):
        """The allowed dt of the particles in ``act``."""
        return self.dt[act]

    def at(self, i: int) -> float:
        return float(self.dt[i])

    def remove(self, keep) -> None:
        self.dt = np.ascontiguousarray(self.dt[keep])

    def why(self, p, i, phys) -> str:
        return self.name


class CourantForce(Constraint):
    """min(C_cour h/v_sig, C_force sqrt(h/|a|)), written by :func:`starsph.forces.force_pass`
    into ``dt``; ``why`` tells which of the two it was."""

    name = "Courant/force"

    def why(self, p, i, phys) -> str:
        amag = float(np.linalg.norm(p.axyz[:, i]))
        dt_force = phys.c_force * math.sqrt(p.h[i] / amag) if amag > 0 else math.inf
        return "force" if dt_force <= self.dt[i] * (1 + 1e-9) else "Courant (signal speed)"


class DtMax(Constraint):
    """The configured ceiling ``time.dt_max``."""

    name = "dt_max"

    def __init__(self, n: int, dt_max: float):
        super().__init__(0)
        self.dt_max = dt_max

    def values(self, act):
        return self.dt_max

    def at(self, i: int) -> float:
        return self.dt_max

    def remove(self, keep) -> None:
        pass


def constraints_for(phys, n: int) -> list[Constraint]:
    """The constraints of a run, in the order they are combined."""
    out = [CourantForce(n)]
    for decl in enabled(phys):                  # the declared physics' constraints
        if decl.constraints is not None:
            out += decl.constraints(phys, n)
    return out + [DtMax(n, phys.dt_max)]


class Timestep:
    """The combined constraint dt_a = min over :attr:`constraints` (``dt``), the next global
    step, and the message when it has collapsed."""

    def __init__(self, phys, n: int):
        self.phys = phys
        self.constraints = constraints_for(phys, n)
        self.by_name = {c.name: c for c in self.constraints}
        self.dt = np.zeros(n)

    def remove(self, keep) -> None:
        self.dt = np.ascontiguousarray(self.dt[keep])
        for c in self.constraints:
            c.remove(keep)

    def combine(self, act) -> float:
        """dt_a for the particles in ``act`` (boolean mask); returns their minimum."""
        first, *rest = self.constraints
        dt = first.values(act)
        for c in rest:
            dt = np.minimum(dt, c.values(act))
        self.dt[act] = dt
        return float(dt.min())

    def check(self, state, act) -> None:
        """Stop on a step that is not positive and finite or is below ``time.dt_min``."""
        dt_next = state.dt_next
        if not (dt_next > 0.0 and math.isfinite(dt_next)) or dt_next < self.phys.dt_min:
            raise SimulationError(self.message(state, act))

    def message(self, state, act) -> str:
        """Which particles set a collapsed timestep, and which constraint did."""
        p, phys = state.particles, self.phys
        dt = np.where(act, self.dt, math.inf)
        bad = np.flatnonzero(act & (~(dt > 0.0) | ~np.isfinite(dt) | (dt < phys.dt_min)))
        worst = bad[np.argsort(dt[bad])][:5] if bad.size else np.argsort(dt)[:5]
        parts = []
        for i in worst:
            binding = min(self.constraints, key=lambda c: c.at(i))
            amag = float(np.linalg.norm(p.axyz[:, i]))
            parts.append(f"iorig {p.iorig[i]} (dt {dt[i]:.3g} set by {binding.why(p, i, phys)}; "
                         f"rho {p.rho[i]:.3g}, h {p.h[i]:.3g}, |a| {amag:.3g}, "
                         f"c_s {p.cs[i]:.3g})")
        return (f"timestep collapsed to {state.dt_next!r} at t = {state.time:.6g} "
                f"(limit time.dt_min = {phys.dt_min:.3g}): {bad.size} particle(s) below it, "
                f"the smallest: {'; '.join(parts)}.  Dense gas without sinks, or a sink "
                "radius too small for the resolution, are the usual causes")
