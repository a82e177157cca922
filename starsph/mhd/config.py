"""The ``mhd:`` section of a run: ideal SPMHD evolving B/rho (Price 2012, JCP 231, 759), artificial
resistivity (Price et al. 2018, PASA 35, e031, s2.10), constrained hyperbolic/parabolic
divergence cleaning (Tricco, Price & Bate 2016, JCP 322, 326), the Borve et al. (2001) tensile
correction and a uniform external field.

The schema takes the section from the MHD declaration (:mod:`.declaration`); this module
imports only the config's base models, so that a configuration loads no Numba
(:mod:`.params` builds the parameters).
"""
from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field, model_validator

from ..config.base import UniformField, _changed_keys, _Model

class ResistivityConfig(_Model):
    alpha_B: float = Field(1.0, ge=0, description=(
        "Artificial resistivity coefficient, signal speed |v_ab x r_ab| (Price et al. 2018)"))


class CleaningConfig(_Model):
    enabled: bool = Field(True, description=(
        "Constrained hyperbolic/parabolic div B cleaning (Tricco, Price & Bate 2016)"))
    sigma: float = Field(1.0, ge=0, description=(
        "Parabolic decay: tau = h/(sigma c_h); sigma * time.C_cour must be <= 1"))
    overclean: float = Field(1.0, ge=1, description="Cleaning speed c_h in units of the fast speed")
    compression: float = Field(2.0, ge=0, description=(
        "Adds this times h max(0, -div v) to c_h, so that cleaning outruns compression, which "
        "amplifies div B (the infall onto sinks); 0 = the fast speed alone"))
    infall: float = Field(4.0, ge=0, le=10, description=(
        "c_h >= this times the radial infall speed onto a sink, max(0, -(v - v_sink).rhat), "
        "for gas within infall_radius accretion radii (tapered to 0 at twice that), so that "
        "the cleaning wave outruns the infall; 0 = off"))
    infall_radius: float = Field(5.0, gt=0, le=100, description=(
        "Where the infall floor applies, in accretion radii of each sink"))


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


def check_run(run) -> None:
    """The checks of ``mhd:`` against the other sections: sigma C_cour <= 1 (the explicit
    parabolic decay of psi), and ``mhd.enabled`` for a magnetised problem or a given field."""
    from ..problems import problem_specs
    mhd = run.mhd
    if mhd.enabled and mhd.cleaning.sigma * run.time.C_cour > 1.0:
        raise ValueError(
            f"mhd.cleaning.sigma ({mhd.cleaning.sigma}) times time.C_cour ({run.time.C_cour}) "
            "exceeds 1: the explicit parabolic decay of psi would oscillate; lower sigma")
    if problem_specs()[run.problem.type].mhd and not mhd.enabled:
        raise ValueError(f"problem {run.problem.type!r} is magnetised: set mhd.enabled: true")
    if getattr(run.problem, "field", None) is not None and not mhd.enabled:
        raise ValueError("problem.field is set but mhd.enabled is false: set "
                         "mhd.enabled: true or remove problem.field")
