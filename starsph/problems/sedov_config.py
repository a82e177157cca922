"""The ``problem:`` section of the Sedov-Taylor blast wave (:mod:`.sedov`)."""
from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from ..config.base import GAMMA_DEFAULT, _Model
from . import ProblemSpec


class SedovProblem(_Model):
    type: Literal["sedov"] = Field("sedov", description="Problem type")
    resolution: int = Field(32, gt=3, description="Particles per side of the periodic box")
    lattice: Literal["cubic", "close_packed"] = Field("cubic", description="Particle lattice")
    rho0: float = Field(1.0, gt=0, description="Ambient density")
    E_blast: float = Field(1.0, gt=0, description="Blast energy, deposited as thermal energy")
    P0: float = Field(1e-5, gt=0, description="Ambient pressure")
    r_blast_cells: float = Field(2.0, gt=0, description=(
        "Radius of the kernel-weighted energy deposition, in units of the lattice spacing"))
    box_size: float = Field(1.0, gt=0, description="Side of the periodic cube, centred on the origin")

    @model_validator(mode="after")
    def _blast_fits(self):
        if self.r_blast_cells >= self.resolution / 2:
            raise ValueError(f"problem.r_blast_cells ({self.r_blast_cells}) must be smaller than "
                             f"half the box, resolution/2 = {self.resolution / 2}")
        return self


PROBLEMS = (
    ProblemSpec(SedovProblem, "sedov", periodic=True,
                defaults={"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 0.1, "dt_output": 0.02}}),
)
