"""The ``problem:`` section of the radiation diffusion test (:mod:`.rad_diffusion`)."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config.base import GAMMA_DEFAULT, Density, PositiveLength, PositiveTemperature, _Model
from . import ProblemSpec
from .rad_equilibration_config import check_radiation_test


class RadDiffusionProblem(_Model):
    """Diffusion of a Gaussian pulse of radiation energy in a static, optically thick, uniform
    periodic box: E = E0 [1 + A exp(-r^2 / 2 sigma0^2)] with E0 = a T0^4 spreads as
    E0 [1 + A (sigma0/sigma)^3 exp(-r^2 / 2 sigma^2)], sigma^2 = sigma0^2 + 2 D t,
    D = c / (3 kappa rho) (lambda = 1/3), summed over the periodic images.  The gas starts at
    the local radiation temperature and holds a small fraction of the energy (rho c_v T /
    a T^4 ~ 3e-6 at the defaults), and its sound crossing of the pulse takes ~100 times the run
    (t_end doubles the variance at the defaults), so the radiation diffuses alone.  Needs
    radiation.enabled with a constant opacity."""

    type: Literal["rad_diffusion"] = Field("rad_diffusion", description="Problem type")
    resolution: int = Field(16, ge=8, description="Particles per side of the cubic lattice")
    box_size: PositiveLength = Field("2.5e19 cm", description="Side of the periodic cube")
    rho: Density = Field("1e-16 g/cm3", description=(
        "Gas density (kappa rho sigma0 = 100 at the defaults: optically thick)"))
    temperature: PositiveTemperature = Field("1e4 K", description=(
        "Background radiation temperature T0, E0 = a T0^4 (the gas starts at the local "
        "radiation temperature)"))
    amplitude: float = Field(1.0, gt=0, description="A, the pulse's peak over E0")
    sigma0: float = Field(0.1, gt=0, lt=0.25, description=(
        "Initial width of the pulse in units of the box side"))


PROBLEMS = (
    # t_end doubles the pulse's variance: sigma0^2 / (2 D), D = c / (3 kappa rho); 32 steps
    ProblemSpec(RadDiffusionProblem, "rad_diffusion", periodic=True,
                check=check_radiation_test,
                defaults={"eos": {"gamma": GAMMA_DEFAULT, "mu": 0.6},
                          "radiation": {"enabled": True,
                                        "opacity": {"type": "constant", "kappa": "0.4 cm2/g"}},
                          "time": {"t_end": "1.25087e10 s", "dt_output": "3.127175e9 s",
                                   "dt_max": "3.90896875e8 s"},
                          "output": {"time_unit": "yr"}}),
)
