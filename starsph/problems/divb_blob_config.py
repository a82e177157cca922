"""The ``problem:`` section of the divergence-cleaning test (:mod:`.divb_blob`)."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config.base import GAMMA_DEFAULT, _Model
from . import ProblemSpec


class DivBBlobProblem(_Model):
    """Divergence-cleaning test of Dedner et al. (2002) as used by Tricco & Price (2012, section 6.1).

    B_x = (4096 r^8 - 128 r^4 + 1)/sqrt(4 pi) for r = |x - x_c| < 1/sqrt(8), B_z = 1/sqrt(4 pi),
    rho = 1, P = 6, v = (1, 1, 0), gamma = 5/3, periodic box [-1/2, 3/2]^2 (x thin slab in z), so
    the initial field has a div B blob that cleaning must remove.
    """

    type: Literal["divb_blob"] = Field("divb_blob", description="Problem type")
    resolution: int = Field(50, gt=7, description="Particles across the box in x")
    geometry: Literal["slab", "cube"] = Field("slab", description=(
        "slab: the 2D test in a thin periodic slab (r in x, y); cube: the 3D test (r in x, y, z)"))
    layers: int = Field(6, ge=4, description="Lattice layers in z of the slab")


PROBLEMS = (
    ProblemSpec(DivBBlobProblem, "divb_blob", periodic=True, mhd=True,
                defaults={"eos": {"gamma": GAMMA_DEFAULT},
                          "time": {"t_end": 0.5, "dt_output": 0.05}, "mhd": {"enabled": True}}),
)
