"""The interface every equation of state offers: :class:`EquationOfState`.

Each EOS of :mod:`starsph.eos` answers the same questions, in code units, over arrays of
particles:

* :meth:`~EquationOfState.update`: pressure P and sound speed c_s from density and u (the
  jitted pass of the ``eos`` stage);
* :meth:`~EquationOfState.temperature`: T in K, T = mu m_H (P/rho) / k_B for every EOS here
  (for the ideal gas this is u/c_v);
* :meth:`~EquationOfState.internal_energy`: the specific internal energy of the current state
  (what a sink's thermal term and a clump's energy read);
* :meth:`~EquationOfState.work_energy`: the specific energy that enters the conserved total
  energy (u for an evolved energy equation, the work integral int P/rho^2 drho for gas whose
  pressure follows its density; :mod:`starsph.integrate.energy`).

The ideal gas adds what the radiation's two-temperature equations need, c_v and u(T)
(:class:`starsph.eos.ideal_gas.IdealGas`).
"""
from __future__ import annotations

import math

import numpy as np

from .. import constants


class EquationOfState:
    """Base of the equations of state; ``mu`` is the mean molecular weight and ``uergg`` the
    code specific-energy unit in erg/g (:attr:`starsph.units.CodeUnits.uergg`, 1 for cgs)."""

    #: the Phantom ``ieos`` number written to snapshot headers
    ieos: int = 0
    #: True when u is evolved by the energy equation (the force loop computes du/dt)
    evolves_u: bool = False
    #: True when the temperature is a snapshot field of every run with this EOS
    temperature_field: bool = False

    def __init__(self, mu: float, uergg: float = 1.0):
        for key, value in (("eos.mu", mu), ("uergg", uergg)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"{key} must be a positive number, got {value!r}")
        self.mu = float(mu)
        self.uergg = float(uergg)
        #: T / (P/rho): K per code specific energy
        self.temperature_factor = self.mu * constants.m_H * self.uergg / constants.k_B

    def update(self, rho, u, pressure, cs) -> None:
        """Fill ``pressure`` and ``cs`` (code units) from ``rho`` and ``u``."""
        raise NotImplementedError

    def temperature(self, rho, u, pressure):
        """T (K) = mu m_H (P/rho) / k_B, P/rho in code specific energy."""
        rho = np.asarray(rho, dtype=np.float64)
        pressure = np.asarray(pressure, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            ponrho = np.where(rho > 0, pressure / np.where(rho > 0, rho, 1.0), 0.0)
        return ponrho * self.temperature_factor

    def internal_energy(self, rho, u, pressure):
        """Specific internal energy of the current state (code units)."""
        raise NotImplementedError

    def work_energy(self, rho, u):
        """Specific energy of each particle that enters the total energy (code units)."""
        raise NotImplementedError
