"""The ``problem:`` section of the Evrard collapse (:mod:`.evrard`)."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config.base import GAMMA_DEFAULT, _Model
from . import ProblemSpec


class EvrardProblem(_Model):
    """Evrard (1988, MNRAS 235, 911) adiabatic collapse: rho = M/(2 pi R^2 r), u = 0.05 GM/R,
    at rest, gamma = 5/3, G = M = R = 1, open boundaries (needs gravity.enabled)."""

    type: Literal["evrard"] = Field("evrard", description="Problem type")
    n: int = Field(20000, ge=100, description="Number of particles")
    placement: Literal["lattice", "random"] = Field("lattice", description=(
        "A close-packed lattice sphere stretched radially (r -> r^(3/2)) to rho ~ 1/r, or "
        "random positions with the same radial mass profile"))
    u0: float = Field(0.05, gt=0, description="Initial specific internal energy (GM/R)")
    seed: int = Field(1, ge=0, description="Random seed (random placement)")


PROBLEMS = (
    ProblemSpec(EvrardProblem, "evrard", gravity=True, defaults={
        # alpha starts at the switch's floor (as Phantom's does): at alpha = 1 the switch's decay,
        # h/(0.1 c_s), outlasts the cold collapse and costs 6 % of its kinetic peak (docs/evrard.md)
        "eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 3.0, "dt_output": 0.1},
        "gravity": {"enabled": True}, "conductivity": {"signal": "velocity"},
        "viscosity": {"alpha": 0.0}}),
)
