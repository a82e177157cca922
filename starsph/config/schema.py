"""The run configuration: pydantic v2 models (every key described, ranges checked).

Plain numbers are code units (G = 1, the unit system of ``units``); quantity fields also take
strings with units. Field descriptions become the comments of the commented YAML.
"""
from __future__ import annotations

import copy
import math
from typing import Literal, Optional, Union

import astropy.units as u
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..units import CodeUnits
from .quantity import (DENSITY, FREQUENCY, LENGTH, MAGNETIC, MASS, PRESSURE, TEMPERATURE, TIME,
                       VELOCITY, QuantityType, to_code)

PositiveLength = QuantityType(LENGTH, positive=True)
PositiveMass = QuantityType(MASS, positive=True)
PositiveTime = QuantityType(TIME, positive=True)
PositiveVelocity = QuantityType(VELOCITY, positive=True)
MagneticStrength = QuantityType(MAGNETIC)
PositiveTemperature = QuantityType(TEMPERATURE, positive=True)
PositiveFrequency = QuantityType(FREQUENCY, positive=True)
Density = QuantityType(DENSITY, positive=True)

KERNEL_HFACT = {"cubic": 1.2, "quintic": 1.0, "wendland_c4": 1.5}
GAMMA_DEFAULT = 5.0 / 3.0


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_default=True, validate_assignment=True,
                              allow_inf_nan=False)


# ----------------------------------------------------------------------------- magnetic fields
class UniformField(_Model):
    """A uniform magnetic field: a direction and either a strength or a plasma beta."""

    direction: tuple[float, float, float] = Field((1.0, 0.0, 0.0), description=(
        "Direction of the field (normalised here)"))
    strength: Optional[MagneticStrength] = Field(None, description=(
        "|B|: gauss as a string ('10 uG') or a number in code units (mu_0 = 1); give this or beta"))
    beta: Optional[float] = Field(None, gt=0, description=(
        "Plasma beta = 2 P / |B|^2 (code units) of the field against the gas pressure; give this "
        "or strength"))

    @model_validator(mode="after")
    def _one_way(self):
        if self.strength is not None and self.beta is not None:
            raise ValueError("the field is given in two ways (strength and beta): keep one")
        if self.strength is None and self.beta is None:
            raise ValueError("give the field's strength (e.g. '10 uG') or its plasma beta")
        if self.strength is not None:
            value = float(self.strength.value if isinstance(self.strength, u.Quantity)
                          else self.strength)
            if value < 0:
                raise ValueError(f"strength must be >= 0 (got {self.strength}); reverse the "
                                 "direction instead")
        if not math.isfinite(sum(self.direction)) or np.linalg.norm(self.direction) == 0:
            raise ValueError(f"direction {self.direction} must be a finite non-zero vector")
        return self

    def code_vector(self, units: CodeUnits, pressure: float | None) -> np.ndarray:
        """B in code units; a beta needs the gas ``pressure`` (code units)."""
        d = np.asarray(self.direction, dtype=float)
        d = d / np.linalg.norm(d)
        if self.beta is not None:
            if pressure is None:
                raise ValueError("a field given by its plasma beta needs a gas pressure here: "
                                 "give its strength instead")
            return d * math.sqrt(2.0 * pressure / self.beta)
        return d * to_code(self.strength, units, MAGNETIC)


# ----------------------------------------------------------------------------- problems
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


class AlfvenWaveProblem(_Model):
    """Circularly polarised Alfven wave (Toth 2000, JCP 161, 605, section 6.1), 3D slab version.

    rho = 1, P = 0.1, B_par = 1, B_perp = v_perp = amplitude (sin, cos) of 2 pi x_par / lambda,
    a travelling wave at v_A = 1 along the direction ``angle`` from x in the x-y plane.
    """

    type: Literal["alfven_wave"] = Field("alfven_wave", description="Problem type")
    resolution: int = Field(32, gt=3, description="Particles per wavelength along x")
    angle: Literal[0.0, 30.0] = Field(30.0, description=(
        "Angle (degrees) of the wave vector from x in the x-y plane: 30 is Toth's oblique wave "
        "in a (1/cos 30) x (1/sin 30) periodic box; 0 runs it along x"))
    layers: int = Field(6, ge=4, description="Lattice layers in z of the thin periodic slab")
    amplitude: float = Field(0.1, gt=0, description="B_perp / B_par")
    P: float = Field(0.1, gt=0, description="Gas pressure")


