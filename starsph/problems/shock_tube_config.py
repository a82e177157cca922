"""The ``problem:`` section of the Sod shock tube (:mod:`.shock_tube`), and the tube geometry and
uniform state the MHD shock tubes share (:mod:`.mhd_shock_tube_config`)."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config.base import _Model
from . import ProblemSpec


class State(_Model):
    """A uniform hydrodynamic state."""

    rho: float = Field(1.0, gt=0, description="Density")
    P: float = Field(1.0, gt=0, description="Pressure")
    v: float = Field(0.0, description="Velocity along x")


class _TubeGeometry(_Model):
    resolution: int = Field(64, gt=3, description="Particles per unit length in the left (dense) state")
    lattice: Literal["cubic", "close_packed"] = Field("close_packed", description="Particle lattice")
    x_interface: float = Field(0.0, description="Position of the interface")
    length: float = Field(2.0, gt=0, description=(
        "Length of the periodic tube [x_interface - length/2, x_interface + length/2]; a second, "
        "mirrored interface sits at the wrap, and only the central half is compared with the "
        "reference solution"))
    width: int = Field(8, gt=1, description="Lattice cells of the right (coarse) state across y and z")


class SodProblem(_TubeGeometry):
    type: Literal["sod"] = Field("sod", description="Problem type")
    left: State = Field(default_factory=lambda: State(rho=1.0, P=1.0),
                        description="Left (x < x_interface) state")
    right: State = Field(default_factory=lambda: State(rho=0.125, P=0.1),
                         description="Right (x > x_interface) state")


PROBLEMS = (
    ProblemSpec(SodProblem, "shock_tube", periodic=True,
                defaults={"eos": {"gamma": 1.4}, "time": {"t_end": 0.2, "dt_output": 0.05}}),
)
