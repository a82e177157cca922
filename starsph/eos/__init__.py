"""Equations of state, chosen by name (``eos.type`` in the YAML), all behind one interface
(:class:`~.base.EquationOfState`: P, c_s, T, the internal and the work energy; for the ideal
gas also c_v and u(T)).

* ``isothermal``: P = c_s^2 rho (c_s fixed; ``polyk`` = c_s^2 as in Phantom's ieos = 1;
  :mod:`.isothermal`)
* ``adiabatic``:  P = (gamma - 1) rho u = rho k_B T/(mu m_H), c_s = sqrt(gamma P / rho)
  (Phantom's ieos = 2; :mod:`.ideal_gas`)
* ``barotropic``: P(rho) in pieces, c_s^2 = dP/drho (:mod:`.barotropic`; ieos = 8)

:func:`equation_of_state` builds the one of a run from its code-unit parameters
(:attr:`starsph.physics.Physics.eos`).  The classes are imported on first use (PEP 562), so
that the config sections can read the constants here without loading Numba.
"""
from ..lazy import lazy_exports

ISOTHERMAL, ADIABATIC, BAROTROPIC = 1, 2, 8          # Phantom's ieos numbers
EOS_IDS = {"isothermal": ISOTHERMAL, "adiabatic": ADIABATIC, "barotropic": BAROTROPIC}
#: Mean molecular weight when eos.mu is not given and no barotropic preset sets one
#: (Phantom's gmw, src/main/eos.f90)
DEFAULT_MU = 2.381


def equation_of_state(ieos: int, *, gamma: float, polyk: float, mu: float, uergg: float,
                      barotropic=None):
    """The EOS of Phantom number ``ieos`` in code units: ``polyk`` = c_s^2 (isothermal),
    ``gamma`` (adiabatic), ``barotropic`` = (rho_breaks, gammas, Ks, form) of a
    :class:`~.barotropic.BarotropicTable`; ``uergg`` is the code specific energy in erg/g."""
    if ieos == ISOTHERMAL:
        from .isothermal import Isothermal
        return Isothermal(polyk, mu, uergg)
    if ieos == ADIABATIC:
        from .ideal_gas import IdealGas
        return IdealGas(gamma, mu, uergg)
    if ieos == BAROTROPIC:
        from .barotropic import Barotropic
        return Barotropic(*barotropic, mu=mu, uergg=uergg)
    raise ValueError(f"ieos = {ieos!r} is not an EOS of starsph; choose one of "
                     f"{sorted(EOS_IDS)} (eos.type)")


_EXPORTS = {"EquationOfState": "base", "Isothermal": "isothermal", "IdealGas": "ideal_gas",
            "Barotropic": "barotropic"}
__getattr__, __dir__, _lazy = lazy_exports(__name__, _EXPORTS)
__all__ = [*_lazy, "equation_of_state", "EOS_IDS", "ISOTHERMAL", "ADIABATIC", "BAROTROPIC",
           "DEFAULT_MU"]