class OrszagTangProblem(_Model):
    """Orszag & Tang (1979) vortex, in the form of Price & Monaghan (2005) and Phantom's 3D slab.

    rho = 25/(36 pi), P = 5/(12 pi), v = (-sin 2 pi y, sin 2 pi x), B = B0 (-sin 2 pi y, sin 4 pi x)
    with B0 = 1/sqrt(4 pi), gamma = 5/3, in the periodic unit square (code units, B^2/2).
    """

    type: Literal["orszag_tang"] = Field("orszag_tang", description="Problem type")
    resolution: int = Field(64, gt=7, description="Particles across the unit box in x")
    layers: int = Field(6, ge=4, description="Lattice layers in z of the thin periodic slab")


class CurrentLoopProblem(_Model):
    """Advection of a weak field loop (Gardiner & Stone 2005, JCP 205, 509, section 5.1).

    A_z = A0 (R - r) for r < R: |B| = A0 inside the loop, zero outside; rho = 1, P = 1,
    v = (2, 1) in the periodic box [-1, 1] x [-1/2, 1/2]: one crossing per unit time.
    """

    type: Literal["current_loop"] = Field("current_loop", description="Problem type")
    resolution: int = Field(64, gt=7, description="Particles per unit length in x")
    layers: int = Field(6, ge=4, description="Lattice layers in z of the thin periodic slab")
    A0: float = Field(1e-3, gt=0, description="Loop field strength")
    R: float = Field(0.3, gt=0, lt=0.5, description="Loop radius")
    vz: float = Field(0.0, description="Velocity along z (Gardiner & Stone's 3D variant uses 1)")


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


class EvrardProblem(_Model):
    """Evrard (1988, MNRAS 235, 911) adiabatic collapse: rho = M/(2 pi R^2 r), u = 0.05 GM/R,
    at rest, gamma = 5/3, G = M = R = 1, open boundaries (needs gravity.enabled)."""

    type: Literal["evrard"] = Field("evrard", description="Problem type")
    n: int = Field(20000, ge=100, description="Number of particles")
    placement: Literal["lattice", "random"] = Field("lattice", description=(
        "A close-packed lattice sphere stretched radially (r -> r^(3/2)) to rho ~ 1/r, or "
        "random positions with the same radial mass profile"))
    u0: float = Field(0.05, gt=0, description="Initial specific internal energy (GM/R)")
    seed: int = Field(1, ge=0, description="Random seed (random placement)")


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
    field: Optional[UniformField] = Field(None, description=(
        "Uniform initial magnetic field (needs mhd.enabled); null = none"))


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


PROBLEM_CLASSES = {"sod": SodProblem, "brio_wu": BrioWuProblem,
                   "ryu_jones_2a": RyuJones2aProblem, "mhd_mach25": MHDMach25Problem,
                   "alfven_wave": AlfvenWaveProblem,
                   "orszag_tang": OrszagTangProblem, "current_loop": CurrentLoopProblem,
                   "divb_blob": DivBBlobProblem, "evrard": EvrardProblem, "cloud": CloudProblem,
                   "sedov": SedovProblem,
                   "kelvin_helmholtz": KelvinHelmholtzProblem, "uniform_box": UniformBoxProblem,
                   "rad_equilibration": RadEquilibrationProblem,
                   "rad_diffusion": RadDiffusionProblem}
PERIODIC_PROBLEMS = ("sod", "brio_wu", "ryu_jones_2a", "mhd_mach25", "alfven_wave", "orszag_tang",
                     "current_loop", "divb_blob", "sedov", "kelvin_helmholtz", "uniform_box",
                     "rad_equilibration", "rad_diffusion")
RADIATION_PROBLEMS = ("rad_equilibration", "rad_diffusion")
GRAVITY_PROBLEMS = ("evrard", "cloud")
MHD_PROBLEMS = ("brio_wu", "ryu_jones_2a", "mhd_mach25", "alfven_wave", "orszag_tang", "current_loop",
                "divb_blob")
PROBLEMS = tuple(PROBLEM_CLASSES)
Problem = Union[SodProblem, BrioWuProblem, RyuJones2aProblem, MHDMach25Problem, AlfvenWaveProblem,
                OrszagTangProblem, CurrentLoopProblem, DivBBlobProblem, EvrardProblem,
                CloudProblem, SedovProblem,
                KelvinHelmholtzProblem, UniformBoxProblem, RadEquilibrationProblem,
                RadDiffusionProblem]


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
        "Barotropic: mean molecular weight; null = the preset's (2.381 Phantom, 2.46 BBB03)"))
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
        barotropic_keys = [k for k in ("temperature", "mu", "rho_breaks", "gammas",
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

    def barotropic_table(self, units: CodeUnits, warm_default=None):
        """The :class:`starsph.eos.barotropic.BarotropicTable` of this section, in ``units``;
        ``warm_default`` (T in K, rho in code units) is the warm branch used when
        ``warm_medium`` is not given."""
        from ..eos.barotropic import PRESETS, BarotropicTable
        preset = PRESETS[self.preset]
        temperature = preset["temperature"] if self.temperature is None else self.temperature
        if isinstance(temperature, u.Quantity):
            temperature = float(temperature.to_value(u.K))
        mu = preset["mu"] if self.mu is None else self.mu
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
        "to 4e-3 to 1.6e-2; 1000-particle clouds with sinks reach 2e-2 to 7e-2"))


