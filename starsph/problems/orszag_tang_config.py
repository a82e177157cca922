"""The ``problem:`` section of the Orszag-Tang vortex (:mod:`.orszag_tang`)."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config.base import GAMMA_DEFAULT, _Model
from . import ProblemSpec


class OrszagTangProblem(_Model):
    """Orszag & Tang (1979) vortex, in the form of Price & Monaghan (2005) and Phantom's 3D slab.

    rho = 25/(36 pi), P = 5/(12 pi), v = (-sin 2 pi y, sin 2 pi x), B = B0 (-sin 2 pi y, sin 4 pi x)
    with B0 = 1/sqrt(4 pi), gamma = 5/3, in the periodic unit square (code units, B^2/2).
    """

    type: Literal["orszag_tang"] = Field("orszag_tang", description="Problem type")
    resolution: int = Field(64, gt=7, description="Particles across the unit box in x")
    layers: int = Field(6, ge=4, description="Lattice layers in z of the thin periodic slab")


PROBLEMS = (
    ProblemSpec(OrszagTangProblem, "orszag_tang", periodic=True, mhd=True,
                defaults={"eos": {"gamma": GAMMA_DEFAULT},
                          "time": {"t_end": 1.0, "dt_output": 0.1}, "mhd": {"enabled": True}}),
)
