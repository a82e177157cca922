"""The ``problem:`` section of the uniform periodic box (:mod:`.uniform_box`)."""
from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field

from ..config.base import UniformField, _Model
from . import ProblemSpec


class UniformBoxProblem(_Model):
    type: Literal["uniform_box"] = Field("uniform_box", description="Problem type")
    resolution: int = Field(32, gt=3, description="Particles per side")
    lattice: Literal["cubic", "close_packed"] = Field("close_packed", description="Particle lattice")
    rho: float = Field(1.0, gt=0, description="Density")
    box_size: float = Field(1.0, gt=0, description="Side of the periodic cube")
    v_rms: float = Field(0.0, ge=0, description="Random (Gaussian, seeded) velocity dispersion")
    seed: int = Field(42, ge=0, description="Random seed for the velocities")
    u: float = Field(1.0, gt=0, description="Specific internal energy")
    field: Optional[UniformField] = Field(None, description=(
        "Uniform initial magnetic field (needs mhd.enabled); null = none"))


PROBLEMS = (
    ProblemSpec(UniformBoxProblem, "uniform_box", periodic=True,
                defaults={"eos": {"type": "isothermal", "cs": 1.0}, "time": {"t_end": 0.1}}),
)