class ResistivityConfig(_Model):
    alpha_B: float = Field(1.0, ge=0, description=(
        "Artificial resistivity coefficient, signal speed |v_ab x r_ab| (Price et al. 2018)"))


class CleaningConfig(_Model):
    enabled: bool = Field(True, description=(
        "Constrained hyperbolic/parabolic div B cleaning (Tricco, Price & Bate 2016)"))
    sigma: float = Field(1.0, ge=0, description=(
        "Parabolic decay: tau = h/(sigma c_h); sigma * time.C_cour must be <= 1"))
    overclean: float = Field(1.0, ge=1, description="Cleaning speed c_h in units of the fast speed")


class MHDConfig(_Model):
    enabled: bool = Field(False, description="Evolve the magnetic field (SPMHD, B/rho)")
    resistivity: ResistivityConfig = Field(default_factory=ResistivityConfig,
                                           description="Artificial resistivity")
    cleaning: CleaningConfig = Field(default_factory=CleaningConfig,
                                     description="Divergence cleaning")
    tensile_correction: Literal["beta_ramp", "always", "none"] = Field("beta_ramp", description=(
        "Borve et al. (2001) correction: beta_ramp = full below plasma beta 2, off above 10 "
        "(Phantom's choice); always; none"))
    external_field: Optional[UniformField] = Field(None, description=(
        "Uniform external field added to B everywhere (periodic boxes); null = none"))
    max_mean_hdivb: float = Field(1.0, gt=0, description=(
        "Stop the run when the mean h|div B|/|B| exceeds this (the field is then noise)"))

    @model_validator(mode="after")
    def _needs_enabled(self):
        if self.external_field is not None and self.external_field.beta is not None:
            raise ValueError("mhd.external_field needs a strength (e.g. '10 uG'): a plasma beta "
                             "has no single gas pressure to refer to")
        if self.enabled:
            return self
        default = MHDConfig.model_construct().model_dump()
        changed = _changed_keys(self.model_dump(), default, "mhd")
        changed = [k for k in changed if k != "mhd.enabled"]
        if changed:
            raise ValueError(f"{changed[0]} differs from its default but mhd.enabled is false: "
                             "set mhd.enabled: true or remove the MHD options")
        return self


def _changed_keys(values: dict, default: dict, prefix: str) -> list[str]:
    """Dotted keys whose value differs from ``default`` (nested dicts compared key by key)."""
    out = []
    for key, value in values.items():
        ref = default.get(key)
        if isinstance(value, dict) and isinstance(ref, dict):
            out += _changed_keys(value, ref, f"{prefix}.{key}")
        elif value != ref:
            out.append(f"{prefix}.{key}")
    return out


class GravityConfig(_Model):
    enabled: bool = Field(False, description=(
        "Self-gravity: tree walk with kernel-softened forces and the grad-softening term "
        "(Price & Monaghan 2007); isolated (a cloud's periodic medium box included)"))
    theta: float = Field(0.5, gt=0, le=1, description="Tree opening angle")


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


class OutputConfig(_Model):
    ev_every: int = Field(1, gt=0, description=(
        "Steps between rows of the .ev time series and of the sink log"))
    progress: bool = Field(True, description="Show a progress bar (interactive runs only)")
    time_unit: Literal["auto", "code", "s", "yr", "kyr", "Myr"] = Field("auto", description=(
        "Unit of the time in the progress bar and the log: auto = Myr when the code time "
        "unit is a year or more (densities then in g/cm3), code units otherwise"))


