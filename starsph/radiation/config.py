"""The ``radiation:`` section of the run configuration and what it builds in code units.

:class:`RadiationConfig` is a section model like those of :mod:`starsph.config.schema` (same
base, quantity types and messages that name the dotted key).  :func:`build_radiation` turns a
validated section into the objects of the implicit FLD stage: the opacity, the Krylov settings
(and the fallback method), the Picard settings, the ideal gas, a and c, the boundary and the
initial radiation field, all in code units.  :func:`check_run` holds the checks that need
other sections (the EOS, the problem).

Conventions: opacities are per unit mass; a plain number in a quantity field is in code units
(as everywhere in the config), a string carries its units ('0.1 cm2/g').  The power law is
kappa = kappa0 (rho/rho_ref)^a (T/T_ref)^b; with the defaults rho_ref = 1 g/cm3 and T_ref = 1 K,
kappa0 is the cgs coefficient of the tabulated form kappa0 rho^a T^b (Bell & Lin 1994, table 3).
"""
from __future__ import annotations

import difflib
import re
from dataclasses import dataclass
from typing import Literal, Optional, Union

import numpy as np
from pydantic import Field, PrivateAttr, field_validator, model_validator

from ..config.quantity import DENSITY, LENGTH, TEMPERATURE, QuantityType, to_code
from ..config.base import Density, PositiveLength, PositiveTemperature, _changed_keys, _Model
from .constants import radiation_constants
from .opacity import BellLinOpacity, PowerLawOpacity, TableOpacity
from .solver import KSP_TYPES, PC_TYPES, KrylovSettings

OPACITY = (2, -1, 0)                         # cm^2 g^-1
_OPTION_NAME = re.compile(r"[a-z][a-z0-9_]*")
PositiveOpacity = QuantityType(OPACITY, positive=True)


def _petsc_names(kind) -> tuple[str, ...]:
    """Every type name petsc4py knows for ``PETSc.KSP.Type`` or ``PETSc.PC.Type``."""
    return tuple(sorted({getattr(kind, k) for k in dir(kind) if k.isupper()}))


