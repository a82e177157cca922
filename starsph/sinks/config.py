"""The ``sinks:`` section of a run (Bate, Bonnell & Price 1995, MNRAS 277, 362; Price et al.
2018, PASA 35, e031, s2.8) and its code-unit parameters (``phys.sinks``, a :class:`SinkParams`).

The schema takes the section from the sinks' declaration (:mod:`.declaration`); this module
imports only the config's base models, so that a configuration loads no Numba.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Optional

import astropy.units as u
from pydantic import Field, model_validator

from ..config.base import Density, PositiveLength, _Model
from ..config.quantity import DENSITY, LENGTH, QuantityType, to_code

NonNegativeLength = QuantityType(LENGTH)


class SinksConfig(_Model):
    enabled: bool = Field(False, description=(
        "Sink particles (Bate, Bonnell & Price 1995): creation, accretion, sink gravity"))
    rho_crit: Density = Field("1e-10 g/cm3", description=(
        "Creation density threshold (Price & Bate 2008 with the barotropic EOS)"))
    r_acc: PositiveLength = Field("5 au", description="Accretion radius of new sinks")
    r_crit: Optional[PositiveLength] = Field(None, description=(
        "No new sink within r_crit of an existing one; null = 2 r_acc"))
    f_acc: float = Field(0.8, gt=0, le=1, description=(
        "Gas inside f_acc r_acc is accreted without the bound and angular-momentum tests"))
    h_soft_sinkgas: NonNegativeLength = Field(0.0, description=(
        "Softening of sink-gas gravity (0 = none beyond the gas kernel)"))
    h_soft_sinksink: NonNegativeLength = Field(0.0, description=(
        "Softening of sink-sink gravity (0 = point masses)"))
    thermal_term: Literal["virial", "internal"] = Field("virial", description=(
        "Thermal support in the creation test: virial = (3/2) sum m P/rho (the virial "
        "theorem's, whatever the EOS), internal = sum m u (Phantom's; 10 P/rho at gamma 1.1)"))
    magnetic_support: bool = Field(False, description=(
        "Count the magnetic energy in the creation virial test (against over-fragmentation in "
        "MHD runs, Phantom issue #701)"))
    merge_radius: Optional[PositiveLength] = Field(None, description=(
        "Merge two sinks closer than this that are gravitationally bound (Phantom's "
        "r_merge_cond); null = never merge"))
    merge_radius_unconditional: Optional[PositiveLength] = Field(None, description=(
        "Merge two sinks closer than this whether bound or not (Phantom's r_merge_uncond; "
        "at most merge_radius); null = none"))

    @model_validator(mode="after")
    def _nonnegative(self):
        for key in ("h_soft_sinkgas", "h_soft_sinksink"):
            value = getattr(self, key)
            number = float(value.value) if isinstance(value, u.Quantity) else float(value)
            if number < 0:
                raise ValueError(f"sinks.{key} must be >= 0 (got {value})")
        if self.merge_radius_unconditional is not None:
            if self.merge_radius is None or \
                    u.Quantity(self.merge_radius_unconditional) > u.Quantity(self.merge_radius):
                raise ValueError("sinks.merge_radius_unconditional must not exceed "
                                 "sinks.merge_radius (set merge_radius too)")
        return self


@dataclass(frozen=True)
class SinkParams:
    """The sink parameters of a run in code units (``phys.sinks``; None without sinks)."""

    rho_crit: float                 # creation density threshold
    r_acc: float                    # accretion radius of new sinks
    r_crit: float                   # no new sink within r_crit of an existing one
    f_acc: float                    # inside f_acc r_acc gas is accreted without the tests
    h_soft_sinkgas: float           # softening of sink-gas gravity
    h_soft_sinksink: float          # softening of sink-sink gravity
    thermal: str                    # "virial" or "internal" (the creation test's thermal term)
    magnetic: bool                  # count the magnetic energy in the creation test
    merge_radius: float             # 0: sinks never merge
    merge_radius_uncond: float      # merge whether bound or not closer than this


def build_sinks(section: SinksConfig, units) -> SinkParams:
    """The :class:`SinkParams` of ``section`` in ``units``; r_crit defaults to 2 r_acc."""
    r_acc = to_code(section.r_acc, units, LENGTH)

    def length(value):
        return 0.0 if value is None else to_code(value, units, LENGTH)

    return SinkParams(
        rho_crit=to_code(section.rho_crit, units, DENSITY), r_acc=r_acc,
        r_crit=2.0 * r_acc if section.r_crit is None else length(section.r_crit),
        f_acc=section.f_acc, h_soft_sinkgas=length(section.h_soft_sinkgas),
        h_soft_sinksink=length(section.h_soft_sinksink), thermal=section.thermal_term,
        magnetic=section.magnetic_support, merge_radius=length(section.merge_radius),
        merge_radius_uncond=length(section.merge_radius_unconditional))


def check_run(run) -> None:
    """Sinks are gravitating point masses: they need self-gravity."""
    if run.sinks.enabled and not run.gravity.enabled:
        raise ValueError("sinks.enabled needs gravity.enabled: true (sinks are gravitating "
                         "point masses)")
