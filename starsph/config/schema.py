"""The run configuration: pydantic v2 models (every key described, ranges checked).

Plain numbers are code units (G = 1, the unit system of ``units``); quantity fields also take
strings with units. Field descriptions become the comments of the commented YAML.
"""
from __future__ import annotations

import copy
from typing import Literal, Optional, Union

import astropy.units as u
import numpy as np
from pydantic import BaseModel, Field, create_model, model_validator

from ..physics_registry import declarations
from ..problems import problem_specs
from ..units import CodeUnits
from .base import (GAMMA_DEFAULT, Density, MagneticStrength, PositiveFrequency,  # noqa: F401
                   PositiveLength, PositiveMass, PositiveTemperature, PositiveTime,
                   PositiveVelocity, UniformField, _changed_keys, _Model)
from .quantity import DENSITY, to_code

KERNEL_HFACT = {"cubic": 1.2, "quintic": 1.0, "wendland_c4": 1.5}

# ----------------------------------------------------------------------------- problems
# Each problem declares its model, defaults, needs, checks and set-ups beside its set-up
# (starsph/problems/<module>_config.py, listed in starsph.problems.CONFIG_MODULES).
PROBLEM_SPECS = problem_specs()
PROBLEM_CLASSES = {name: spec.model for name, spec in PROBLEM_SPECS.items()}
PERIODIC_PROBLEMS = tuple(name for name, spec in PROBLEM_SPECS.items() if spec.periodic)
PROBLEMS = tuple(PROBLEM_CLASSES)
Problem = Union[tuple(PROBLEM_CLASSES.values())]
globals().update({model.__name__: model for model in PROBLEM_CLASSES.values()})
from ..problems.shock_tube_config import State  # noqa: E402,F401  (exported by starsph.config)


# ----------------------------------------------------------------------------- sections
class UnitsConfig(_Model):
    length: PositiveLength = Field("1 cm", description="Code length unit (a plain number is in cm)")
    mass: PositiveMass = Field("1 g", description="Code mass unit (a plain number is in g); G = 1 fixes time")

    def code_units(self) -> CodeUnits:
        """The :class:`~starsph.units.CodeUnits` of this section."""
        length = self.length if isinstance(self.length, u.Quantity) else self.length * u.cm
        mass = self.mass if isinstance(self.mass, u.Quantity) else self.mass * u.g
        return CodeUnits.from_quantities(length, mass)


class KernelConfig(_Model):
    name: Literal["cubic", "quintic", "wendland_c4"] = Field("cubic", description="Smoothing kernel")
    hfact: Optional[float] = Field(None, gt=0, description=(
        "h = hfact (m/rho)^(1/3); null = kernel default (cubic 1.2, quintic 1.0, wendland_c4 1.5)"))

    @property
    def resolved_hfact(self) -> float:
        return KERNEL_HFACT[self.name] if self.hfact is None else self.hfact


class WarmMediumConfig(_Model):
    """Gas below ``density`` is isothermal at ``temperature``; above it P/rho falls
    log-linearly to the cold gas's over a factor 2 in density (Phantom's rhocrit0 and
    drhocrit0 = 0.5; eos/barotropic.py)."""

    density: Density = Field(description="Density below which the gas is warm")
    temperature: PositiveTemperature = Field(description="Temperature of the warm gas")


