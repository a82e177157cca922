"""The ``problem:`` section of the circularly polarised Alfven wave (:mod:`.alfven_wave`)."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config.base import GAMMA_DEFAULT, _Model
from . import ProblemSpec


class AlfvenWaveProblem(_Model):
    """Circularly polarised Alfven wave (Toth 2000, JCP 161, 605, section 6.1), 3D slab version.

    rho = 1, P = 0.1, B_par = 1, B_perp = v_perp = amplitude (sin, cos) of 2 pi x_par / lambda,
    a travelling wave at v_A = 1 along the direction ``angle`` from x in the x-y plane.
    """

    type: Literal["alfven_wave"] = Field("alfven_wave", description="Problem type")
    resolution: int = Field(32, gt=3, description="Particles per wavelength along x")
    angle: Literal[0.0, 30.0] = Field(30.0, description=(
        "Angle (degrees) of the wave vector from x in the x-y plane: 30 is Toth's oblique wave "
        "in a (1/cos 30) x (1/sin 30) periodic box; 0 runs it along x"))
    layers: int = Field(6, ge=4, description="Lattice layers in z of the thin periodic slab")
    amplitude: float = Field(0.1, gt=0, description="B_perp / B_par")
    P: float = Field(0.1, gt=0, description="Gas pressure")


PROBLEMS = (
    ProblemSpec(AlfvenWaveProblem, "alfven_wave", periodic=True, mhd=True,
                defaults={"eos": {"gamma": GAMMA_DEFAULT},
                          "time": {"t_end": 5.0, "dt_output": 0.5}, "mhd": {"enabled": True}}),
)
