"""The radiation constant and the speed of light in code units, E in code energy per code
volume.  (The gas of the two-temperature equations, u = c_v T, is the run's EOS,
:class:`starsph.eos.ideal_gas.IdealGas`.)"""
from __future__ import annotations

from .. import constants


def radiation_constants(units) -> tuple[float, float]:
    """(a, c) in code units: a in code energy density per K^4, c in code velocity."""
    energy_density = units.umass / (units.udist * units.utime ** 2)     # erg cm^-3
    return float(constants.a_rad / energy_density), float(constants.c / units.uvel)
