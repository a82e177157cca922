"""The ``problem:`` section of the turbulent, magnetised cloud (:mod:`.cloud`) with its
turbulence, rotation, perturbation and medium, the cloud's defaults, its checks against the
other sections, and the Boss & Bodenheimer set-up."""
from __future__ import annotations

import math
from typing import Literal, Optional

from pydantic import Field, model_validator

from ..config.base import (PositiveFrequency, PositiveLength, PositiveMass, PositiveTemperature,
                           _Model)
from ..config.quantity import DENSITY, LENGTH, MASS, to_code
from ..units import CodeUnits
from . import ProblemSpec


class TurbulenceConfig(_Model):
    """A Gaussian random velocity field with P(k) ~ k^power_index (Bate, Bonnell & Bromm 2003)."""

    virial_ratio: Optional[float] = Field(2.0, ge=0, description=(
        "alpha_vir = 2 E_kin / |E_grav| (2 = E_kin = |E_grav|, Price & Bate 2008); give this "
        "or rms_mach"))
    rms_mach: Optional[float] = Field(None, ge=0, description=(
        "rms Mach number against the isothermal sound speed; give this or virial_ratio"))
    power_index: float = Field(-4.0, description="Power spectrum index of |v_k|^2")
    solenoidal_fraction: float = Field(1.0, ge=0, le=1, description=(
        "1 = purely solenoidal, 0 = purely compressive (Federrath et al. 2010 projection)"))
    seed: int = Field(42, ge=0, description="Random seed")
    ngrid: int = Field(64, ge=8, description="Grid cells per side of the velocity cube")

    @model_validator(mode="after")
    def _one_way(self):
        if (self.virial_ratio is None) == (self.rms_mach is None):
            raise ValueError("give exactly one of turbulence.virial_ratio and "
                             "turbulence.rms_mach (set the other to null)")
        return self


class RotationConfig(_Model):
    """Solid-body rotation of the cloud about z, by angular velocity or by
    beta = E_rot/|E_grav| = Omega^2 R^3/(3 G M) (Bate & Burkert 1997: 0.16)."""

    angular_velocity: Optional[PositiveFrequency] = Field(None, description=(
        "Omega, e.g. '7.2e-13 rad/s' (Bate & Burkert 1997); give this or beta"))
    beta: Optional[float] = Field(None, gt=0, description=(
        "E_rot/|E_grav| of the uniform sphere; give this or angular_velocity"))

    @model_validator(mode="after")
    def _one_way(self):
        if (self.angular_velocity is None) == (self.beta is None):
            raise ValueError("give exactly one of rotation.angular_velocity and rotation.beta")
        return self


class PerturbationConfig(_Model):
    """An azimuthal density perturbation rho = rho_0 [1 + A cos(m phi)] (Boss & Bodenheimer
    1979; Bate & Burkert 1997: m = 2, A = 0.1), made by moving particles in azimuth."""

    m: int = Field(2, ge=1, description="Azimuthal mode number")
    amplitude: float = Field(0.1, gt=0, lt=1, description="A, the relative amplitude")


class MediumConfig(_Model):
    """A low-density medium around the cloud in a periodic cube (Price & Bate 2007, 2008;
    Phantom's ``setup_sphereinbox``): it holds the field lines that leave the cloud, so a
    magnetised cloud has no free surface.  Gas pressure is in equilibrium with the cloud
    (a warm branch of the barotropic EOS, or a higher u for the adiabatic EOS); gravity is
    isolated (no periodic images), the box wraps the gas."""

    density_contrast: float = Field(30.0, gt=1, description=(
        "Cloud density over medium density (30 in Price & Bate 2007)"))
    box_side: float = Field(4.0, gt=2, description=(
        "Side of the periodic cube in cloud radii (Phantom's lbox; > 2 contains the cloud)"))


class CloudProblem(_Model):
    """A uniform, turbulent, optionally magnetised sphere (Price & Bate 2008; Bate et al. 2003).

    The defaults are a small, fast version of the Price & Bate (2008) cloud (50 Msun in
    R = 0.1875 pc); give mass, radius and n to run theirs.
    """

    type: Literal["cloud"] = Field("cloud", description="Problem type")
    mass: PositiveMass = Field("5 Msun", description="Cloud mass")
    radius: PositiveLength = Field("0.05 pc", description="Cloud radius")
    n: int = Field(8000, ge=100, description="Particles in the cloud")
    placement: Literal["random", "lattice"] = Field("lattice", description=(
        "Particle placement: a close-packed lattice cut to the sphere, or random"))
    seed: int = Field(1, ge=0, description="Seed of the random placement")
    turbulence: Optional[TurbulenceConfig] = Field(default_factory=TurbulenceConfig,
                                                   description="Turbulent velocities; null = at rest")
    mass_to_flux: Optional[float] = Field(None, description=(
        "Mass-to-flux ratio in units of the critical value (Mouschovias & Spitzer 1976); "
        "null = no field (mu = infinity); needs mhd.enabled"))
    field_direction: tuple[float, float, float] = Field((0.0, 0.0, 1.0), description=(
        "Direction of the uniform initial field"))
    rotation: Optional[RotationConfig] = Field(None, description=(
        "Solid-body rotation about z; null = none"))
    perturbation: Optional[PerturbationConfig] = Field(None, description=(
        "Azimuthal density perturbation (the Boss & Bodenheimer test); null = none"))
    medium: Optional[MediumConfig] = Field(None, description=(
        "Low-density medium in a periodic cube around the cloud (needed with a magnetic "
        "field, which otherwise ends at a free surface); null = vacuum"))
    temperature: Optional[PositiveTemperature] = Field(None, description=(
        "Gas temperature of the cloud with eos.type adiabatic (u = c_v T; the medium is "
        "hotter by the density contrast); null = 10 K. Other EOS set it themselves"))

    @model_validator(mode="after")
    def _check(self):
        if self.mass_to_flux is not None and not (math.isfinite(self.mass_to_flux)
                                                  and self.mass_to_flux > 0):
            raise ValueError(f"problem.mass_to_flux must be a positive finite number (null for "
                             f"no field), got {self.mass_to_flux}")
        return self

    def density(self, units: CodeUnits) -> float:
        """Mean density of the sphere in code units."""
        m = to_code(self.mass, units, MASS)
        r = to_code(self.radius, units, LENGTH)
        return m / (4.0 / 3.0 * math.pi * r**3)