class EosConfig(_Model):
    type: Literal["adiabatic", "isothermal", "barotropic"] = Field("adiabatic", description=(
        "Equation of state: adiabatic (evolves u), isothermal (c_s fixed) or barotropic "
        "(P(rho) in pieces, Phantom's ieos 8)"))
    gamma: float = Field(GAMMA_DEFAULT, ge=1, description=(
        "Adiabatic index (> 1 for adiabatic; ignored, so 1 or the default, otherwise)"))
    cs: Optional[PositiveVelocity] = Field(None, description=(
        "Isothermal sound speed (required when type is isothermal, unused otherwise)"))
    preset: Literal["phantom_ieos8", "bate_bonnell_bromm_2003", "price_bate_2008"] = Field(
        "phantom_ieos8", description=(
            "Barotropic table: phantom_ieos8 (breaks 1e-14, 1e-10, 1e-3, 1e-1 g/cm3, exponents "
            "1.4, 1.1, 5/3, 1.1; Price et al. 2018), bate_bonnell_bromm_2003 (1 then 7/5 above "
            "1e-13 g/cm3), price_bate_2008 (7/5 above 1e-14 g/cm3)"))
    temperature: Optional[PositiveTemperature] = Field(None, description=(
        "Barotropic: temperature of the isothermal gas; null = the preset's 10 K"))
    mu: Optional[float] = Field(None, gt=0, description=(
        "Mean molecular weight, for temperatures (and the ideal gas's c_v = k_B / ((gamma - 1) "
        "mu m_H)); null = the barotropic preset's (2.381 Phantom, 2.46 BBB03), else 2.381"))
    rho_breaks: Optional[list[Density]] = Field(None, description=(
        "Barotropic: transition densities (increasing), replacing the preset's; with gammas"))
    gammas: Optional[list[float]] = Field(None, description=(
        "Barotropic: exponent above each transition density, replacing the preset's"))
    warm_medium: Optional[WarmMediumConfig] = Field(None, description=(
        "Barotropic: a warm low-density branch in pressure equilibrium with the cold gas "
        "(Phantom's rhocrit0/polyk2); null = none, or for a cloud in problem.medium: its "
        "density, at the cloud's temperature times the density contrast"))

    @model_validator(mode="after")
    def _check(self):
        barotropic_keys = [k for k in ("temperature", "rho_breaks", "gammas",
                                       "warm_medium")
                           if getattr(self, k) is not None]
        if self.type != "barotropic" and barotropic_keys:
            raise ValueError(f"eos.{barotropic_keys[0]} is only used when eos.type is "
                             "barotropic: remove it")
        if self.type == "isothermal":
            if self.cs is None:
                raise ValueError("eos.cs is required when eos.type is isothermal")
        elif self.cs is not None:
            raise ValueError(f"eos.cs is only used when eos.type is isothermal: remove it "
                             "(or set it to null)")
        if self.type in ("isothermal", "barotropic"):
            if self.gamma not in (1.0, GAMMA_DEFAULT):
                raise ValueError(f"eos.gamma ({self.gamma}) is ignored when eos.type is "
                                 f"{self.type}: set it to 1 or leave it out")
        elif self.gamma <= 1:
            raise ValueError(f"eos.gamma must be > 1 when eos.type is adiabatic (got {self.gamma})")
        if (self.rho_breaks is None) != (self.gammas is None):
            raise ValueError("eos.rho_breaks and eos.gammas go together: give both or neither")
        return self

    @property
    def resolved_mu(self) -> float:
        """The mean molecular weight: eos.mu, or the barotropic preset's, or Phantom's 2.381."""
        from ..eos import DEFAULT_MU
        from ..eos.barotropic import PRESETS
        if self.mu is not None:
            return float(self.mu)
        return float(PRESETS[self.preset]["mu"]) if self.type == "barotropic" else DEFAULT_MU

    def barotropic_table(self, units: CodeUnits, warm_default=None):
        """The :class:`starsph.eos.barotropic.BarotropicTable` of this section, in ``units``;
        ``warm_default`` (T in K, rho in code units) is the warm branch used when
        ``warm_medium`` is not given."""
        from ..eos.barotropic import PRESETS, BarotropicTable
        preset = PRESETS[self.preset]
        temperature = preset["temperature"] if self.temperature is None else self.temperature
        if isinstance(temperature, u.Quantity):
            temperature = float(temperature.to_value(u.K))
        mu = self.resolved_mu
        if self.rho_breaks is None:
            breaks = [b / units.udens for b in preset["rho_breaks_cgs"]]
            gammas = preset["gammas"]
        else:
            breaks = [to_code(b, units, DENSITY) for b in self.rho_breaks]
            gammas = self.gammas
        warm = warm_default
        if self.warm_medium is not None:
            warm = (float(self.warm_medium.temperature.to_value(u.K)),
                    to_code(self.warm_medium.density, units, DENSITY))
        try:
            return BarotropicTable.from_temperature(temperature, breaks, gammas, mu=mu,
                                                    units=units, form=preset["form"],
                                                    name=self.preset, warm=warm)
        except ValueError as exc:
            raise ValueError(str(exc).replace("barotropic EOS: ", "eos.")) from None


class ViscosityConfig(_Model):
    alpha: float = Field(1.0, ge=0, description="Initial (or, without switch, constant) artificial viscosity alpha")
    alpha_min: float = Field(0.0, ge=0, description="Floor of alpha under the switch")
    alpha_max: float = Field(1.0, ge=0, description="Ceiling of alpha under the switch")
    beta: float = Field(2.0, ge=0, description="Quadratic viscosity coefficient beta")
    switch: Literal["cullen_dehnen", "none"] = Field("cullen_dehnen", description=(
        "Viscosity switch: Cullen & Dehnen (2010), or none (constant alpha)"))
    decay: float = Field(0.1, gt=0, le=1, description="Decay constant sigma_decay of the switch")

    @model_validator(mode="after")
    def _check(self):
        if self.alpha_min > self.alpha_max:
            raise ValueError(f"viscosity.alpha_min ({self.alpha_min}) must not exceed "
                             f"viscosity.alpha_max ({self.alpha_max})")
        if self.switch != "none" and not self.alpha_min <= self.alpha <= self.alpha_max:
            raise ValueError(f"viscosity.alpha ({self.alpha}) must lie in [alpha_min, alpha_max] "
                             f"= [{self.alpha_min}, {self.alpha_max}]")
        return self


