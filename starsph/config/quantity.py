"""Physical quantities in a config: a number (code units), a string such as ``"0.1 pc"``, or a
``{value, unit}`` mapping.

``QuantityType(dims)`` is an annotated type for pydantic (docs/design.md, Configuration). A
validated value stays a ``float`` (code units) or a scalar ``astropy.units.Quantity``. It is
serialised to JSON/YAML as the number or as a string with units. :func:`to_code` turns either
into a code-unit float. ``dims`` = (length, mass, time) exponents, or :data:`TEMPERATURE`
(kelvin).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

import astropy.units as u
from pydantic import PlainSerializer, PlainValidator, WithJsonSchema
from pydantic_core import PydanticCustomError

LENGTH = (1, 0, 0)
MASS = (0, 1, 0)
TIME = (0, 0, 1)
FREQUENCY = (0, 0, -1)
VELOCITY = (1, 0, -1)
DENSITY = (-3, 1, 0)
SPECIFIC_ENERGY = (2, 0, -2)
PRESSURE = (-1, 1, -2)
ENERGY = (2, 1, -2)
TEMPERATURE = "temperature"   # code temperature is kelvin
MAGNETIC = ("B",)             # gauss; code units with mu_0 = 1 (see units.CodeUnits.umagfd)

# dims -> (physical type name, example)
_KINDS = {
    LENGTH: ("length", "0.1 pc"),
    MASS: ("mass", "50 Msun"),
    TIME: ("time", "1 Myr"),
    FREQUENCY: ("angular velocity", "7.2e-13 rad/s"),
    VELOCITY: ("velocity", "0.2 km/s"),
    DENSITY: ("density", "1e-19 g/cm3"),
    SPECIFIC_ENERGY: ("specific energy", "1e12 erg/g"),
    PRESSURE: ("pressure", "1e-12 dyn/cm2"),
    ENERGY: ("energy", "1e51 erg"),
    TEMPERATURE: ("temperature", "10 K"),
    MAGNETIC: ("magnetic field", "10 uG"),
}


def cgs_unit(dims) -> u.UnitBase:
    """The cgs (or kelvin) unit of a quantity of dimension ``dims``."""
    if dims == TEMPERATURE:
        return u.K
    from ..units import CodeUnits
    return CodeUnits.cgs_unit(tuple(dims))


def kind_name(dims) -> str:
    """Physical type name of ``dims``, e.g. ``"length"``."""
    dims = dims if dims == TEMPERATURE else tuple(dims)
    return _KINDS[dims][0] if dims in _KINDS else str(cgs_unit(dims).physical_type)


def kind_example(dims) -> str:
    dims = dims if dims == TEMPERATURE else tuple(dims)
    return _KINDS[dims][1] if dims in _KINDS else f"1 {cgs_unit(dims).to_string()}"


def parse_quantity(value, dims, positive: bool = False):
    """Validate ``value`` as a quantity of ``dims``: return a float (code units) or a Quantity.

    Raises ``ValueError`` whose message names the expected physical type.
    """
    kind = kind_name(dims)
    expected = (f"expected a {kind}: a number in code units or a string with units "
                f"such as '{kind_example(dims)}'")
    if isinstance(value, bool):
        raise ValueError(expected)
    if isinstance(value, Mapping):
        if set(value) != {"value", "unit"}:
            raise ValueError(f"{expected}, or a mapping with exactly the keys value and unit")
        try:
            value = u.Quantity(float(value["value"]), u.Unit(str(value["unit"])))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{expected} ({_first_sentence(exc)})") from None
    elif isinstance(value, str):
        text = value.strip()
        try:
            value = float(text)               # a bare number in a string: code units
        except ValueError:
            try:
                value = u.Quantity(text)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{expected} ({_first_sentence(exc)})") from None
    if isinstance(value, u.Quantity):
        if not value.isscalar:
            raise ValueError(f"{expected}, not an array")
        if value.unit == u.dimensionless_unscaled:
            value = float(value.value)
        elif (not value.unit.is_equivalent(cgs_unit(dims))
              and value.unit.is_equivalent(cgs_unit(dims), u.dimensionless_angles())):
            value = value.to(cgs_unit(dims), u.dimensionless_angles())   # rad/s -> 1/s
            number = float(value.value)
        elif not value.unit.is_equivalent(cgs_unit(dims)):
            raise ValueError(f"{expected}, not a {value.unit.physical_type}")
        else:
            value = value.astype(float)
            number = float(value.value)
    if isinstance(value, (int, float)):
        value = number = float(value)
    elif not isinstance(value, u.Quantity):
        raise ValueError(expected)
    if not math.isfinite(number):
        raise ValueError(f"{kind} must be finite")
    if positive and not number > 0:
        raise ValueError(f"{kind} must be > 0")
    return value


def format_quantity(value):
    """JSON/YAML form: a Quantity as ``"<value> <unit>"``, anything else unchanged."""
    if isinstance(value, u.Quantity):
        return f"{float(value.value)!r} {value.unit.to_string()}"
    return value


def to_code(value, units, dims) -> float | None:
    """Code-unit float of a validated quantity (float or Quantity) in ``units`` (CodeUnits).

    ``None`` passes through (for optional fields).
    """
    if value is None:
        return None
    if dims == TEMPERATURE:
        return float(value.to_value(u.K)) if isinstance(value, u.Quantity) else float(value)
    return float(units.to_code(value, tuple(dims)))


@dataclass(frozen=True)
class QuantitySpec:
    """Marker kept in the annotation: the dims and positivity of a quantity field."""

    dims: Any
    positive: bool = False


def QuantityType(dims, *, positive: bool = False):
    """Annotated pydantic type for a quantity of dimension ``dims`` (optionally > 0)."""
    spec = QuantitySpec(dims, positive)

    def validate(value):
        try:
            return parse_quantity(value, dims, positive)
        except ValueError as exc:
            raise PydanticCustomError("quantity", str(exc).replace("{", "(").replace("}", ")"))

    schema = {"anyOf": [{"type": "number"}, {"type": "string"},
                        {"type": "object", "required": ["value", "unit"],
                         "properties": {"value": {"type": "number"}, "unit": {"type": "string"}},
                         "additionalProperties": False}],
              "x-physical-type": kind_name(dims)}
    return Annotated[Any, spec, PlainValidator(validate),
                     PlainSerializer(format_quantity, when_used="json"), WithJsonSchema(schema)]


def _first_sentence(exc) -> str:
    return str(exc).split(". ")[0].rstrip(".")