from ..radiation.config import RadiationConfig  # noqa: E402  (imports this module's base)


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
    mhd: MHDConfig = Field(default_factory=MHDConfig, description="Magnetic fields (SPMHD)")
    gravity: GravityConfig = Field(default_factory=GravityConfig, description="Self-gravity")
    sinks: SinksConfig = Field(default_factory=SinksConfig, description="Sink particles")
    radiation: RadiationConfig = Field(default_factory=RadiationConfig,
                                       description="Radiation: flux-limited diffusion")

    def _check_cloud(self):
        prob, units = self.problem, self.units.code_units()
        if prob.mass_to_flux is not None and not self.mhd.enabled:
            raise ValueError("problem.mass_to_flux is set but mhd.enabled is false: set "
                             "mhd.enabled: true, or problem.mass_to_flux: null for no field")
        if prob.medium is not None:
            self._medium_in_equilibrium()
        if prob.temperature is not None and self.eos.type != "adiabatic":
            raise ValueError(f"problem.temperature is only used when eos.type is adiabatic (the "
                             f"{self.eos.type} EOS sets the temperature): remove it")
        if not self.sinks.enabled:
            return
        from .quantity import DENSITY as _D
        rho0 = prob.density(units)
        rho_crit = to_code(self.sinks.rho_crit, units, _D)
        if rho_crit <= rho0:
            raise ValueError(f"sinks.rho_crit ({self.sinks.rho_crit}) is below the cloud's mean "
                             f"density ({rho0 * units.udens:.3g} g/cm3): raise it")
        m = to_code(prob.mass, units, MASS) / prob.n
        h_crit = self.kernel.resolved_hfact * (m / rho_crit) ** (1.0 / 3.0)
        r_acc = to_code(self.sinks.r_acc, units, LENGTH)
        if 2.0 * h_crit >= r_acc:
            raise ValueError(
                f"sinks.r_acc ({self.sinks.r_acc}) is below the resolution: at rho_crit the "
                f"smoothing length gives 2h = {2 * h_crit * units.udist / 1.495978707e13:.3g} au, "
                "so no sink could form (2h < r_acc); raise sinks.r_acc or sinks.rho_crit, or "
                "use more particles")

    def _medium_in_equilibrium(self):
        """The cloud's medium needs a warm EOS branch (barotropic) or a hotter u (adiabatic,
        set by the problem); isothermal gas cannot be in pressure equilibrium at a density
        contrast."""
        if self.eos.type == "isothermal":
            raise ValueError("problem.medium needs eos.type barotropic or adiabatic: an "
                             "isothermal medium cannot be in pressure equilibrium with the cloud")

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

    @model_validator(mode="after")
    def _consistent(self):
        mhd = self.mhd
        if self.eos.type == "barotropic":
            self.barotropic_table()                                 # errors name the key
        if mhd.enabled and mhd.cleaning.sigma * self.time.C_cour > 1.0:
            raise ValueError(
                f"mhd.cleaning.sigma ({mhd.cleaning.sigma}) times time.C_cour ({self.time.C_cour}) "
                "exceeds 1: the explicit parabolic decay of psi would oscillate; lower sigma")
        if self.problem.type in MHD_PROBLEMS and not mhd.enabled:
            raise ValueError(f"problem {self.problem.type!r} is magnetised: set mhd.enabled: true")
        if self.problem.type in GRAVITY_PROBLEMS and not self.gravity.enabled:
            raise ValueError(f"problem {self.problem.type!r} is self-gravitating: set "
                             "gravity.enabled: true")
        if self.problem.type == "cloud":
            self._check_cloud()
        if self.sinks.enabled and not self.gravity.enabled:
            raise ValueError("sinks.enabled needs gravity.enabled: true (sinks are gravitating "
                             "point masses)")
        if self.gravity.enabled and self.problem.type in PERIODIC_PROBLEMS:
            raise ValueError(f"gravity.enabled: problem {self.problem.type!r} is a periodic box, "
                             "and self-gravity has open boundaries only (no periodic gravity yet)")
        if getattr(self.problem, "field", None) is not None and not mhd.enabled:
            raise ValueError("problem.field is set but mhd.enabled is false: set "
                             "mhd.enabled: true or remove problem.field")
        if self.problem.type in RADIATION_PROBLEMS:
            if not self.radiation.enabled:
                raise ValueError(f"problem {self.problem.type!r} is a radiation test: set "
                                 "radiation.enabled: true")
            if self.radiation.initial.temperature is not None:
                raise ValueError(f"radiation.initial.temperature is set, but problem "
                                 f"{self.problem.type!r} sets E itself: remove "
                                 "radiation.initial.temperature")
            if self.radiation.opacity.type != "constant":
                raise ValueError(f"problem {self.problem.type!r} compares with a solution for "
                                 "a constant opacity: set radiation.opacity.type: constant "
                                 "(with its kappa)")
        from ..radiation.config import check_run
        check_run(self)
        return self


