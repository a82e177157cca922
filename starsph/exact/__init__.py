"""Exact reference solutions for code verification.

riemann   exact ideal-gas Riemann solver (Toro 2009, ch. 4): ``star_state``, ``sample``
sedov     Sedov-Taylor point-explosion similarity solution: ``sedov_xi0``, ``shock_radius``,
          ``profile``

The package re-exports the Riemann solver's ``star_state`` and ``sample``.
"""
from .riemann import sample, star_state

__all__ = ["star_state", "sample"]
