"""The code-unit self-gravity parameters of a run (``phys.gravity``, a :class:`GravityParams`,
None without self-gravity), built from the ``gravity:`` section (:mod:`.config`)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GravityParams:
    """The self-gravity parameters of a run (``phys.gravity``; None without gravity)."""

    theta: float = 0.5                    # tree opening angle


def build_gravity(gravity, units) -> GravityParams:
    """The :class:`GravityParams` of an enabled ``gravity:`` section (G = 1 in every unit
    system: nothing to convert)."""
    return GravityParams(theta=gravity.theta)
