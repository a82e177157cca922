"""The ``problem:`` sections of the MHD shock tubes (:mod:`.mhd_shock_tube`): Brio & Wu, Ryu &
Jones 2a and the Mach-25 colliding flows."""
from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from ..config.base import GAMMA_DEFAULT, _Model
from . import ProblemSpec
from .shock_tube_config import _TubeGeometry


class MHDState(_Model):
    """A uniform magnetohydrodynamic state (code units, magnetic pressure B^2/2)."""

    rho: float = Field(1.0, gt=0, description="Density")
    P: float = Field(1.0, gt=0, description="Pressure")
    v: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="Velocity (vx, vy, vz)")
    B_yz: tuple[float, float] = Field((0.0, 0.0), description="Transverse field (By, Bz)")


_SQRT4PI = math.sqrt(4.0 * math.pi)


class BrioWuProblem(_TubeGeometry):
    """Brio & Wu (1988, JCP 75, 400) shock tube, gamma = 2, t = 0.1."""

    type: Literal["brio_wu"] = Field("brio_wu", description="Problem type")
    left: MHDState = Field(default_factory=lambda: MHDState(rho=1.0, P=1.0, B_yz=(1.0, 0.0)),
                           description="Left state")
    right: MHDState = Field(default_factory=lambda: MHDState(rho=0.125, P=0.1, B_yz=(-1.0, 0.0)),
                            description="Right state")
    Bx: float = Field(0.75, description="Uniform normal field Bx")


class RyuJones2aProblem(_TubeGeometry):
    """Ryu & Jones (1995, ApJ 442, 228) test 2a, gamma = 5/3, t = 0.2 (B here is theirs / sqrt(4 pi))."""

    type: Literal["ryu_jones_2a"] = Field("ryu_jones_2a", description="Problem type")
    length: float = Field(4.0, gt=0, description=(
        "Length of the periodic tube; the mirrored interface at the wrap is a strong rarefaction "
        "(v_x = 1.2 against 0), so the tube is longer than for Brio-Wu"))
    left: MHDState = Field(default_factory=lambda: MHDState(
        rho=1.08, P=0.95, v=(1.2, 0.01, 0.5), B_yz=(3.6 / _SQRT4PI, 2.0 / _SQRT4PI)),
        description="Left state")
    right: MHDState = Field(default_factory=lambda: MHDState(
        rho=1.0, P=1.0, B_yz=(4.0 / _SQRT4PI, 2.0 / _SQRT4PI)), description="Right state")
    Bx: float = Field(2.0 / _SQRT4PI, description="Uniform normal field Bx")


class MHDMach25Problem(_TubeGeometry):
    """Two colliding flows making two Mach-25 fast shocks (Dai & Woodward 1994; Balsara 1998;
    Price & Monaghan 2004): rho = 1, P = 1, v_x = +-36.87, B = (4, 4, 1)/sqrt(4 pi), gamma = 5/3,
    t = 0.03 (the shocks are at x = +-0.371).  The mirrored interface at the wrap is a
    near-vacuum whose signals travel inward at ~39, so the tube is 5 long."""

    type: Literal["mhd_mach25"] = Field("mhd_mach25", description="Problem type")
    length: float = Field(5.0, gt=0, description=(
        "Length of the periodic tube (>= 4.7 keeps the wrap's rarefaction out of the central "
        "half by t = 0.03)"))
    left: MHDState = Field(default_factory=lambda: MHDState(
        rho=1.0, P=1.0, v=(36.87, -0.155, -0.0386), B_yz=(4.0 / _SQRT4PI, 1.0 / _SQRT4PI)),
        description="Left state")
    right: MHDState = Field(default_factory=lambda: MHDState(
        rho=1.0, P=1.0, v=(-36.87, 0.0, 0.0), B_yz=(4.0 / _SQRT4PI, 1.0 / _SQRT4PI)),
        description="Right state")
    Bx: float = Field(4.0 / _SQRT4PI, description="Uniform normal field Bx")


PROBLEMS = (
    ProblemSpec(BrioWuProblem, "mhd_shock_tube", periodic=True, mhd=True,
                defaults={"eos": {"gamma": 2.0}, "time": {"t_end": 0.1, "dt_output": 0.05},
                          "mhd": {"enabled": True}}),
    ProblemSpec(RyuJones2aProblem, "mhd_shock_tube", periodic=True, mhd=True,
                defaults={"eos": {"gamma": GAMMA_DEFAULT},
                          "time": {"t_end": 0.2, "dt_output": 0.1}, "mhd": {"enabled": True}}),
    ProblemSpec(MHDMach25Problem, "mhd_shock_tube", periodic=True, mhd=True,
                defaults={"eos": {"gamma": GAMMA_DEFAULT},
                          "time": {"t_end": 0.03, "dt_output": 0.01}, "mhd": {"enabled": True}}),
)
