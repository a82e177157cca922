"""The ``problem:`` section of the radiating shock (:mod:`.rad_shock`) and its supercritical
set-up."""
from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field

from ..config.base import (GAMMA_DEFAULT, Density, PositiveLength, PositiveTemperature,
                           PositiveVelocity, _Model)
from . import ProblemSpec


class RadShockProblem(_Model):
    """Sub- and supercritical radiating shocks in the set-up of Ensman (1994, ApJ 424, 275) as
    run by Whitehouse & Bate (2004, MNRAS 350, 1078): uniform gas of rho = 7.78e-10 g/cm3 at
    T_gas = T_rad = 10 K, kappa rho = 3.1e-10 /cm, driven into a wall at `velocity` over a
    domain of `length` = 7e10 cm.  Here two streams collide at x = 0 in a long, thin periodic
    box (the collision plane is the wall by symmetry); beyond `length` each stream's velocity
    falls linearly to zero at the periodic edge over `ramp`, so the box holds no diverging
    jump.  Needs radiation.enabled with a constant opacity and the adiabatic EOS."""

    type: Literal["rad_shock"] = Field("rad_shock", description="Problem type")
    velocity: PositiveVelocity = Field("6 km/s", description=(
        "Speed of each stream towards the collision plane (the piston speed of the wall "
        "frame): 6 km/s is subcritical, 20 km/s supercritical"))
    rho: Density = Field("7.78e-10 g/cm3", description="Upstream density")
    temperature: PositiveTemperature = Field("10 K", description=(
        "Upstream gas temperature; the radiation starts at the gas temperature"))
    length: PositiveLength = Field("7e10 cm", description=(
        "Distance from the collision plane (the wall) over which each stream is uniform, "
        "Ensman's domain"))
    ramp: Optional[PositiveLength] = Field(None, description=(
        "Width beyond `length` over which the stream's speed falls linearly to zero at the "
        "periodic edge; null: velocity * time.t_end, so that each half-box holds the gas "
        "Ensman's domain holds at t_end (its own plus what flowed in), and the ramp's gas "
        "expands by no more than a factor 2 by t_end"))
    resolution: int = Field(64, ge=8, description=(
        "Close-packed lattice cells along `length` (4 particles per cell; the mean spacing is "
        "length / resolution / 4^(1/3))"))
    width: int = Field(5, ge=5, description=(
        "Close-packed cells across y and z (>= 5: the kernel support must stay below half "
        "the cross-section while the ramp's gas expands by 2)"))


def check_rad_shock(run) -> None:
    """The radiating shock against the other sections: radiation with a constant opacity and
    the ideal gas."""
    if not run.radiation.enabled:
        raise ValueError("problem 'rad_shock' is a radiation test: set radiation.enabled: true")
    if run.radiation.opacity.type != "constant":
        raise ValueError("problem 'rad_shock' is Ensman's (1994) constant-opacity shock: set "
                         "radiation.opacity.type: constant (with its kappa)")
    if run.eos.type != "adiabatic":
        raise ValueError("problem 'rad_shock' needs the ideal gas: set eos.type: adiabatic")


_DEFAULTS = {
    "eos": {"gamma": GAMMA_DEFAULT, "mu": 0.6},
    # kappa = 3.1e-10 / 7.78e-10 cm2/g: kappa rho = 3.1e-10 /cm upstream (Ensman 1994)
    # the Picard iteration contracts by ~0.3 per iteration here: rtol 1e-4 stops about four
    # iterations before 1e-6 and eight before the default 1e-8, with E and u good to ~1e-4
    # (far below the shock's percent-level errors); every iterate conserves sum m (u + xi)
    "radiation": {"enabled": True, "dt_exchange": 0.1,
                  "nonlinear": {"rtol": 1e-4},
                  "opacity": {"type": "constant", "kappa": "0.398457583547558 cm2/g"}},
    "time": {"t_end": "3.8e4 s", "dt_output": "3.8e3 s"},
    "output": {"time_unit": "s"},
}

PROBLEMS = (
    ProblemSpec(RadShockProblem, "rad_shock", periodic=True, check=check_rad_shock,
                defaults=_DEFAULTS,
                setups={
                    # Ensman (1994) / WB04 supercritical shock: 20 km/s, compared at 7.5e3 s
                    "rad_shock_supercritical": {
                        "problem": {"velocity": "20 km/s"},
                        "time": {"t_end": "7.5e3 s", "dt_output": "7.5e2 s"}}}),
)
