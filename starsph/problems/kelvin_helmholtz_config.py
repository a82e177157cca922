"""The ``problem:`` section of the Kelvin-Helmholtz instability (:mod:`.kelvin_helmholtz`)."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config.base import GAMMA_DEFAULT, _Model
from . import ProblemSpec


class KelvinHelmholtzProblem(_Model):
    type: Literal["kelvin_helmholtz"] = Field("kelvin_helmholtz", description="Problem type")
    resolution: int = Field(64, gt=7, description="Particles across the unit box in x")
    layers: int = Field(8, ge=1, description="Lattice layers in z of the thin periodic slab (the kernel support must stay below half the slab: >= 6 for the cubic kernel)")
    rho1: float = Field(1.0, gt=0, description="Density of the outer layers (|y - 1/2| > 1/4)")
    rho2: float = Field(2.0, gt=0, description="Density of the central stripe")
    U1: float = Field(0.5, description="x velocity of the outer layers")
    U2: float = Field(-0.5, description="x velocity of the central stripe")
    L: float = Field(0.025, gt=0, description="Smoothing length of the shear layers (McNally et al. 2012)")
    P: float = Field(2.5, gt=0, description="Uniform pressure")
    amplitude: float = Field(0.01, ge=0, description="Seed perturbation amplitude A of v_y = A sin(4 pi x)")


PROBLEMS = (
    ProblemSpec(KelvinHelmholtzProblem, "kelvin_helmholtz", periodic=True,
                defaults={"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 1.5, "dt_output": 0.1}}),
)