def check_run(run) -> None:
    """The cloud against the other sections of ``run`` (a RunConfig): a field needs MHD, a
    medium a warm EOS, and sinks a creation density above the cloud's and an accretion radius
    that resolves 2h there."""
    prob, units = run.problem, run.units.code_units()
    if prob.mass_to_flux is not None and not run.mhd.enabled:
        raise ValueError("problem.mass_to_flux is set but mhd.enabled is false: set "
                         "mhd.enabled: true, or problem.mass_to_flux: null for no field")
    if prob.medium is not None:
        _medium_in_equilibrium(run)
    if prob.temperature is not None and run.eos.type != "adiabatic":
        raise ValueError(f"problem.temperature is only used when eos.type is adiabatic (the "
                         f"{run.eos.type} EOS sets the temperature): remove it")
    if not run.sinks.enabled:
        return
    rho0 = prob.density(units)
    rho_crit = to_code(run.sinks.rho_crit, units, DENSITY)
    if rho_crit <= rho0:
        raise ValueError(f"sinks.rho_crit ({run.sinks.rho_crit}) is below the cloud's mean "
                         f"density ({rho0 * units.udens:.3g} g/cm3): raise it")
    m = to_code(prob.mass, units, MASS) / prob.n
    h_crit = run.kernel.resolved_hfact * (m / rho_crit) ** (1.0 / 3.0)
    r_acc = to_code(run.sinks.r_acc, units, LENGTH)
    if 2.0 * h_crit >= r_acc:
        raise ValueError(
            f"sinks.r_acc ({run.sinks.r_acc}) is below the resolution: at rho_crit the "
            f"smoothing length gives 2h = {2 * h_crit * units.udist / 1.495978707e13:.3g} au, "
            "so no sink could form (2h < r_acc); raise sinks.r_acc or sinks.rho_crit, or "
            "use more particles")


def _medium_in_equilibrium(run):
    """The cloud's medium needs a warm EOS branch (barotropic) or a hotter u (adiabatic,
    set by the problem); isothermal gas cannot be in pressure equilibrium at a density
    contrast."""
    if run.eos.type == "isothermal":
        raise ValueError("problem.medium needs eos.type barotropic or adiabatic: an "
                         "isothermal medium cannot be in pressure equilibrium with the cloud")


PROBLEMS = (
    ProblemSpec(CloudProblem, "cloud", gravity=True, check=check_run, defaults={
        "units": {"length": "1 pc", "mass": "1 Msun"},
        "eos": {"type": "barotropic", "preset": "phantom_ieos8"},
        "gravity": {"enabled": True}, "conductivity": {"signal": "velocity"},
        "sinks": {"enabled": True, "rho_crit": "1e-13 g/cm3", "r_acc": "60 au"},
        "mhd": {"enabled": True},
        "problem": {"turbulence": {"virial_ratio": 1.0}, "mass_to_flux": 5.0, "medium": {}},
        "time": {"t_end": "0.12 Myr", "dt_output": "0.01 Myr", "dt_max": "0.001 Myr",
                 "individual": True}},
        setups={
            # Boss & Bodenheimer (1979): 1 Msun, R = 3.2e16 cm, 10 K, Omega = 1.6e-12 rad/s
            # (beta = 0.21, alpha = 0.26), rho = rho_0 [1 + 0.5 cos 2 phi]; collapses into a bar
            # whose ends fragment into a binary near 1.27 t_ff = 0.022 Myr (cf. Bate & Burkert
            # 1997).
            "boss_bodenheimer": {
                "problem": {"mass": "1 Msun", "radius": "3.2e16 cm", "n": 5000,
                            "turbulence": None, "mass_to_flux": None, "medium": None,
                            "rotation": {"angular_velocity": "1.6e-12 rad/s"},
                            "perturbation": {"m": 2, "amplitude": 0.5}},
                "mhd": {"enabled": False},
                "sinks": {"r_acc": "30 au"},
                "time": {"t_end": "0.025 Myr", "dt_output": "0.0025 Myr",
                         "dt_max": "0.00025 Myr", "individual": True}}}),
)