def _solver_name(value, key: str, offered, kind: str) -> str:
    """Check a KSP or PC type name against those the solve offers and petsc4py's list."""
    from petsc4py import PETSc

    if not isinstance(value, str):
        raise ValueError(f"{key} must be a string, one of {', '.join(offered)}")
    name = value.strip().lower()                 # PETSc's names are lower case
    if name in offered:
        return name
    petsc = _petsc_names(PETSc.KSP.Type if kind == "KSP" else PETSc.PC.Type)
    if name in petsc:
        raise ValueError(f"{key} {value!r} is a PETSc {kind} type that the radiation solve does "
                         f"not offer: use one of {', '.join(offered)}")
    close = difflib.get_close_matches(name, offered, n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    raise ValueError(f"{key} {value!r} is not a PETSc {kind} type (petsc4py {kind}.Type): use "
                     f"one of {', '.join(offered)}{hint}")


# ----------------------------------------------------------------------------- opacities
class ConstantOpacityConfig(_Model):
    """kappa_P = kappa_R = kappa everywhere."""

    type: Literal["constant"] = Field("constant", description=(
        "Opacity law: constant, power_law, bell_lin or table (each takes its own keys)"))
    kappa: PositiveOpacity = Field(description=(
        "Planck and Rosseland mean opacity per unit mass, e.g. '0.1 cm2/g'"))


class PowerLawOpacityConfig(_Model):
    """kappa_P = kappa_R = kappa0 (rho/rho_ref)^a (T/T_ref)^b."""

    type: Literal["power_law"] = Field("power_law", description=(
        "Opacity law: constant, power_law, bell_lin or table (each takes its own keys)"))
    kappa0: PositiveOpacity = Field(description=(
        "Opacity at rho_ref and T_ref: kappa = kappa0 (rho/rho_ref)^a (T/T_ref)^b; with the "
        "default references (1 g/cm3, 1 K) this is the cgs coefficient of kappa0 rho^a T^b"))
    a: float = Field(0.0, description="Density exponent a")
    b: float = Field(0.0, description="Temperature exponent b")
    rho_ref: Density = Field("1 g/cm3", description="Reference density of kappa0")
    T_ref: PositiveTemperature = Field("1 K", description="Reference temperature of kappa0")


class BellLinOpacityConfig(_Model):
    """Bell & Lin (1994, ApJ 427, 987, table 3) piecewise power laws, Rosseland = Planck."""

    type: Literal["bell_lin"] = Field("bell_lin", description=(
        "Opacity law: constant, power_law, bell_lin (Bell & Lin 1994 piecewise power laws, "
        "ice grains to electron scattering) or table (each takes its own keys)"))


class TableOpacityConfig(_Model):
    """Planck and Rosseland means read from a file (:class:`~.opacity.TableOpacity`)."""

    type: Literal["table"] = Field("table", description=(
        "Opacity law: constant, power_law, bell_lin or table (each takes its own keys)"))
    file: str = Field(description=(
        "ECSV table with columns rho, T, kappa_P, kappa_R carrying units, one row per grid "
        "point, density-major with the temperatures increasing within each density "
        "(tests/data/opacity_table_example.ecsv); a relative path is from the directory the "
        "run starts in"))
    format: Literal["ecsv"] = Field("ecsv", description="File format (astropy ECSV)")
    outside: Literal["error", "clamp"] = Field("error", description=(
        "Beyond the table's rho or T: error stops the run naming the point, clamp uses the "
        "value at the nearest edge (no extrapolation)"))
    _table: Optional[TableOpacity] = PrivateAttr(None)

    @model_validator(mode="after")
    def _read(self):
        self._table = TableOpacity.from_file(self.file, self.format, outside=self.outside)
        return self

    @property
    def table(self) -> TableOpacity:
        """The table as read (cgs)."""
        return self._table


OpacityConfig = Union[ConstantOpacityConfig, PowerLawOpacityConfig, BellLinOpacityConfig,
                      TableOpacityConfig]
OPACITY_TYPES = ("constant", "power_law", "bell_lin", "table")


# ----------------------------------------------------------------------------- the solve
def _option_text(value) -> str:
    """A PETSc option value as the options database reads it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


class SolverConfig(_Model):
    """PETSc KSP settings of the implicit solve (``starsph.radiation.solver``)."""

    ksp_type: str = Field("cg", description=(
        f"Krylov method (PETSc KSP type): one of {', '.join(KSP_TYPES)}; cg needs the "
        "symmetric positive-definite matrix that diffusion and exchange give"))
    pc_type: str = Field("icc", description=(
        f"Preconditioner (PETSc PC type): one of {', '.join(PC_TYPES)}; icc (incomplete "
        "Cholesky, ICC(0)) by default: at 8000 to 10^5 cloud particles its update was faster "
        "than jacobi's in every measurement, and as fast as gamg's within the scatter of the "
        "measurements, with 41 CG iterations per solve at 10^5 against jacobi's 136 "
        "(gamg: 8 to 10 at every N, but its set-up costs as much as the iterations it saves; "
        "docs/radiation.md, 'Cost of the implicit update')"))
    rtol: float = Field(1e-8, gt=0, lt=1, description=(
        "Relative tolerance on the residual of the Picard correction that ends the iteration "
        "(the others: radiation.nonlinear.forcing), so on the change of E, not on E; the "
        "system is scaled by E, so that its norm is of each particle's relative change (the "
        "last change is about the Picard tolerance, so 1e-8 of it is ~1e-14 of E)"))
    atol: float = Field(1e-50, ge=0, description=(
        "Absolute tolerance on that residual's norm (code units of volume x energy density)"))
    max_it: int = Field(500, gt=0, description="Iteration limit of one Krylov solve")
    reuse_preconditioner: bool = Field(True, description=(
        "Keep the preconditioner set up for an update's first Picard correction for the later "
        "loosely solved ones (radiation.nonlinear.forcing; their matrices differ only by the "
        "lagged limiter, opacities and linearisation), and set up a fresh one for the last, "
        "fully solved correction, where a stale one costs most; saves most of the set-ups; CG "
        "still converges to the solution of each iteration's matrix, and a solve that fails "
        "with the kept preconditioner is redone with a fresh one"))
    petsc_options: dict[str, Union[str, float, int, bool]] = Field(
        default_factory=dict, description=(
            "Further PETSc options of the solve, names without the leading '-' (PETSc's manual "
            "pages list them; an option of another preconditioner is unused), e.g. for gamg "
            "with reuse_preconditioner: {pc_gamg_threshold: 0.02, mg_levels_ksp_type: "
            "richardson, mg_levels_pc_type: sor} (the threshold drops weak couplings from the "
            "aggregation graph, about halving the set-up; symmetric SOR smoothing reads the "
            "current matrix, so a reused preconditioner stays positive definite, where the "
            "default Chebyshev smoother keeps the eigenvalue bound of the matrix it was set up "
            "on)"))
    fallback_ksp_type: Optional[str] = Field("gmres", description=(
        "Krylov method tried once more, same preconditioner, when the first does not converge "
        "(GMRES does not need the definiteness that grad v : P can break); null = no retry"))

    @field_validator("ksp_type")
    @classmethod
    def _ksp(cls, value):
        return _solver_name(value, "radiation.solver.ksp_type", KSP_TYPES, "KSP")

    @field_validator("fallback_ksp_type")
    @classmethod
    def _fallback(cls, value):
        if value is None:
            return None
        return _solver_name(value, "radiation.solver.fallback_ksp_type", KSP_TYPES, "KSP")

    @field_validator("pc_type")
    @classmethod
    def _pc(cls, value):
        return _solver_name(value, "radiation.solver.pc_type", PC_TYPES, "PC")

    @field_validator("petsc_options")
    @classmethod
    def _options(cls, value):
        for name in value:
            if not _OPTION_NAME.fullmatch(name):
                raise ValueError(f"radiation.solver.petsc_options: {name!r} is not a PETSc "
                                 "option name (lower case, digits and _, without the leading "
                                 "'-'), e.g. pc_gamg_threshold")
        return value

    def petsc_option_pairs(self) -> tuple:
        """``petsc_options`` as sorted (name, value string) pairs (KrylovSettings.options)."""
        return tuple(sorted((k, _option_text(v)) for k, v in self.petsc_options.items()))


class NonlinearConfig(_Model):
    """The Picard iteration over the linearised a T^4, the limiter and the opacities."""

    rtol: float = Field(1e-8, gt=0, lt=1, description=(
        "Stop when the estimated error of E and u (relative, every particle) is below this: the "
        "last Picard change times min(1, r/(1 - r)), r = max(0.3 r, ratio of the last two "
        "changes) from r = 1"))
    max_iterations: int = Field(50, gt=0, description=(
        "Picard iterations before the step is refused (RadiationSolveError)"))
    forcing: float = Field(1e-2, ge=0, lt=1, description=(
        "Krylov relative tolerance of the Picard corrections the stop test is not expected to "
        "accept (inexact Picard, as the forcing term of inexact Newton methods: Dembo, "
        "Eisenstat & Steihaug 1982): a correction needs no more accuracy than the iteration's "
        "own contraction (0.02 to 0.06 per iteration in the cloud); the correction that ends "
        "the iteration is always solved to radiation.solver.rtol, so the result and the energy "
        "conservation are those of solving every correction to it; 0 solves every correction "
        "to rtol"))


class BoundaryConfig(_Model):
    """Particles whose radiation energy is held at a T_ambient^4."""

    type: Literal["none", "medium", "radius"] = Field("none", description=(
        "Which particles are held at the ambient radiation temperature (fixed rows of the "
        "implicit solve; cf. Bate 2009, MNRAS 392, 1363, for clouds): none (the edge of the "
        "gas is insulating: no particle, no flux; right for periodic boxes), medium (the "
        "particles of problem.medium, whose warm gas keeps its energy for pressure "
        "balance), radius (every particle farther than radius from the "
        "origin, a cloud's centre)"))
    radius: Optional[PositiveLength] = Field(None, description=(
        "Boundary radius, for type radius only (e.g. '0.05 pc')"))
    temperature: PositiveTemperature = Field("10 K", description=(
        "Ambient radiation temperature of the boundary particles"))

    @model_validator(mode="after")
    def _radius(self):
        if self.type == "radius" and self.radius is None:
            raise ValueError("radiation.boundary.radius is required when radiation.boundary.type "
                             "is radius (e.g. radius: 0.05 pc)")
        if self.type != "radius" and self.radius is not None:
            raise ValueError(f"radiation.boundary.radius is only used when radiation.boundary."
                             f"type is radius (it is {self.type}): remove it")
        return self


class ExplicitConfig(_Model):
    safety: float = Field(0.5, gt=0, le=1, description=(
        "Substep of radiation.mode explicit as a fraction of forward Euler's stability limit "
        "2/s (s: Gershgorin's bound on the diffusion and exchange rates); <= 0.5 keeps E and "
        "u positive"))
    max_substeps: int = Field(100000, ge=1, description=(
        "Most substeps one explicit update may take before the run stops (the substep is "
        "the diffusion time of a smoothing length, kappa rho h^2 / c)"))


class InitialConfig(_Model):
    temperature: Optional[PositiveTemperature] = Field(None, description=(
        "Initial radiation temperature, E = a T^4; null = each particle's gas temperature "
        "(gas and radiation start in equilibrium)"))


# ----------------------------------------------------------------------------- the section
_BUILDING = object()
_default_dump = None


def _defaults() -> dict | object:
    """The JSON dump of the default section (built once; ``_BUILDING`` while it is built)."""
    global _default_dump
    if _default_dump is None:
        _default_dump = _BUILDING
        _default_dump = RadiationConfig().model_dump(mode="json")
    return _default_dump


class RadiationConfig(_Model):
    """Two-temperature flux-limited diffusion (``starsph.radiation``)."""

    enabled: bool = Field(False, description=(
        "Radiation: implicit two-temperature flux-limited diffusion with gas-radiation "
        "exchange (Whitehouse & Bate 2004; Whitehouse, Bate & Monaghan 2005); needs eos.type "
        "adiabatic, whose gamma is the ideal gas's"))
    mode: Literal["implicit", "explicit"] = Field("implicit", description=(
        "implicit: backward Euler over each step with a PETSc Krylov solve; explicit: forward "
        "Euler substeps at the diffusion time of a smoothing length, for comparison runs on "
        "test problems (radiation.explicit)"))
    explicit: ExplicitConfig = Field(default_factory=ExplicitConfig, description=(
        "Substeps of radiation.mode explicit"))
    opacity: OpacityConfig = Field(default_factory=BellLinOpacityConfig, discriminator="type",
                                   description="Planck and Rosseland mean opacities")
    solver: SolverConfig = Field(default_factory=SolverConfig, description=(
        "PETSc Krylov solve of each Picard iteration"))
    nonlinear: NonlinearConfig = Field(default_factory=NonlinearConfig, description=(
        "Picard iteration of the implicit step"))
    boundary: BoundaryConfig = Field(default_factory=BoundaryConfig, description=(
        "Boundary particles held at an ambient radiation temperature"))
    radiation_force: bool = Field(False, description=(
        "The radiation pressure lambda E: its force on the gas (-grad(E/3)/rho in optically "
        "thick gas, vanishing with the opacity in thin gas) and its work on the radiation "
        "(E ~ rho^(4/3) under compression), a conjugate pair; false: xi = E/rho moves with "
        "the gas unchanged (E ~ rho), right for static gas"))
    initial: InitialConfig = Field(default_factory=InitialConfig, description=(
        "Initial radiation field"))
    dt_exchange: Optional[float] = Field(0.01, gt=0, le=1, description=(
        "Timestep limit for accuracy (backward Euler is stable at any step): each particle's "
        "step is at most this fraction of u / |du/dt|, with du/dt = c kappa_P (E - a T^4) the "
        "exchange rate at the step's start; null = no limit"))

    @field_validator("radiation_force", mode="before")
    @classmethod
    def _force(cls, value):
        if not isinstance(value, bool):
            raise ValueError(f"must be true (the radiation pressure lambda E: its force on the "
                             f"gas and its work on the radiation) or false (neither), got "
                             f"{value!r}")
        return value

    @model_validator(mode="before")
    @classmethod
    def _opacity_type(cls, data):
        opacity = data.get("opacity") if isinstance(data, dict) else None
        if isinstance(opacity, dict):
            tag = opacity.get("type")
            if tag is None:
                raise ValueError("radiation.opacity.type is missing: give one of "
                                 f"{', '.join(OPACITY_TYPES)}")
            if tag not in OPACITY_TYPES:
                raise ValueError(f"radiation.opacity.type {tag!r} is not one of "
                                 f"{', '.join(OPACITY_TYPES)}")
        return data

    @model_validator(mode="after")
    def _check(self):
        if self.mode == "implicit" and self.explicit != ExplicitConfig():
            raise ValueError("radiation.explicit is used only with radiation.mode explicit: "
                             "set the mode or remove radiation.explicit")
        if self.enabled:
            return self
        default = _defaults()
        if default is _BUILDING:
            return self
        changed = [k for k in _changed_keys(self.model_dump(mode="json"), default, "radiation")
                   if k != "radiation.enabled"]
        if changed:
            raise ValueError(f"{changed[0]} differs from its default but radiation.enabled is "
                             "false: set radiation.enabled: true or remove the radiation options")
        return self


# ----------------------------------------------------------------------------- code units
@dataclass(frozen=True)
class NonlinearSettings:
    """Picard iteration: estimated relative error ``rtol``, at most ``max_iterations``, the
    Krylov tolerance ``forcing`` of the corrections before the last."""
    rtol: float = 1e-8
    max_iterations: int = 50
    forcing: float = 0.0


@dataclass(frozen=True)
class BoundarySettings:
    """``type`` none | medium | radius; ``radius`` in code length; ``temperature`` in K."""
    type: str = "none"
    radius: Optional[float] = None
    temperature: float = 10.0


@dataclass(frozen=True)
class RadiationSetup:
    """A radiation section in code units (:func:`build_radiation`)."""
    mode: str
    opacity: object
    solver: KrylovSettings
    fallback_solver: Optional[KrylovSettings]
    nonlinear: NonlinearSettings
    gas: "IdealGas"                           # starsph.eos.ideal_gas
    a_rad: float
    c_light: float
    boundary: BoundarySettings
    radiation_force: bool
    initial_temperature: Optional[float]      # K; None = the gas temperature
    dt_exchange: Optional[float] = None       # step <= dt_exchange u/|du/dt|; None = no limit
    explicit_safety: float = 0.5              # radiation.explicit (mode explicit only)
    explicit_max_substeps: int = 100_000

    def update(self, kernel_info, solver: Optional[KrylovSettings] = None):
        """The update of ``mode``: :meth:`implicit_fld`, or the explicit substeps of
        :class:`~.explicit.ExplicitFLD`."""
        if self.mode == "explicit":
            from .explicit import ExplicitFLD
            return ExplicitFLD(self.opacity, self.gas.c_v, self.a_rad, self.c_light,
                               kernel_info, self.explicit_safety, self.explicit_max_substeps)
        return self.implicit_fld(kernel_info, solver)

    def implicit_fld(self, kernel_info, solver: Optional[KrylovSettings] = None):
        """The :class:`~.implicit.ImplicitFLD` update with these settings (``solver``
        replaces the Krylov settings, e.g. by :attr:`fallback_solver`)."""
        from .implicit import ImplicitFLD
        return ImplicitFLD(self.opacity, self.gas.c_v, self.a_rad, self.c_light, kernel_info,
                           solver=self.solver if solver is None else solver,
                           tol=self.nonlinear.rtol, max_iterations=self.nonlinear.max_iterations,
                           forcing=self.nonlinear.forcing)

    def initial_xi(self, rho, u):
        """xi = E/rho = a T^4/rho at the start, T = initial.temperature or the gas's T(u)."""
        rho = np.asarray(rho, np.float64)
        T = (self.gas.temperature_of_u(u) if self.initial_temperature is None
             else np.full(rho.shape, self.initial_temperature))
        return self.a_rad * T ** 4 / rho

    @property
    def boundary_energy_density(self) -> float:
        """a T_ambient^4 in code units: E held on the boundary particles."""
        return self.a_rad * self.boundary.temperature ** 4


def _kelvin(value) -> float:
    return float(to_code(value, None, TEMPERATURE))


def opacity_in_units(cfg: OpacityConfig, units):
    """The opacity object of an opacity section: kappa in code units of rho in code units
    and T in K."""
    per_cgs = float(units.umass / units.udist ** 2)             # code opacity per cm^2 g^-1
    if isinstance(cfg, ConstantOpacityConfig):
        return PowerLawOpacity(to_code(cfg.kappa, units, OPACITY))
    if isinstance(cfg, PowerLawOpacityConfig):
        kappa0 = to_code(cfg.kappa0, units, OPACITY)
        rho_ref = to_code(cfg.rho_ref, units, DENSITY)
        scale = kappa0 * rho_ref ** (-cfg.a) * _kelvin(cfg.T_ref) ** (-cfg.b)
        return PowerLawOpacity(float(scale), cfg.a, cfg.b)
    if isinstance(cfg, BellLinOpacityConfig):
        return BellLinOpacity(rho_cgs=float(units.udens), scale=float(per_cgs))
    if isinstance(cfg, TableOpacityConfig):
        return cfg.table.in_units(rho_cgs=units.udens, scale=per_cgs)
    raise TypeError(f"not an opacity section: {cfg!r}")


def _check_eos(eos) -> None:
    if eos.type != "adiabatic":
        raise ValueError(f"radiation.enabled needs eos.type adiabatic (the gas exchanges energy "
                         f"with the radiation as u = c_v T), not {eos.type}")


def migrate_run(data: dict) -> None:
    """A raw run config of an older version in today's keys: its ideal gas had its own
    ``radiation.mu`` (written at its default 2.381 into every stored config, radiation or
    not), which is now ``eos.mu``, the mean molecular weight of every EOS."""
    rad = data.get("radiation")
    if not isinstance(rad, dict) or "mu" not in rad:
        return
    mu = rad.pop("mu")
    if not rad.get("enabled", False):
        return                                  # it was read only by the radiation
    eos = data.setdefault("eos", {})
    if isinstance(eos, dict) and eos.get("mu") is None:
        eos["mu"] = mu
    elif isinstance(eos, dict) and eos["mu"] != mu:
        raise ValueError(f"radiation.mu ({mu}) and eos.mu ({eos['mu']}) disagree: the mean "
                         "molecular weight is eos.mu alone now; remove radiation.mu")


def check_run(run) -> None:
    """Checks of a run's radiation section against its other sections (``run`` is a
    RunConfig with a ``radiation`` section); raises ValueError naming the keys."""
    rad = getattr(run, "radiation", None)
    if rad is None or not rad.enabled:
        return
    _check_eos(run.eos)
    if rad.boundary.type == "medium" and getattr(run.problem, "medium", None) is None:
        raise ValueError("radiation.boundary.type medium needs a problem with a medium "
                         "(problem.medium): use radius or none")


def build_radiation(section: RadiationConfig, units, eos) -> RadiationSetup:
    """Everything the radiation stage needs, in code units ``units`` (CodeUnits), from a
    validated ``radiation`` section and the run's ``eos`` section (EosConfig, whose gamma the
    ideal gas uses; it must be adiabatic)."""
    from ..eos.ideal_gas import IdealGas
    _check_eos(eos)
    s = section.solver
    extra = (s.petsc_option_pairs(), s.reuse_preconditioner)
    solver = KrylovSettings(s.ksp_type, s.pc_type, s.rtol, s.atol, s.max_it, *extra)
    fallback = (None if s.fallback_ksp_type is None or s.fallback_ksp_type == s.ksp_type
                else KrylovSettings(s.fallback_ksp_type, s.pc_type, s.rtol, s.atol, s.max_it,
                                    *extra))
    a_rad, c_light = radiation_constants(units)
    b = section.boundary
    boundary = BoundarySettings(b.type, to_code(b.radius, units, LENGTH), _kelvin(b.temperature))
    initial = section.initial.temperature
    return RadiationSetup(
        mode=section.mode, opacity=opacity_in_units(section.opacity, units), solver=solver,
        fallback_solver=fallback,
        nonlinear=NonlinearSettings(section.nonlinear.rtol, section.nonlinear.max_iterations,
                                    section.nonlinear.forcing),
        gas=IdealGas.in_units(eos.gamma, eos.resolved_mu, units), a_rad=a_rad, c_light=c_light,
        boundary=boundary, radiation_force=section.radiation_force,
        initial_temperature=None if initial is None else _kelvin(initial),
        dt_exchange=section.dt_exchange, explicit_safety=section.explicit.safety,
        explicit_max_substeps=section.explicit.max_substeps)
