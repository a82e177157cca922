"""The isothermal EOS, P = c_s^2 rho with c_s fixed (Phantom's ieos = 1, polyk = c_s^2)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .base import EquationOfState


@njit(parallel=True, cache=True)
def isothermal_pass(polyk, rho, pressure, cs):
    """P = polyk rho and c_s = sqrt(polyk) for every particle."""
    c = np.sqrt(polyk)
    for i in prange(rho.shape[0]):
        pressure[i] = polyk * rho[i]
        cs[i] = c


def isothermal_work_energy(rho, cs2):
    """u(rho) = int P/rho^2 drho = c_s^2 ln rho for P = c_s^2 rho (reference density 1 code
    unit; :mod:`starsph.integrate.energy`, eq. 1)."""
    return cs2 * np.log(np.asarray(rho, dtype=np.float64))


class Isothermal(EquationOfState):
    """P = c_s^2 rho; ``polyk`` = c_s^2 in code units.  Its internal energy is the monatomic
    (3/2) P/rho, its work energy c_s^2 ln rho."""

    ieos = 1

    def __init__(self, polyk: float, mu: float, uergg: float = 1.0):
        super().__init__(mu, uergg)
        if not (math.isfinite(polyk) and polyk >= 0.0):
            raise ValueError(f"eos.cs must give c_s^2 >= 0, got polyk = {polyk!r}")
        self.polyk = float(polyk)

    def update(self, rho, u, pressure, cs) -> None:
        isothermal_pass(self.polyk, rho, pressure, cs)

    def internal_energy(self, rho, u, pressure):
        return 1.5 * np.asarray(pressure) / np.asarray(rho)

    def work_energy(self, rho, u):
        return isothermal_work_energy(rho, self.polyk)
