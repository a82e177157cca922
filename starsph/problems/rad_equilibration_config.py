"""The ``problem:`` section of the gas-radiation equilibration test (:mod:`.rad_equilibration`)
and its heating set-up."""
from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..config.base import GAMMA_DEFAULT, Density, PositiveLength, _Model
from ..config.quantity import PRESSURE, QuantityType
from . import ProblemSpec

EnergyDensity = QuantityType(PRESSURE, positive=True)


class RadEquilibrationProblem(_Model):
    """Gas-radiation thermal equilibration (Turner & Stone 2001, ApJS 135, 95, section 4.1):
    a static, uniform periodic box of gas (rho = 1e-7 g/cm3, kappa = 0.4 cm2/g so that
    kappa rho = 4e-8 /cm, mu = 0.6, gamma = 5/3) with E = 1e12 erg/cm3 and a gas energy
    density of 1e10 erg/cm3 (cooling) or 1e2 erg/cm3 (heating, the set-up
    rad_equilibration_heating); E stays uniform, so the gas follows
    de/dt = c kappa_P rho (E - a T^4).  Needs radiation.enabled."""

    type: Literal["rad_equilibration"] = Field("rad_equilibration", description="Problem type")
    resolution: int = Field(8, ge=6, description=(
        "Particles per side of the cubic lattice (>= 6: the kernel support must stay below "
        "half the periodic box)"))
    box_size: PositiveLength = Field("1e16 cm", description=(
        "Side of the periodic cube (E is uniform, so it does not enter the exchange; a large "
        "box keeps the sound-crossing Courant step from limiting the run)"))
    rho: Density = Field("1e-7 g/cm3", description="Gas density")
    e_gas: EnergyDensity = Field("1e10 erg/cm3", description=(
        "Initial gas energy density rho u (1e10 erg/cm3 cools, 1e2 erg/cm3 heats)"))
    E_rad: EnergyDensity = Field("1e12 erg/cm3", description=(
        "Initial radiation energy density E (sets xi = E/rho; radiation.initial.temperature "
        "must stay null)"))


def check_radiation_test(run) -> None:
    """A radiation test (this one or rad_diffusion) against the other sections of ``run``: it
    needs radiation, sets E itself and compares with a solution for a constant opacity."""
    if not run.radiation.enabled:
        raise ValueError(f"problem {run.problem.type!r} is a radiation test: set "
                         "radiation.enabled: true")
    if run.radiation.initial.temperature is not None:
        raise ValueError(f"radiation.initial.temperature is set, but problem "
                         f"{run.problem.type!r} sets E itself: remove "
                         "radiation.initial.temperature")
    if run.radiation.opacity.type != "constant":
        raise ValueError(f"problem {run.problem.type!r} compares with a solution for "
                         "a constant opacity: set radiation.opacity.type: constant "
                         "(with its kappa)")


PROBLEMS = (
    ProblemSpec(RadEquilibrationProblem, "rad_equilibration", periodic=True,
                check=check_radiation_test,
                defaults={"eos": {"gamma": GAMMA_DEFAULT, "mu": 0.6},
                          "radiation": {"enabled": True,
                                        "opacity": {"type": "constant", "kappa": "0.4 cm2/g"}},
                          "time": {"t_end": "1e-6 s", "dt_output": "1e-7 s",
                                   "dt_min_fraction": 1e-13},
                          "output": {"time_unit": "s"}},
                setups={
                    # Turner & Stone (2001) section 4.1, the gas heated by the radiation
                    # (1e2 erg/cm3)
                    "rad_equilibration_heating": {"problem": {"e_gas": "1e2 erg/cm3"}}}),
)
