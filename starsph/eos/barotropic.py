"""Barotropic equations of state P(rho) for star formation without radiative transfer.

Three forms, chosen by ``form`` (an int in the jitted pass, a name in Python):

``piecewise`` (0)
    A piecewise polytrope, isothermal at low density: P = K_i rho^gamma_i for
    rho_i <= rho < rho_{i+1}, with K_0 = c_s0^2, gamma_0 = 1 and each K_i fixed by continuity of
    P at rho_i, K_i = K_{i-1} rho_i^(gamma_{i-1} - gamma_i).  This is the sharp form of
    Bate, Bonnell & Bromm (2003, MNRAS 339, 577, section 2): P = K rho^eta with eta = 1 below
    10^-13 g cm^-3 and eta = 7/5 above, K = c_s^2 (10 K) in the isothermal part, P continuous;
    and Phantom's ``ieos = 8`` (Price et al. 2018, PASA 35, e031; ``eos_barotropic.f90``), the
    five-piece version with breaks at 10^-14, 10^-10, 10^-3, 10^-1 g cm^-3 and exponents 1.4,
    1.1, 5/3, 1.1.
``warm`` (optional, piecewise only)
    A warm low-density medium in pressure equilibrium with the cold gas, after Phantom's
    ``rhocrit0``/``polyk2`` branch for clouds embedded in a medium (``eos_barotropic.f90``,
    ``setup_sphereinbox``): isothermal at c_w below rho_w, then P/rho falls log-linearly in
    rho from c_w^2 to c_s0^2 over one factor WARM_RAMP = 2 in density (Phantom's
    drhocrit0 = 0.5: the ramp is [rhocrit0 (1 - 0.5), rhocrit0]), i.e. a piece
    P = K rho^gamma with gamma = 1 - ln(c_w^2/c_s0^2)/ln 2 < 0, then the cold table.  dP/drho < 0
    on the ramp (a thermally unstable band that no gas stays in); its signal speed is the
    isothermal sqrt(P/rho).  A cloud at density contrast C in its medium takes
    rho_w = 2 rho_cloud/C, so the medium (rho_cloud/C) is warm and all gas above
    4 rho_cloud/C (rho_cloud/7.5 at C = 30, as in Phantom's sphere-in-box) is cold.
``smooth_sum`` (1)
    P = c_s0^2 rho [1 + (rho/rho_c)^(gamma - 1)], i.e. T = T_0 [1 + (rho/rho_c)^(gamma-1)], the
    smooth single-transition form of GANDALF's ``Barotropic`` EOS
    (``src/Thermal/BarotropicEOS.cpp``; Hubber, Rosotti & Booth 2018, MNRAS 473, 1603).  One break (rho_c) and one exponent.
``smooth_sqrt`` (2)
    P = c_s0^2 rho [1 + (rho/rho_c)^(2(gamma - 1))]^(1/2), the smooth form common in
    protostellar-collapse tests (for gamma = 5/3 the factor is [1 + (rho/rho_c)^(4/3)]^(1/2);
    no single primary source is attached to it here, and no preset uses it; docs/physics.md).
    One break and one exponent.

Sound speed.  The pass returns the barotropic sound speed c_s^2 = dP/drho, the speed of sound
waves in a fluid whose pressure follows P(rho), and the speed that belongs in the signal
velocity.  For a polytropic piece dP/drho = gamma_i P/rho, which is exactly what Phantom
returns (``spsoundi = sqrt(gammai*ponrhoi)`` in ``get_eos_barotropic``); in the isothermal
piece c_s = c_s0.  On the warm ramp (gamma < 0) dP/drho < 0, so the isothermal sound speed
sqrt(P/rho) stands in as the signal speed.  At a break P is continuous and c_s jumps by
sqrt(gamma_i/gamma_{i-1}); a density exactly on a break belongs to the piece above it (as in Phantom, ``rho < rhocrit``
selects the lower piece).  For the smooth forms c_s^2 = dP/drho analytically.

Temperature.  T = mu m_H P / (rho k_B).  Phantom's default mean molecular weight is
``gmw = 2.381`` (``eos.f90``); its Bate, Bonnell & Bromm (2003) cluster set-up
(``setup_cluster.f90``) uses mu = 2.46 to set c_s from T = 10 K, which gives
c_s = 1.83e4 cm s^-1 (BBB03 quote 1.84e4 cm s^-1).  Presets carry their own mu.

Units.  Everything the jitted pass sees is in code units (G = 1).  Densities, c_s0 and
temperatures may be given as astropy Quantities (or strings such as ``"1e-14 g/cm3"``); a
:class:`starsph.units.CodeUnits` is then required to convert them.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .. import constants
from ..units import CodeUnits
from .base import EquationOfState

PIECEWISE, SMOOTH_SUM, SMOOTH_SQRT = 0, 1, 2
#: The warm branch's ramp from c_w^2 to c_s0^2 spans this factor in density (Phantom's
#: drhocrit0 = 0.5, eos_barotropic.f90).
WARM_RAMP = 2.0
FORMS = {"piecewise": PIECEWISE, "smooth_sum": SMOOTH_SUM, "smooth_sqrt": SMOOTH_SQRT}

_DENSITY = (-3.0, 1.0, 0.0)
_VELOCITY = (1.0, 0.0, -1.0)

#: Named tables: breaks in g cm^-3, exponents above each break, T0 in K, mean molecular weight.
PRESETS = {
    "phantom_ieos8": {
        "rho_breaks_cgs": (1e-14, 1e-10, 1e-3, 1e-1),
        "gammas": (1.4, 1.1, 5.0 / 3.0, 1.1),
        "temperature": 10.0,
        "mu": 2.381,
        "form": "piecewise",
        "reference": "Phantom ieos=8, src/main/eos_barotropic.f90 defaults (rhocrit1..4, "
                     "gamma1..4); gmw = 2.381 from src/main/eos.f90; Price et al. 2018, "
                     "PASA 35, e031",
    },
    "bate_bonnell_bromm_2003": {
        "rho_breaks_cgs": (1e-13,),
        "gammas": (7.0 / 5.0,),
        "temperature": 10.0,
        "mu": 2.46,
        "form": "piecewise",
        "reference": "Bate, Bonnell & Bromm 2003, MNRAS 339, 577, section 2: P = K rho^eta, "
                     "eta = 1 (rho <= 1e-13 g/cm^3), 7/5 above, K = c_s^2 at 10 K; "
                     "mu = 2.46 as in Phantom's setup_cluster.f90 BBB03 preset",
    },
    "price_bate_2008": {
        "rho_breaks_cgs": (1e-14,),
        "gammas": (7.0 / 5.0,),
        "temperature": 10.0,
        "mu": 2.46,
        "form": "piecewise",
        "reference": "Price & Bate 2007 (MNRAS 377, 77) / 2008 (MNRAS 385, 1820): the BBB03 "
                     "two-piece form with the break lowered to 1e-14 g/cm^3 (recalled, not "
                     "checked against the paper text; Phantom's rhocrit1 = 1e-14 default "
                     "descends from it)",
    },
}


# ---------------------------------------------------------------------------------------------
# jitted kernels
# ---------------------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _barotropic_point(r, rho_breaks, gammas, Ks, form):
    """(P, c_s) at one density r > 0 (code units)."""
    if form == PIECEWISE:
        j = rho_breaks.shape[0] - 1
        while j > 0 and r < rho_breaks[j]:
            j -= 1
        g = gammas[j]
        p = Ks[j] * r ** g
        return p, np.sqrt((g if g > 0.0 else 1.0) * p / r)
    cs2 = Ks[0]
    g = gammas[1]
    x = r / rho_breaks[1]
    if form == SMOOTH_SUM:
        y = x ** (g - 1.0)
        return cs2 * r * (1.0 + y), np.sqrt(cs2 * (1.0 + g * y))
    # SMOOTH_SQRT
    y = x ** (2.0 * (g - 1.0))
    s = 1.0 + y
    return cs2 * r * np.sqrt(s), np.sqrt(cs2 * (1.0 + g * y) / np.sqrt(s))


@njit(parallel=True, cache=True)
def barotropic_pass(rho, pressure, cs, rho_breaks, gammas, Ks, form):
    """Fill ``pressure`` and ``cs`` (c_s = sqrt(dP/drho)) from ``rho``; all code units.

    ``rho_breaks[i]`` is the lower edge of piece i (``rho_breaks[0] = 0``), ``gammas[i]`` and
    ``Ks[i]`` its exponent and constant (P = K_i rho^gamma_i); ``form`` is one of
    :data:`PIECEWISE`, :data:`SMOOTH_SUM`, :data:`SMOOTH_SQRT` (the smooth forms read
    ``Ks[0] = c_s0^2``, ``rho_breaks[1] = rho_c`` and ``gammas[1] = gamma``).  Build the arrays
    with :class:`BarotropicTable` (``table.arrays()``).  Particles with rho <= 0 (accreted,
    dead) get P = 0 and the isothermal c_s0.
    """
    cs_floor = np.sqrt(Ks[0]) if gammas[0] == 1.0 else 0.0
    for i in prange(rho.shape[0]):
        r = rho[i]
        if r > 0.0:
            p, c = _barotropic_point(r, rho_breaks, gammas, Ks, form)
            pressure[i] = p
            cs[i] = c
        else:
            pressure[i] = 0.0
            cs[i] = cs_floor


# ---------------------------------------------------------------------------------------------
# Python builder
# ---------------------------------------------------------------------------------------------
def _is_quantity_like(value) -> bool:
    return hasattr(value, "unit") or isinstance(value, str)


def _to_code(value, dims, units, key):
    """A float (already code units) or a Quantity/string converted with ``units``."""
    if _is_quantity_like(value):
        if units is None:
            raise ValueError(f"barotropic EOS: {key} = {value!r} carries physical units, so a "
                             f"CodeUnits is needed to convert it; pass units=CodeUnits(...) "
                             f"or give {key} as a plain number in code units")
        try:
            return float(units.to_code(value, dims))
        except Exception as exc:  # astropy UnitConversionError, ValueError from a bad string
            example = "'1e-14 g/cm3'" if dims == _DENSITY else "'0.2 km/s'"
            raise ValueError(f"barotropic EOS: {key} = {value!r} cannot be read as a quantity "
                             f"of the right dimension ({exc}); give e.g. {example}") from None
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"barotropic EOS: {key} = {value!r} is not a number") from None
    return out


def _check_positive_finite(x, key, fix):
    if not math.isfinite(x) or x <= 0.0:
        raise ValueError(f"barotropic EOS: {key} = {x!r} must be a positive finite number; {fix}")


def isothermal_sound_speed(temperature_K: float, mu: float) -> float:
    """c_s = sqrt(k_B T / (mu m_H)) in cm s^-1 (m_H = proton mass, ``constants.m_H``)."""
    return math.sqrt(constants.k_B * temperature_K / (mu * constants.m_H))


class BarotropicTable:
    """A validated barotropic EOS in code units, ready for :func:`barotropic_pass`.

    Parameters
    ----------
    cs0 : float or Quantity
        Isothermal sound speed of the lowest-density piece (code units if a float).
    rho_breaks : sequence of float or Quantity
        Transition densities, strictly increasing (code units if floats).
    gammas : sequence of float
        Exponent of the piece above each transition (``len(gammas) == len(rho_breaks)``);
        each must be positive and finite.  The piece below ``rho_breaks[0]`` is isothermal.
    form : {"piecewise", "smooth_sum", "smooth_sqrt"}
        The smooth forms take exactly one transition.
    mu : float
        Mean molecular weight, used only for temperatures.
    units : CodeUnits, optional
        Needed for Quantity inputs and for :meth:`temperature` / cgs output.
    warm : (c_w, rho_w), optional
        The warm-medium branch (see the module docstring): its isothermal sound speed and the
        density below which gas is warm (floats in code units, or Quantities); c_w > c_s0,
        and the ramp ends at rho_cold = WARM_RAMP rho_w, below the first transition density.

    Attributes ``rho_breaks``, ``gammas``, ``Ks`` (float64 arrays with the isothermal piece
    first: ``rho_breaks[0] = 0``, ``gammas[0] = 1``, ``Ks[0] = cs0^2``) and ``form_id`` are
    what :func:`barotropic_pass` takes; ``arrays()`` returns them in that order.
    """

    def __init__(self, cs0, rho_breaks, gammas, *, form="piecewise", mu=2.381,
                 units: CodeUnits | None = None, name="custom", warm=None):
        if units is not None and not isinstance(units, CodeUnits):
            raise ValueError(f"barotropic EOS: units must be a starsph.units.CodeUnits, got "
                             f"{type(units).__name__}")
        self.units = units
        self.name = str(name)
        if form not in FORMS:
            raise ValueError(f"barotropic EOS: form = {form!r} is unknown; choose one of "
                             f"{sorted(FORMS)}")
        self.form = form
        self.form_id = FORMS[form]

        self.cs0 = _to_code(cs0, _VELOCITY, units, "cs0")
        _check_positive_finite(self.cs0, "cs0", "give the isothermal sound speed of the "
                               "coldest gas (e.g. 0.183 km/s for 10 K)")
        try:
            mu = float(mu)
        except (TypeError, ValueError):
            raise ValueError(f"barotropic EOS: mu = {mu!r} is not a number") from None
        _check_positive_finite(mu, "mu", "give the mean molecular weight (e.g. 2.38 or 2.46)")
        self.mu = mu

        if isinstance(rho_breaks, (str, bytes)) or np.ndim(rho_breaks) == 0:
            rho_breaks = [rho_breaks]
        breaks = [_to_code(b, _DENSITY, units, f"rho_breaks[{i}]")
                  for i, b in enumerate(list(rho_breaks))]
        try:
            gam = [float(g) for g in np.atleast_1d(np.asarray(gammas, dtype=object))]
        except (TypeError, ValueError):
            raise ValueError(f"barotropic EOS: gammas = {gammas!r} must be a list of "
                             f"numbers") from None
        if len(breaks) == 0:
            raise ValueError("barotropic EOS: rho_breaks is empty; give at least one "
                             "transition density (use the isothermal EOS for none)")
        if len(gam) != len(breaks):
            raise ValueError(f"barotropic EOS: gammas has {len(gam)} entries but rho_breaks "
                             f"has {len(breaks)}; give one exponent for the piece above each "
                             f"transition density")
        for i, b in enumerate(breaks):
            _check_positive_finite(b, f"rho_breaks[{i}]", "transition densities are "
                                   "positive densities")
            if i > 0 and not b > breaks[i - 1]:
                raise ValueError(f"barotropic EOS: rho_breaks must increase strictly, but "
                                 f"rho_breaks[{i}] = {b!r} is not above rho_breaks[{i - 1}] = "
                                 f"{breaks[i - 1]!r}; list the transition densities from low "
                                 f"to high")
        for i, g in enumerate(gam):
            _check_positive_finite(g, f"gammas[{i}]", "a barotropic exponent must be > 0 "
                                   "(1 is isothermal, 7/5 diatomic adiabatic)")
        if self.form_id != PIECEWISE and len(breaks) != 1:
            raise ValueError(f"barotropic EOS: form = {form!r} has exactly one transition, "
                             f"but rho_breaks has {len(breaks)}; use form='piecewise' for "
                             f"several")

        self.warm = None
        lowest = [0.0]
        lowest_gamma = [1.0]
        base_cs2 = self.cs0**2
        if warm is not None:
            if self.form_id != PIECEWISE:
                raise ValueError("barotropic EOS: a warm medium needs form='piecewise'")
            c_w = _to_code(warm[0], _VELOCITY, units, "warm sound speed")
            rho_w = _to_code(warm[1], _DENSITY, units, "warm density")
            _check_positive_finite(c_w, "warm sound speed", "give the medium's isothermal "
                                   "sound speed")
            _check_positive_finite(rho_w, "warm density", "give the density below which gas "
                                   "is warm")
            if not c_w > self.cs0:
                raise ValueError(f"barotropic EOS: the warm medium's sound speed ({c_w:.4g}) "
                                 f"must exceed the cold gas's ({self.cs0:.4g})")
            rho_cold = WARM_RAMP * rho_w
            if not rho_cold < breaks[0]:
                raise ValueError(f"barotropic EOS: the warm branch reaches the cold gas at "
                                 f"rho = {rho_cold:.4g}, above the first transition density "
                                 f"rho_breaks[0] = {breaks[0]:.4g}; lower the medium's "
                                 f"temperature or density")
            self.warm = (c_w, rho_w, rho_cold)
            ramp_gamma = 1.0 - math.log(c_w**2 / self.cs0**2) / math.log(WARM_RAMP)
            lowest, lowest_gamma = [0.0, rho_w, rho_cold], [1.0, ramp_gamma, 1.0]
            base_cs2 = c_w**2
        nlow = len(lowest)
        rb = np.zeros(len(breaks) + nlow)
        rb[:nlow] = lowest
        rb[nlow:] = breaks
        ga = np.ones(len(gam) + nlow)
        ga[:nlow] = lowest_gamma
        ga[nlow:] = gam
        ks = np.empty_like(rb)
        ks[0] = base_cs2
        for i in range(1, len(rb)):
            if self.form_id == PIECEWISE:      # P continuous at rb[i]
                ks[i] = ks[i - 1] * rb[i] ** (ga[i - 1] - ga[i])
            else:                              # high-density asymptote c_s0^2 rho_c^(1-g) rho^g
                ks[i] = ks[0] * rb[i] ** (1.0 - ga[i])
        if not np.all(np.isfinite(ks)) or np.any(ks <= 0.0):
            raise ValueError(f"barotropic EOS: the polytropic constants overflow ({ks}); the "
                             f"code units make the densities {rb[1:]} too extreme, choose "
                             f"units closer to the problem")
        self.rho_breaks, self.gammas, self.Ks = rb, ga, ks
        self._nlow = nlow

    # -- construction helpers -----------------------------------------------------------------
    @classmethod
    def from_temperature(cls, temperature, rho_breaks, gammas, *, mu, units: CodeUnits,
                         form="piecewise", name="custom", warm=None):
        """Build with c_s0 = sqrt(k_B T / (mu m_H)); ``temperature`` in K (float or Quantity).

        ``warm``: optional (T_w in K, rho_w) of a warm medium (see the class)."""
        if _is_quantity_like(temperature):
            import astropy.units as u
            try:
                temperature = u.Quantity(temperature).to_value(u.K)
            except Exception as exc:
                raise ValueError(f"barotropic EOS: temperature = {temperature!r} is not a "
                                 f"temperature ({exc}); give e.g. '10 K'") from None
        temperature = float(temperature)
        _check_positive_finite(temperature, "temperature", "give the isothermal temperature "
                               "in K (e.g. 10)")
        mu_f = float(mu)
        _check_positive_finite(mu_f, "mu", "give the mean molecular weight (e.g. 2.38 or 2.46)")
        if not isinstance(units, CodeUnits):
            raise ValueError("barotropic EOS: from_temperature needs units=CodeUnits(...) to "
                             "express c_s0 in code units")
        cs0 = isothermal_sound_speed(temperature, mu_f) / units.uvel
        if warm is not None:
            t_w = float(warm[0])
            _check_positive_finite(t_w, "warm temperature", "give the medium's temperature in K")
            warm = (isothermal_sound_speed(t_w, mu_f) / units.uvel, warm[1])
        return cls(cs0, rho_breaks, gammas, form=form, mu=mu_f, units=units, name=name,
                   warm=warm)

    @classmethod
    def from_preset(cls, name: str, units: CodeUnits, *, temperature=None, mu=None):
        """One of :data:`PRESETS` in the given code units (T0 and mu may be overridden)."""
        if name not in PRESETS:
            raise ValueError(f"barotropic EOS: preset = {name!r} is unknown; choose one of "
                             f"{sorted(PRESETS)}")
        p = PRESETS[name]
        rho_breaks = [b / units.udens for b in p["rho_breaks_cgs"]]
        return cls.from_temperature(p["temperature"] if temperature is None else temperature,
                                    rho_breaks, p["gammas"],
                                    mu=p["mu"] if mu is None else mu, units=units,
                                    form=p["form"], name=name)

    # -- evaluation ---------------------------------------------------------------------------
    def arrays(self):
        """``(rho_breaks, gammas, Ks, form_id)`` for :func:`barotropic_pass`."""
        return self.rho_breaks, self.gammas, self.Ks, self.form_id

    def equation_of_state(self) -> "Barotropic":
        """This table as an :class:`~starsph.eos.base.EquationOfState` (code specific energy
        in the table's units, erg/g without them)."""
        uergg = 1.0 if self.units is None else float(self.units.uergg)
        return Barotropic(*self.arrays(), mu=self.mu, uergg=uergg)

    def evaluate(self, rho):
        """(P, c_s) arrays for densities ``rho`` (code units)."""
        rho = np.ascontiguousarray(np.atleast_1d(np.asarray(rho, dtype=np.float64)))
        p = np.empty_like(rho)
        c = np.empty_like(rho)
        barotropic_pass(rho, p, c, self.rho_breaks, self.gammas, self.Ks, self.form_id)
        return p, c

    def pressure(self, rho):
        return self.evaluate(rho)[0]

    def sound_speed(self, rho):
        return self.evaluate(rho)[1]

    def local_gamma(self, rho):
        """d ln P / d ln rho (the piece's gamma for ``piecewise``; analytic for smooth forms)."""
        rho = np.atleast_1d(np.asarray(rho, dtype=np.float64))
        p, c = self.evaluate(rho)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(p > 0, c**2 * rho / np.where(p > 0, p, 1.0), self.gammas[0])

    def temperature(self, rho):
        """T = mu m_H P / (rho k_B) in K for densities ``rho`` in code units."""
        if self.units is None:
            raise ValueError("barotropic EOS: temperature needs the table's units; build it "
                             "with units=CodeUnits(...)")
        rho = np.atleast_1d(np.asarray(rho, dtype=np.float64))
        p, _ = self.evaluate(rho)
        return self.equation_of_state().temperature(rho, None, p)

    def describe(self) -> dict:
        """Plain-dict summary in cgs where units are known (for provenance / logs)."""
        k = self._nlow
        out = {"name": self.name, "form": self.form, "mu": self.mu,
               "gammas": self.gammas[k:].tolist(), "cs0_code": self.cs0,
               "rho_breaks_code": self.rho_breaks[k:].tolist()}
        if self.warm is not None:
            out["warm_code"] = {"cs": self.warm[0], "rho_warm": self.warm[1],
                                "rho_cold": self.warm[2]}
        if self.units is not None:
            out["cs0_cgs"] = self.cs0 * self.units.uvel
            out["rho_breaks_cgs"] = (self.rho_breaks[k:] * self.units.udens).tolist()
        return out

    def __repr__(self):
        return (f"BarotropicTable(name={self.name!r}, form={self.form!r}, cs0={self.cs0:.6g}, "
                f"rho_breaks={self.rho_breaks[self._nlow:].tolist()}, "
                f"gammas={self.gammas[self._nlow:].tolist()}, warm={self.warm})")


def barotropic_internal_energy(rho, pressure, rho_breaks, gammas, form):
    """Specific internal energy of gas whose pressure follows P(rho): u = (P/rho)/(gamma - 1)
    with gamma the local exponent d ln P/d ln rho where it exceeds 1 (an adiabat through the
    current state), and the monatomic (3/2) P/rho where the gas is isothermal or on the warm
    ramp (gamma <= 1, where (gamma - 1)^-1 would be infinite or negative).  Arrays as for
    :func:`barotropic_pass`; the smooth forms use the isothermal value."""
    rho = np.asarray(rho, dtype=np.float64)
    pressure = np.asarray(pressure, dtype=np.float64)
    ponrho = np.divide(pressure, rho, out=np.zeros_like(rho), where=rho > 0)
    if form != PIECEWISE:
        return 1.5 * ponrho
    piece = np.clip(np.searchsorted(rho_breaks, rho, side="right") - 1, 0, len(gammas) - 1)
    g = np.asarray(gammas)[piece]
    return np.where(g > 1.0, ponrho / np.where(g > 1.0, g - 1.0, 1.0), 1.5 * ponrho)


def _power_integral(K, g, a, b):
    """int_a^b K rho^(g - 2) drho for a polytropic piece P = K rho^g (a, b > 0)."""
    if g == 1.0:
        return K * np.log(b / a)
    return K * (b ** (g - 1.0) - a ** (g - 1.0)) / (g - 1.0)


def barotropic_work_energy(rho, rho_breaks, gammas, Ks, form):
    """The work integral u(rho) = int P/rho^2 drho (:mod:`starsph.integrate.energy`, eq. 1) for
    the barotropic law of :func:`barotropic_pass` (the same arrays, code units).

    ``piecewise``: P = K_i rho^gamma_i on [rho_i, rho_{i+1}) (gamma_0 = 1 below rho_1, the warm
    ramp a piece with gamma < 0), so u is c_0^2 ln(rho/rho_1) below rho_1 and, above,
    the sum of int K_i rho^(gamma_i - 2) drho over the pieces crossed: zero at rho_1.
    ``smooth_sum``: P = c^2 rho [1 + x^(g-1)], x = rho/rho_c:
    u = c^2 [ln x + (x^(g-1) - 1)/(g - 1)].
    ``smooth_sqrt``: P = c^2 rho s, s = (1 + x^k)^(1/2), k = 2(g - 1):
    u = (c^2/k) [2 s + ln((s - 1)/(s + 1))] (d/drho of it is c^2 s/rho), shifted to zero at
    rho_c; ln(s - 1) is taken as ln x^k - ln(s + 1) so that low densities keep their digits.
    """
    rho = np.asarray(rho, dtype=np.float64)
    rb = np.asarray(rho_breaks, dtype=np.float64)
    ga = np.asarray(gammas, dtype=np.float64)
    ks = np.asarray(Ks, dtype=np.float64)
    if np.any(~(rho > 0.0)):
        raise ValueError("barotropic_work_energy: every density must be positive (the work "
                         "integral int P/rho^2 drho diverges at rho = 0)")
    if form == PIECEWISE:
        npiece = rb.shape[0]
        if npiece == 1:                               # isothermal only: reference rho = 1
            return _power_integral(ks[0], ga[0], 1.0, rho)
        ref = rb[1]
        base = np.zeros(npiece)                       # u at the lower edge of each piece
        for j in range(2, npiece):
            base[j] = base[j - 1] + _power_integral(ks[j - 1], ga[j - 1], rb[j - 1], rb[j])
        piece = np.clip(np.searchsorted(rb, rho, side="right") - 1, 0, npiece - 1)
        out = np.empty_like(rho)
        low = piece == 0
        out[low] = _power_integral(ks[0], ga[0], ref, rho[low])
        for j in range(1, npiece):
            sel = piece == j
            if np.any(sel):
                out[sel] = base[j] + _power_integral(ks[j], ga[j], rb[j], rho[sel])
        return out
    cs2, rho_c, g = ks[0], rb[1], ga[1]
    lnx = np.log(rho / rho_c)
    if form == SMOOTH_SUM:
        return cs2 * (lnx + np.expm1((g - 1.0) * lnx) / (g - 1.0))
    if form == SMOOTH_SQRT:
        k = 2.0 * (g - 1.0)
        s = np.sqrt(1.0 + np.exp(k * lnx))
        s1 = math.sqrt(2.0)
        return cs2 / k * (2.0 * (s - s1) + k * lnx - 2.0 * np.log((s + 1.0) / (s1 + 1.0)))
    raise ValueError(f"barotropic_work_energy: unknown form {form!r}")


class Barotropic(EquationOfState):
    """The barotropic EOS of a :class:`BarotropicTable` (its ``arrays()``), behind the
    interface of :class:`starsph.eos.base.EquationOfState`; the temperature is a snapshot
    field of every barotropic run."""

    ieos = 8
    temperature_field = True

    def __init__(self, rho_breaks, gammas, Ks, form, mu: float, uergg: float = 1.0):
        super().__init__(mu, uergg)
        self.rho_breaks = np.asarray(rho_breaks, dtype=np.float64)
        self.gammas = np.asarray(gammas, dtype=np.float64)
        self.Ks = np.asarray(Ks, dtype=np.float64)
        self.form = int(form)

    def update(self, rho, u, pressure, cs) -> None:
        barotropic_pass(rho, pressure, cs, self.rho_breaks, self.gammas, self.Ks, self.form)

    def internal_energy(self, rho, u, pressure):
        return barotropic_internal_energy(rho, pressure, self.rho_breaks, self.gammas, self.form)

    def work_energy(self, rho, u):
        return barotropic_work_energy(rho, self.rho_breaks, self.gammas, self.Ks, self.form)


def barotropic_preset(name: str, units: CodeUnits, **overrides) -> BarotropicTable:
    """Shorthand for :meth:`BarotropicTable.from_preset`."""
    return BarotropicTable.from_preset(name, units, **overrides)