class ConductivityConfig(_Model):
    alpha_u: float = Field(1.0, ge=0, description="Artificial conductivity coefficient")
    signal: Literal["pressure", "velocity"] = Field("pressure", description=(
        "Signal speed: pressure = sqrt(|dP|/rho_mean) (Price 2008), velocity = |v.r_hat| (Wadsley et al. 2008)"))


class TimeConfig(_Model):
    t_end: PositiveTime = Field(1.0, description="End time")
    dt_output: Optional[PositiveTime] = Field(None, description="Interval between snapshots; null = t_end/10")
    C_cour: float = Field(0.3, gt=0, le=1, description="Courant factor")
    C_force: float = Field(0.25, gt=0, le=1, description="Force (acceleration) timestep factor")
    dt_max: Optional[PositiveTime] = Field(None, description="Maximum timestep; null = no limit")
    max_steps: Optional[int] = Field(None, gt=0, description="Stop after this many steps; null = no limit")
    individual: bool = Field(False, description=(
        "Individual power-of-two timesteps (blocks of dt_output, or dt_max if smaller), with the "
        "Saitoh & Makino (2009) neighbour limiter and wake-up; false = one global step"))
    dt_min_fraction: float = Field(1e-9, ge=0, lt=1, description=(
        "Stop with a message naming the particles when the timestep falls below this fraction "
        "of t_end (a collapsed timestep)"))

    @property
    def resolved_dt_output(self):
        return self.t_end / 10 if self.dt_output is None else self.dt_output


class NumericsConfig(_Model):
    tol_h: float = Field(1e-4, gt=0, lt=0.1, description="Relative tolerance of the h-rho iterations")
    leaf_size: int = Field(16, ge=2, le=256, description="Maximum particles per leaf of the neighbour tree")
    threads: Optional[int] = Field(None, gt=0, description="Numba threads; null = all cores")
    max_energy_error: Optional[float] = Field(0.25, gt=0, description=(
        "Stop the run when the energy budget (E plus the booked accreted and dissipated "
        "energy, the .ev column ebudget) drifts by more than this fraction of its scale, the "
        "largest max(|E_pot|, E_kin + E_mag + E_psi) so far: a blow-up; null = never.  "
        "Checked at every .ev row, whatever the physics.  The README main job's members close "
        "to 3.5e-3 to 1.8e-2; 1000-particle clouds with sinks reach 2e-2 to 7e-2"))


class OutputConfig(_Model):
    ev_every: int = Field(1, gt=0, description=(
        "Steps between rows of the .ev time series and of the sink log"))
    progress: bool = Field(True, description="Show a progress bar (interactive runs only)")
    time_unit: Literal["auto", "code", "s", "yr", "kyr", "Myr"] = Field("auto", description=(
        "Unit of the time in the progress bar and the log: auto = Myr when the code time "
        "unit is a year or more (densities then in g/cm3), code units otherwise"))


class _RunSections(_Model):
    """The sections of a run that every run has (RunConfig adds the declared physics')."""

    name: str = Field("run", pattern=r"^[A-Za-z0-9_-]+$", description=(
        "Run name: the snapshot prefix <name>_NNNNN.h5 (letters, digits, _ and - only)"))
    problem: Problem = Field(discriminator="type", description=(
        "Initial conditions; the keys depend on problem.type"))
    units: UnitsConfig = Field(default_factory=UnitsConfig, description="Code units (G = 1)")
    kernel: KernelConfig = Field(default_factory=KernelConfig, description="SPH kernel")
    eos: EosConfig = Field(default_factory=EosConfig, description="Equation of state")
    viscosity: ViscosityConfig = Field(default_factory=ViscosityConfig, description="Artificial viscosity")
    conductivity: ConductivityConfig = Field(default_factory=ConductivityConfig,
                                             description="Artificial thermal conductivity")
    time: TimeConfig = Field(default_factory=TimeConfig, description="Time integration and output times")
    numerics: NumericsConfig = Field(default_factory=NumericsConfig, description="Numerical parameters")
    output: OutputConfig = Field(default_factory=OutputConfig, description="Diagnostics output")


