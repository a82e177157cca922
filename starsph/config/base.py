"""The base of every configuration model, the quantity types of its fields and the uniform
magnetic field: shared by the sections (:mod:`.schema`), the problems' models
(``starsph/problems/*_config.py``) and the physics' sections (``starsph.radiation.config``).

It imports neither :mod:`.schema` nor a problem nor a physics, so that each of those can import
it first.
"""
from __future__ import annotations

import math
from typing import Optional

import astropy.units as u
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..units import CodeUnits
from .quantity import (DENSITY, FREQUENCY, LENGTH, MAGNETIC, MASS, TEMPERATURE, TIME, VELOCITY,
                       QuantityType, to_code)

PositiveLength = QuantityType(LENGTH, positive=True)
PositiveMass = QuantityType(MASS, positive=True)
PositiveTime = QuantityType(TIME, positive=True)
PositiveVelocity = QuantityType(VELOCITY, positive=True)
MagneticStrength = QuantityType(MAGNETIC)
PositiveTemperature = QuantityType(TEMPERATURE, positive=True)
PositiveFrequency = QuantityType(FREQUENCY, positive=True)
Density = QuantityType(DENSITY, positive=True)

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

