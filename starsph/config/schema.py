"""The run configuration: pydantic v2 models (every key described, ranges checked).

Plain numbers are code units (G = 1, the unit system of ``units``); quantity fields also take
strings with units. Field descriptions become the comments of the commented YAML.
"""
from __future__ import annotations

import copy
from typing import Literal, Optional, Union

import astropy.units as u
from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..units import CodeUnits
from .quantity import LENGTH, MASS, TIME, VELOCITY, QuantityType

PositiveLength = QuantityType(LENGTH, positive=True)
PositiveMass = QuantityType(MASS, positive=True)
PositiveTime = QuantityType(TIME, positive=True)
PositiveVelocity = QuantityType(VELOCITY, positive=True)

KERNEL_HFACT = {"cubic": 1.2, "quintic": 1.0, "wendland_c4": 1.5}
GAMMA_DEFAULT = 5.0 / 3.0


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_default=True, validate_assignment=True,
                              allow_inf_nan=False)


# ----------------------------------------------------------------------------- problems
class State(_Model):
    """A uniform hydrodynamic state."""

    rho: float = Field(1.0, gt=0, description="Density")
    P: float = Field(1.0, gt=0, description="Pressure")
    v: float = Field(0.0, description="Velocity along x")


class SodProblem(_Model):
    type: Literal["sod"] = Field("sod", description="Problem type")
    resolution: int = Field(64, gt=3, description="Particles per unit length in the left (dense) state")
    lattice: Literal["cubic", "close_packed"] = Field("close_packed", description="Particle lattice")
    left: State = Field(default_factory=lambda: State(rho=1.0, P=1.0),
                        description="Left (x < x_interface) state")
    right: State = Field(default_factory=lambda: State(rho=0.125, P=0.1),
                         description="Right (x > x_interface) state")
    x_interface: float = Field(0.0, description="Position of the interface")
    length: float = Field(2.0, gt=0, description=(
        "Length of the periodic tube [x_interface - length/2, x_interface + length/2]; a second, "
        "mirrored interface sits at the wrap, and only the central half is compared with the "
        "exact solution"))
    width: int = Field(8, gt=1, description="Lattice cells of the right (coarse) state across y and z")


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


class KelvinHelmholtzProblem(_Model):
    type: Literal["kelvin_helmholtz"] = Field("kelvin_helmholtz", description="Problem type")
    resolution: int = Field(64, gt=7, description="Particles across the unit box in x")
    layers: int = Field(8, ge=1, description="Lattice layers in z of the thin periodic slab (the kernel support must stay below half the slab: >= 6 for the cubic kernel)")
    rho1: float = Field(1.0, gt=0, description="Density of the outer layers (|y - 1/2| > 1/4)")
    rho2: float = Field(2.0, gt=0, description="Density of the central stripe")
    U1: float = Field(0.5, description="x velocity of the outer layers")
    U2: float = Field(-0.5, description="x velocity of the central stripe")
    L: float = Field(0.025, gt=0, description="Smoothing length of the shear layers (McNally et al. 2012)")
    P: float = Field(2.5, gt=0, description="Uniform pressure")
    amplitude: float = Field(0.01, ge=0, description="Seed perturbation amplitude A of v_y = A sin(4 pi x)")


class UniformBoxProblem(_Model):
    type: Literal["uniform_box"] = Field("uniform_box", description="Problem type")
    resolution: int = Field(32, gt=3, description="Particles per side")
    lattice: Literal["cubic", "close_packed"] = Field("close_packed", description="Particle lattice")
    rho: float = Field(1.0, gt=0, description="Density")
    box_size: float = Field(1.0, gt=0, description="Side of the periodic cube")
    v_rms: float = Field(0.0, ge=0, description="Random (Gaussian, seeded) velocity dispersion")
    seed: int = Field(42, ge=0, description="Random seed for the velocities")
    u: float = Field(1.0, gt=0, description="Specific internal energy")


PROBLEM_CLASSES = {"sod": SodProblem, "sedov": SedovProblem,
                   "kelvin_helmholtz": KelvinHelmholtzProblem, "uniform_box": UniformBoxProblem}
PROBLEMS = tuple(PROBLEM_CLASSES)
Problem = Union[SodProblem, SedovProblem, KelvinHelmholtzProblem, UniformBoxProblem]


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


class EosConfig(_Model):
    type: Literal["adiabatic", "isothermal"] = Field("adiabatic", description="Equation of state")
    gamma: float = Field(GAMMA_DEFAULT, ge=1, description=(
        "Adiabatic index (> 1 for adiabatic; ignored, so 1 or the default, for isothermal)"))
    cs: Optional[PositiveVelocity] = Field(None, description=(
        "Isothermal sound speed (required when type is isothermal, unused otherwise)"))

    @model_validator(mode="after")
    def _check(self):
        if self.type == "isothermal":
            if self.cs is None:
                raise ValueError("eos.cs is required when eos.type is isothermal")
            if self.gamma not in (1.0, GAMMA_DEFAULT):
                raise ValueError(f"eos.gamma ({self.gamma}) is ignored when eos.type is "
                                 "isothermal: set it to 1 or leave it out")
        else:
            if self.gamma <= 1:
                raise ValueError(f"eos.gamma must be > 1 when eos.type is adiabatic (got {self.gamma})")
            if self.cs is not None:
                raise ValueError("eos.cs is only used when eos.type is isothermal: remove it "
                                 "(or set it to null)")
        return self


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

    @property
    def resolved_dt_output(self):
        return self.t_end / 10 if self.dt_output is None else self.dt_output


class NumericsConfig(_Model):
    tol_h: float = Field(1e-4, gt=0, lt=0.1, description="Relative tolerance of the h-rho iterations")
    leaf_size: int = Field(16, ge=2, le=256, description="Maximum particles per leaf of the neighbour tree")
    threads: Optional[int] = Field(None, gt=0, description="Numba threads; null = all cores")


class OutputConfig(_Model):
    ev_every: int = Field(1, gt=0, description="Steps between rows of the .ev time-series file")
    progress: bool = Field(True, description="Show a progress bar (interactive runs only)")


class RunConfig(_Model):
    """A complete run: problem, units and numerics."""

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


# Non-problem overrides of a good default run, per problem.
PROBLEM_DEFAULTS = {
    "sod": {"eos": {"gamma": 1.4}, "time": {"t_end": 0.2, "dt_output": 0.05}},
    "sedov": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 0.1, "dt_output": 0.02}},
    "kelvin_helmholtz": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 1.5, "dt_output": 0.1}},
    "uniform_box": {"eos": {"type": "isothermal", "cs": 1.0}, "time": {"t_end": 0.1}},
}


def default_config(problem: str) -> RunConfig:
    """A good default run of ``problem`` (named after it)."""
    if problem not in PROBLEM_CLASSES:
        from .yamlio import ConfigError
        raise ConfigError(f"unknown problem {problem!r}; known problems: {', '.join(PROBLEMS)}")
    data = copy.deepcopy(PROBLEM_DEFAULTS[problem])
    return RunConfig.model_validate({"name": problem, "problem": {"type": problem}, **data})
