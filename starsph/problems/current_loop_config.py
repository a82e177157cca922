"""The ``problem:`` section of the advected field loop (:mod:`.current_loop`)."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config.base import GAMMA_DEFAULT, _Model
from . import ProblemSpec


class CurrentLoopProblem(_Model):
    """Advection of a weak field loop (Gardiner & Stone 2005, JCP 205, 509, section 5.1).

    A_z = A0 (R - r) for r < R: |B| = A0 inside the loop, zero outside; rho = 1, P = 1,
    v = (2, 1) in the periodic box [-1, 1] x [-1/2, 1/2]: one crossing per unit time.
    """

    type: Literal["current_loop"] = Field("current_loop", description="Problem type")
    resolution: int = Field(64, gt=7, description="Particles per unit length in x")
    layers: int = Field(6, ge=4, description="Lattice layers in z of the thin periodic slab")
    A0: float = Field(1e-3, gt=0, description="Loop field strength")
    R: float = Field(0.3, gt=0, lt=0.5, description="Loop radius")
    vz: float = Field(0.0, description="Velocity along z (Gardiner & Stone's 3D variant uses 1)")


PROBLEMS = (
    ProblemSpec(CurrentLoopProblem, "current_loop", periodic=True, mhd=True,
                defaults={"eos": {"gamma": GAMMA_DEFAULT},
                          "time": {"t_end": 2.0, "dt_output": 0.1}, "mhd": {"enabled": True}}),
)