class _Run(_Model):
    """What a run's configuration computes and checks across its sections."""

    def _warm_branch(self):
        """(T, rho_w) of the warm branch that puts a cloud's medium in pressure equilibrium:
        the medium (rho_cloud/C) at T = T_cloud x C (Price & Bate 2007), warm up to
        rho_w = 2 rho_cloud/C, cold from 4 rho_cloud/C on (rho_cloud/7.5 at C = 30, Phantom's
        sphere-in-box), so that underdense cloud gas stays at the cloud's temperature."""
        from ..eos.barotropic import WARM_RAMP
        prob = self.problem
        if getattr(prob, "medium", None) is None or self.eos.type != "barotropic":
            return None
        units = self.units.code_units()
        rho_c = prob.density(units)
        t_cold = float(self.eos.barotropic_table(units).temperature(np.array([rho_c]))[0])
        contrast = prob.medium.density_contrast
        rho_w = 2.0 * rho_c / contrast
        if WARM_RAMP * rho_w > 0.5 * rho_c:
            raise ValueError(
                f"problem.medium.density_contrast ({contrast:g}) is too small for a barotropic "
                f"cloud: the warm medium's transition to cold gas (from {2:g} to "
                f"{2 * WARM_RAMP:g} times the medium's density) would reach into the cloud; "
                f"use a contrast of at least {4 * WARM_RAMP:g} (30 in Price & Bate 2007)")
        return (t_cold * contrast, rho_w)

    def barotropic_table(self):
        """The run's barotropic EOS in code units, with the medium's warm branch if any."""
        return self.eos.barotropic_table(self.units.code_units(), self._warm_branch())

    @model_validator(mode="before")
    @classmethod
    def _migrate(cls, data):
        """Keys that older versions wrote (snapshots, campaign members) in today's places."""
        if isinstance(data, dict):
            data = copy.deepcopy(data)
            for decl in declarations():
                if decl.migrate is not None:
                    decl.migrate(data)
        return data

    @model_validator(mode="after")
    def _consistent(self):
        if self.eos.type == "barotropic":
            self.barotropic_table()                                 # errors name the key
        check = PROBLEM_SPECS[self.problem.type].check
        if check is not None:
            check(self)
        for decl in declarations():
            if decl.check_run is not None:
                decl.check_run(self)
        return self


def _sections() -> dict:
    """The sections of RunConfig in order: every run's, with each declared physics' section
    (starsph.physics_registry) right after the section its ``section_after`` names (after
    those placed there before it), or else at the end, in registration order; this gives
    output, mhd, gravity, sinks, radiation."""
    sections = {name: (info.annotation, info) for name, info in _RunSections.model_fields.items()}
    order, placed = list(sections), {}
    for decl in declarations():
        model = decl.section_model()
        sections[decl.name] = (model, Field(default_factory=model, description=decl.description))
        anchor = decl.section_after
        if anchor is None:
            order.append(decl.name)
            continue
        if anchor not in order:
            raise ValueError(f"physics {decl.name!r} puts its section after {anchor!r}, which "
                             f"is no section of the run: {', '.join(order)}")
        i = order.index(anchor) + 1
        while i < len(order) and placed.get(order[i]) == anchor:
            i += 1
        order.insert(i, decl.name)
        placed[decl.name] = anchor
    return {name: sections[name] for name in order}


RunConfig = create_model(
    "RunConfig", __base__=_Run, __module__=__name__,
    __doc__="A complete run: problem, units and numerics.", **_sections())


# Non-problem overrides of a good default run, per problem, and the named set-ups: a
# problem's default run with some values replaced (as Phantom's setups); both are declared by
# the problems (ProblemSpec.defaults, ProblemSpec.setups).
PROBLEM_DEFAULTS = {name: spec.defaults for name, spec in PROBLEM_SPECS.items()}
SETUPS = {setup: (name, changes) for name, spec in PROBLEM_SPECS.items()
          for setup, changes in spec.setups.items()}


def _merged(base: dict, changes: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def default_config(problem: str) -> RunConfig:
    """A good default run of ``problem`` or of a named set-up (named after it)."""
    if problem in SETUPS:
        kind, changes = SETUPS[problem]
    elif problem in PROBLEM_CLASSES:
        kind, changes = problem, {}
    else:
        from .yamlio import ConfigError
        raise ConfigError(f"unknown problem {problem!r}; known problems: {', '.join(PROBLEMS)}; "
                          f"set-ups: {', '.join(SETUPS)}")
    data = _merged({"problem": {"type": kind}}, PROBLEM_DEFAULTS[kind])
    data = _merged(data, changes)
    return RunConfig.model_validate({"name": problem, **data})
