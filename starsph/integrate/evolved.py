"""The evolved variables: one list of (variable, rate) pairs and the leapfrog's operations on it.

Both steppers integrate dy/dt = rate for every pair of :func:`evolved_pairs` with the same
kick-drift-kick operations (Price et al. 2018, PASA 35, e031, eqs. 68-70): ``kick`` (y += tau
rate on a set of particles), ``predict`` (y += tau rate on all, to the time of the next
evaluation), and ``save``/``restore`` around it.  Positions are drifted by the stepper (with the
sinks' gravity inside the drift, :mod:`starsph.sinks.drift`); h is predicted from the continuity
equation.  A physics that declares itself (:mod:`starsph.physics_registry`) adds its pairs
through its declaration; the steppers do not change.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics_registry import enabled
from .energy import book


@dataclass(frozen=True)
class Pair:
    """An evolved particle array and the array holding its time derivative."""

    var: str      # ParticleSet attribute evolved, e.g. "vxyz"
    rate: str     # ParticleSet attribute written by the derivative evaluation, e.g. "axyz"


VELOCITY = Pair("vxyz", "axyz")
ALL = slice(None)


def evolved_pairs(phys) -> tuple[Pair, ...]:
    """v/a always (first: the drift reads it), u/dudt when u is evolved, then the declared
    physics' pairs (with MHD B/rho and psi/c_h, :mod:`starsph.mhd.declaration`)."""
    pairs = [VELOCITY]
    if phys.evolve_u:
        pairs.append(Pair("u", "dudt"))
    for decl in enabled(phys):                  # the declared physics' pairs
        if decl.evolved is not None:
            pairs += decl.evolved(phys)
    return tuple(pairs)


def predict_h(p, dt: float) -> None:
    """h at the end of a drift by ``dt``: dh/dt = -h/(3 rho) drho/dt = h div v / 3 (continuity),
    the guess the density pass's iteration starts from."""
    p.h *= np.exp(dt * p.divv / 3.0)


class Evolved:
    """The evolved pairs of one run and the operations the steppers apply to them.

    For gas whose pressure follows its density u is not evolved; the heating its du/dt would
    bring (viscous and resistive, :class:`.stages.DissipativeHeating`) is booked into
    ``header['e_dissipated']`` with every velocity kick, same particles, same step."""

    def __init__(self, state, phys):
        self.state = state
        self.pairs = evolved_pairs(phys)
        self.before_drift = (VELOCITY,)         # the drift reads v: kicked before it
        self.after_drift = self.pairs[1:]
        self.book_heat = not phys.evolve_u

    def kick(self, mask, tau, pairs=None) -> None:
        """y += tau * rate for the particles in ``mask`` (a boolean mask, indices or ALL;
        ``tau`` a number or one per selected particle)."""
        p = self.state.particles
        for pair in self.pairs if pairs is None else pairs:
            getattr(p, pair.var)[..., mask] += tau * getattr(p, pair.rate)[..., mask]
            if pair is VELOCITY and self.book_heat:
                book(self.state.header, "e_dissipated",
                     float(np.sum(p.m[mask] * (tau * p.dudt[mask]))))

    def predict(self, tau) -> None:
        """y += tau * rate for every particle (``tau`` a number or one per particle): the
        values at the time of the next evaluation, not a kick (no booking)."""
        p = self.state.particles
        for pair in self.pairs:
            getattr(p, pair.var)[...] += tau * getattr(p, pair.rate)

    def save(self) -> list:
        p = self.state.particles
        return [getattr(p, pair.var).copy() for pair in self.pairs]

    def restore(self, saved) -> None:
        p = self.state.particles
        for pair, values in zip(self.pairs, saved):
            getattr(p, pair.var)[:] = values