# Non-problem overrides of a good default run, per problem.
PROBLEM_DEFAULTS = {
    "sod": {"eos": {"gamma": 1.4}, "time": {"t_end": 0.2, "dt_output": 0.05}},
    "brio_wu": {"eos": {"gamma": 2.0}, "time": {"t_end": 0.1, "dt_output": 0.05},
                "mhd": {"enabled": True}},
    "ryu_jones_2a": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 0.2, "dt_output": 0.1},
                     "mhd": {"enabled": True}},
    "mhd_mach25": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 0.03, "dt_output": 0.01},
                   "mhd": {"enabled": True}},
    "alfven_wave": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 5.0, "dt_output": 0.5},
                    "mhd": {"enabled": True}},
    "orszag_tang": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 1.0, "dt_output": 0.1},
                    "mhd": {"enabled": True}},
    "current_loop": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 2.0, "dt_output": 0.1},
                     "mhd": {"enabled": True}},
    "divb_blob": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 0.5, "dt_output": 0.05},
                  "mhd": {"enabled": True}},
    # alpha starts at the switch's floor (as Phantom's does): at alpha = 1 the switch's decay,
    # h/(0.1 c_s), outlasts the cold collapse and costs 6 % of its kinetic peak (docs/evrard.md)
    "evrard": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 3.0, "dt_output": 0.1},
               "gravity": {"enabled": True}, "conductivity": {"signal": "velocity"},
               "viscosity": {"alpha": 0.0}},
    "cloud": {"units": {"length": "1 pc", "mass": "1 Msun"},
              "eos": {"type": "barotropic", "preset": "phantom_ieos8"},
              "gravity": {"enabled": True}, "conductivity": {"signal": "velocity"},
              "sinks": {"enabled": True, "rho_crit": "1e-13 g/cm3", "r_acc": "60 au"},
              "mhd": {"enabled": True},
              "problem": {"turbulence": {"virial_ratio": 1.0}, "mass_to_flux": 5.0,
                          "medium": {}},
              "time": {"t_end": "0.12 Myr", "dt_output": "0.01 Myr", "dt_max": "0.001 Myr",
                       "individual": True}},
    "sedov": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 0.1, "dt_output": 0.02}},
    "kelvin_helmholtz": {"eos": {"gamma": GAMMA_DEFAULT}, "time": {"t_end": 1.5, "dt_output": 0.1}},
    "uniform_box": {"eos": {"type": "isothermal", "cs": 1.0}, "time": {"t_end": 0.1}},
    "rad_equilibration": {"eos": {"gamma": GAMMA_DEFAULT},
                          "radiation": {"enabled": True, "mu": 0.6,
                                        "opacity": {"type": "constant", "kappa": "0.4 cm2/g"}},
                          "time": {"t_end": "1e-6 s", "dt_output": "1e-7 s",
                                   "dt_min_fraction": 1e-13},
                          "output": {"time_unit": "s"}},
    # t_end doubles the pulse's variance: sigma0^2 / (2 D), D = c / (3 kappa rho); 32 steps
    "rad_diffusion": {"eos": {"gamma": GAMMA_DEFAULT},
                      "radiation": {"enabled": True, "mu": 0.6,
                                    "opacity": {"type": "constant", "kappa": "0.4 cm2/g"}},
                      "time": {"t_end": "1.25087e10 s", "dt_output": "3.127175e9 s",
                               "dt_max": "3.90896875e8 s"},
                      "output": {"time_unit": "yr"}},
}


# Named set-ups: a problem's default run with some values replaced (as Phantom's setups).
SETUPS = {
    # Boss & Bodenheimer (1979): 1 Msun, R = 3.2e16 cm, 10 K, Omega = 1.6e-12 rad/s
    # (beta = 0.21, alpha = 0.26), rho = rho_0 [1 + 0.5 cos 2 phi]; collapses into a bar whose
    # ends fragment into a binary near 1.27 t_ff = 0.022 Myr (cf. Bate & Burkert 1997).
    "boss_bodenheimer": ("cloud", {
        "problem": {"mass": "1 Msun", "radius": "3.2e16 cm", "n": 5000, "turbulence": None,
                    "mass_to_flux": None, "medium": None,
                    "rotation": {"angular_velocity": "1.6e-12 rad/s"},
                    "perturbation": {"m": 2, "amplitude": 0.5}},
        "mhd": {"enabled": False},
        "sinks": {"r_acc": "30 au"},
        "time": {"t_end": "0.025 Myr", "dt_output": "0.0025 Myr", "dt_max": "0.00025 Myr",
                 "individual": True}}),
    # Turner & Stone (2001) section 4.1, the gas heated by the radiation (1e2 erg/cm3)
    "rad_equilibration_heating": ("rad_equilibration", {"problem": {"e_gas": "1e2 erg/cm3"}}),
}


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
