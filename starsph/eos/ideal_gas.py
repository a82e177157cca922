"""The ideal gas with constant adiabatic index: P = (gamma - 1) rho u, u = c_v T (Phantom's
ieos = 2).

An ideal gas of mean molecular weight mu has P = rho k_B T / (mu m_H), so that u = c_v T with
c_v = k_B / ((gamma - 1) mu m_H) per unit mass: also the gas of the two-temperature FLD
equations of :mod:`starsph.radiation` (Whitehouse & Bate 2004, MNRAS 350, 1078), which read
:attr:`IdealGas.c_v` and :meth:`IdealGas.u_of_temperature`.  Code temperature is kelvin
(starsph.config.quantity), so c_v is in code specific energy per kelvin.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .. import constants
from .base import EquationOfState


@njit(parallel=True, cache=True)
def adiabatic_pass(gamma, rho, u, pressure, cs):
    """P = (gamma - 1) rho u and c_s = sqrt(gamma P / rho) (0 where P <= 0)."""
    for i in prange(rho.shape[0]):
        p = (gamma - 1.0) * rho[i] * u[i]
        pressure[i] = p
        cs[i] = np.sqrt(gamma * p / rho[i]) if p > 0.0 else 0.0


class IdealGas(EquationOfState):
    """u = c_v T with c_v = k_B / ((gamma - 1) mu m_H); u is evolved."""

    ieos = 2
    evolves_u = True

    def __init__(self, gamma: float, mu: float, uergg: float = 1.0):
        if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma > 1.0):
            raise ValueError(f"eos.gamma must be > 1 for the ideal gas (u = c_v T), got "
                             f"{gamma!r}")
        super().__init__(mu, uergg)
        self.gamma = float(gamma)

    @classmethod
    def in_units(cls, gamma: float, mu: float, units) -> "IdealGas":
        """The gas in the code units ``units`` (:class:`starsph.units.CodeUnits`)."""
        return cls(float(gamma), float(mu), float(units.uergg))

    @property
    def c_v(self) -> float:
        """Specific heat at constant volume, code specific energy per K."""
        return constants.k_B / ((self.gamma - 1.0) * self.mu * constants.m_H) / self.uergg

    def u_of_temperature(self, T):
        """Specific internal energy (code units) at temperature T (K)."""
        return self.c_v * np.asarray(T, np.float64)

    def temperature_of_u(self, u):
        """Temperature (K) of specific internal energy u (code units)."""
        return np.asarray(u, np.float64) / self.c_v

    def update(self, rho, u, pressure, cs) -> None:
        adiabatic_pass(self.gamma, rho, u, pressure, cs)

    def temperature(self, rho, u, pressure):
        return self.temperature_of_u(u)

    def internal_energy(self, rho, u, pressure):
        return u

    def work_energy(self, rho, u):
        return u
