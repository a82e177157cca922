"""Opacities kappa(rho, T) per unit mass (cm^2 g^-1), the Planck and Rosseland means.

Each opacity is a small object with ``planck(rho, T)`` and ``rosseland(rho, T)`` returning
arrays; the power law kappa = kappa_0 rho^a T^b covers the constant case (a = b = 0); Bell &
Lin (1994) is the piecewise power law of protostellar gas and dust; :class:`TableOpacity`
interpolates a user's table of both means in (log rho, log T).
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from numba import njit, prange


@dataclass(frozen=True)
class PowerLawOpacity:
    """kappa = kappa0 rho^a T^b, the same for the Planck and the Rosseland mean."""
    kappa0: float
    a: float = 0.0
    b: float = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.kappa0) and self.kappa0 > 0):
            raise ValueError(f"radiation.opacity.kappa0 must be positive and finite, got "
                             f"{self.kappa0!r}")

    def rosseland(self, rho, T):
        return self.kappa0 * np.asarray(rho, np.float64) ** self.a * np.asarray(T, np.float64) ** self.b

    planck = rosseland


def ConstantOpacity(kappa0: float) -> PowerLawOpacity:
    """A constant opacity kappa0 (cm^2 g^-1 in cgs)."""
    return PowerLawOpacity(kappa0)


# Bell & Lin (1994, ApJ 427, 987), table 3: kappa = kappa_i rho^a_i T^b_i (cgs) in regime i of
# rising temperature: ice grains, ice evaporation, metal grains, metal-grain evaporation,
# molecules, H- scattering, bound-free and free-free, electron scattering.
BELL_LIN_REGIMES = ("ice grains", "ice evaporation", "metal grains", "metal evaporation",
                    "molecules", "H- scattering", "bound-free, free-free", "electron scattering")
_BL_KAPPA = np.array([2e-4, 2e16, 0.1, 2e81, 1e-8, 1e-36, 1.5e20, 0.348])
_BL_A = np.array([0.0, 0.0, 0.0, 1.0, 2.0 / 3.0, 1.0 / 3.0, 1.0, 0.0])
_BL_B = np.array([2.0, -7.0, 0.5, -24.0, 3.0, 10.0, -2.5, 0.0])


def bell_lin_transition(i: int, rho):
    """Temperature where regime i (0-based) meets regime i + 1: kappa_i = kappa_{i+1}."""
    e = 1.0 / (_BL_B[i] - _BL_B[i + 1])
    return (_BL_KAPPA[i + 1] / _BL_KAPPA[i]) ** e * np.asarray(rho, np.float64) ** (
        (_BL_A[i + 1] - _BL_A[i]) * e)


@njit(parallel=True, cache=True)
def _bell_lin(rho_cgs, T, kappa, a, b, scale, out, regime):
    """out = scale kappa_i rho^a_i T^b_i in the regime i (written to ``regime``) of each
    particle: the first whose upper transition (:func:`bell_lin_transition`, the same
    expression) lies above T."""
    last = kappa.shape[0] - 1
    for n in prange(T.shape[0]):
        r, t = rho_cgs[n], T[n]
        i = 0
        while i < last:
            e = 1.0 / (b[i] - b[i + 1])
            if t < (kappa[i + 1] / kappa[i]) ** e * r ** ((a[i + 1] - a[i]) * e):
                break
            i += 1
        regime[n] = i
        out[n] = scale * kappa[i] * r ** a[i] * t ** b[i]


@dataclass(frozen=True)
class BellLinOpacity:
    """Bell & Lin (1994) piecewise power-law Rosseland mean (cm^2 g^-1 from g cm^-3 and K),
    used for the Planck mean too.  A particle is in the first regime whose upper transition
    temperature lies above its T (regimes whose range closes up at high density are skipped);
    ``scale`` converts to code units (kappa_code = kappa_cgs * scale, rho and T given in cgs
    through ``rho_cgs``)."""
    rho_cgs: float = 1.0          # code density -> g cm^-3
    scale: float = 1.0            # cm^2 g^-1 -> code opacity

    def evaluate(self, rho, T):
        """``(kappa, regime)`` at (rho, T) in code units (:func:`_bell_lin`)."""
        rho_c, T = np.broadcast_arrays(np.asarray(rho, np.float64) * self.rho_cgs,
                                       np.asarray(T, np.float64))
        shape = T.shape
        rho_c, T = np.ascontiguousarray(rho_c).ravel(), np.ascontiguousarray(T).ravel()
        out, regime = np.empty(T.shape[0]), np.empty(T.shape[0], np.int64)
        _bell_lin(rho_c, T, _BL_KAPPA, _BL_A, _BL_B, float(self.scale), out, regime)
        return out.reshape(shape), regime.reshape(shape)

    def regime(self, rho, T) -> np.ndarray:
        return self.evaluate(rho, T)[1]

    def rosseland(self, rho, T):
        return self.evaluate(rho, T)[0]

    planck = rosseland


# ----------------------------------------------------------------------------- tabulated means
TABLE_KEY = "radiation.opacity.file"
#: ECSV columns of an opacity table and the units each must be convertible to.
TABLE_COLUMNS = {"rho": "g / cm3", "T": "K", "kappa_P": "cm2 / g", "kappa_R": "cm2 / g"}


class OpacityRangeError(ValueError):
    """A particle's (rho, T) lies outside an opacity table whose ``outside`` is ``error``."""


def _table_error(source, row, what, fix):
    where = f"{TABLE_KEY} {source!r}" + (f", data row {row}" if row is not None else "")
    return ValueError(f"{where}: {what}; {fix}")


def _g(x) -> str:
    return format(float(x), ".6g")


def _check_grid(source, rho, T, kappa_P, kappa_R):
    """Validate long-format columns (density-major, temperature fastest) and return the
    axes and the (n_rho, n_T) tables.  Rows are numbered from 1, as data rows of the file."""
    n = rho.shape[0]
    fix_hole = ("every (rho, T) grid point needs one row with positive finite rho, T, kappa_P "
                "and kappa_R: fill the hole (recompute or interpolate that point) or trim the "
                "grid to a complete rectangle")
    columns = (("rho", rho), ("T", T), ("kappa_P", kappa_P), ("kappa_R", kappa_R))
    bad = ~np.all([np.isfinite(c) & (c > 0) for _, c in columns], axis=0)
    if np.any(bad):
        k = int(np.argmax(bad))
        name, col = next((nm, c) for nm, c in columns if not (np.isfinite(c[k]) and c[k] > 0))
        raise _table_error(source, k + 1, f"{name} is {_g(col[k])} (rho = {_g(rho[k])} g/cm3, "
                           f"T = {_g(T[k])} K)", fix_hole)
    order = ("rows go density by density in increasing rho, and within each density through "
             "the same strictly increasing temperatures")
    n_T = int(np.argmax(rho != rho[0])) if np.any(rho != rho[0]) else n
    if n_T < 2 or n // n_T < 2:
        raise _table_error(source, None, f"a grid of {n_T} temperature(s) by {n // max(n_T, 1)} "
                           "density(ies) is too small to interpolate", "give at least 2 x 2 "
                           "points, " + order)
    T_axis = T[:n_T]
    for k in range(1, n_T):
        if not T_axis[k] > T_axis[k - 1]:
            raise _table_error(source, k + 1, f"the temperature axis is not increasing (T = "
                               f"{_g(T_axis[k])} after {_g(T_axis[k - 1])})", order)
    close = lambda a, b: abs(a - b) <= 1e-12 * abs(b)           # noqa: E731
    for k in range(n_T, n):
        b, j = divmod(k, n_T)
        rho_b = rho[b * n_T]
        if j == 0 and not rho_b > rho[(b - 1) * n_T]:
            raise _table_error(source, k + 1, f"the density axis is not increasing (rho = "
                               f"{_g(rho_b)} after {_g(rho[(b - 1) * n_T])})", order)
        if not close(rho[k], rho_b):
            raise _table_error(source, k + 1, f"rho = {_g(rho[k])} g/cm3 begins after only {j} "
                               f"of the {n_T} temperatures of rho = {_g(rho_b)} g/cm3 (T = "
                               f"{_g(T_axis[j])} K missing): the table has a hole", fix_hole)
        if not close(T[k], T_axis[j]):
            if T[k] > T_axis[j]:
                raise _table_error(source, k + 1, f"T = {_g(T_axis[j])} K is missing at rho = "
                                   f"{_g(rho_b)} g/cm3 (found T = {_g(T[k])} K): the table has "
                                   "a hole", fix_hole)
            raise _table_error(source, k + 1, f"T = {_g(T[k])} K at rho = {_g(rho_b)} g/cm3 "
                               f"where {_g(T_axis[j])} K was expected: the temperature axis is "
                               "not increasing or differs from the first density's", order)
    if n % n_T:
        raise _table_error(source, n, f"the last density, rho = {_g(rho[-1])} g/cm3, has only "
                           f"{n % n_T} of the {n_T} temperatures: the table has a hole",
                           fix_hole)
    shape = (n // n_T, n_T)
    return rho[::n_T].copy(), T_axis.copy(), kappa_P.reshape(shape), kappa_R.reshape(shape)


class TableOpacity:
    """Planck and Rosseland means tabulated on a (rho, T) grid, interpolated bilinearly in
    (log rho, log T) on log kappa, so that a power law between grid points is reproduced to
    round-off and a smooth table to the linear-interpolation error h^2/8 |d^2 log kappa|
    per axis (h the log spacing).

    File format (``radiation.opacity.format: ecsv``): an astropy ECSV table with the four
    columns ``rho``, ``T``, ``kappa_P``, ``kappa_R``, each with a unit in its header that
    converts to g cm^-3, K and cm^2 g^-1 (``tests/data/opacity_table_example.ecsv``).  One row
    per grid point, density-major: all temperatures of the lowest density in increasing T,
    then the next density with the same temperatures, and so on; the axes need not be evenly
    spaced (log-spaced is usual).  A missing point, a NaN, a non-positive value or an axis
    out of order raises ``ValueError`` naming ``radiation.opacity.file`` and the data row
    (counted from 1 after the column-name line).

    Outside the grid, ``outside="error"`` raises :class:`OpacityRangeError` with the table's
    range and the offending point; ``outside="clamp"`` uses the value at the nearest edge
    (kappa held constant beyond the table, no extrapolation).  ``rho_cgs`` converts code
    density to g cm^-3 and ``scale`` cm^2 g^-1 to code opacity, as for
    :class:`BellLinOpacity`.
    """

    def __init__(self, rho, T, kappa_P, kappa_R, *, outside: str = "error",
                 rho_cgs: float = 1.0, scale: float = 1.0, source: str = "<arrays>"):
        if outside not in ("error", "clamp"):
            raise ValueError(f"radiation.opacity.outside must be error or clamp, got "
                             f"{outside!r}")
        cols = [np.asarray(c, np.float64).ravel() for c in (rho, T, kappa_P, kappa_R)]
        if len({c.shape[0] for c in cols}) != 1 or cols[0].shape[0] == 0:
            raise _table_error(source, None, "the columns rho, T, kappa_P and kappa_R must be "
                               "non-empty and of one length", "give one row per grid point")
        rho_ax, T_ax, kP, kR = _check_grid(source, *cols)
        self.log_rho, self.log_T = np.log10(rho_ax), np.log10(T_ax)
        self.log_kappa_P, self.log_kappa_R = np.log10(kP), np.log10(kR)
        self.outside, self.source = outside, source
        self.rho_cgs, self.scale = float(rho_cgs), float(scale)

    @classmethod
    def from_file(cls, path, format: str = "ecsv", **kwargs) -> "TableOpacity":
        """Read an ECSV opacity table (see the class docstring); units are converted to cgs."""
        import astropy.units as u
        from astropy.table import QTable

        if format != "ecsv":
            raise ValueError(f"radiation.opacity.format {format!r} is not supported: use ecsv")
        source = str(path)
        try:
            table = QTable.read(source, format="ascii.ecsv")
        except FileNotFoundError:
            raise ValueError(f"{TABLE_KEY}: no such file {source!r} (a relative path is taken "
                             "from the directory the run starts in): give the path to an ECSV "
                             "opacity table") from None
        except Exception as exc:            # astropy raises several types for a bad header
            raise ValueError(f"{TABLE_KEY} {source!r} is not a readable ECSV table "
                             f"({type(exc).__name__}: {str(exc).splitlines()[0]}); write it "
                             "with astropy.table (format='ascii.ecsv')") from None
        missing = [c for c in TABLE_COLUMNS if c not in table.colnames]
        if missing:
            raise ValueError(f"{TABLE_KEY} {source!r} lacks the column(s) {', '.join(missing)}: "
                             f"it needs {', '.join(TABLE_COLUMNS)} (it has "
                             f"{', '.join(table.colnames)})")
        cols = []
        for name, unit in TABLE_COLUMNS.items():
            col = table[name]
            if not isinstance(col, u.Quantity) or col.unit is None:
                raise ValueError(f"{TABLE_KEY} {source!r}: column {name} has no unit; give "
                                 f"it one in the ECSV header (e.g. unit: {unit})")
            try:
                values = col.to_value(u.Unit(unit))
            except u.UnitConversionError:
                raise ValueError(f"{TABLE_KEY} {source!r}: column {name} is in {col.unit}, "
                                 f"which does not convert to {unit}") from None
            mask = getattr(col, "mask", None)
            values = np.array(values, np.float64)
            if mask is not None:
                values[np.asarray(mask)] = np.nan             # an empty cell is a hole
            cols.append(values)
        return cls(*cols, source=source, **kwargs)

    def __eq__(self, other):
        if not isinstance(other, TableOpacity):
            return NotImplemented
        return (all(np.array_equal(getattr(self, k), getattr(other, k)) for k in
                    ("log_rho", "log_T", "log_kappa_P", "log_kappa_R"))
                and (self.outside, self.rho_cgs, self.scale) ==
                (other.outside, other.rho_cgs, other.scale))

    __hash__ = None

    def in_units(self, rho_cgs: float, scale: float) -> "TableOpacity":
        """The same table for code density (``rho_cgs``: code -> g cm^-3) and code opacity
        (``scale``: cm^2 g^-1 -> code)."""
        out = copy.copy(self)
        out.rho_cgs, out.scale = float(rho_cgs), float(scale)
        return out

    def _interpolate(self, table, rho, T):
        x = np.log10(np.asarray(rho, np.float64) * self.rho_cgs)
        y = np.log10(np.asarray(T, np.float64))
        x, y = np.broadcast_arrays(x, y)
        lx, ly = self.log_rho, self.log_T
        if self.outside == "error":
            out = (x < lx[0]) | (x > lx[-1]) | (y < ly[0]) | (y > ly[-1]) | ~np.isfinite(x + y)
            if np.any(out):
                k = int(np.flatnonzero(out.ravel())[0])
                raise OpacityRangeError(
                    f"radiation.opacity: {int(out.sum())} point(s) lie outside the table "
                    f"{self.source!r} (rho {10**lx[0]:.3g} to {10**lx[-1]:.3g} g/cm3, T "
                    f"{10**ly[0]:.3g} to {10**ly[-1]:.3g} K), e.g. rho = "
                    f"{10**x.ravel()[k]:.3g} g/cm3, T = {10**y.ravel()[k]:.3g} K; extend the "
                    "table or set radiation.opacity.outside: clamp")
        x, y = np.clip(x, lx[0], lx[-1]), np.clip(y, ly[0], ly[-1])
        i = np.clip(np.searchsorted(lx, x, side="right") - 1, 0, lx.shape[0] - 2)
        j = np.clip(np.searchsorted(ly, y, side="right") - 1, 0, ly.shape[0] - 2)
        tx = (x - lx[i]) / (lx[i + 1] - lx[i])
        ty = (y - ly[j]) / (ly[j + 1] - ly[j])
        f = ((1.0 - tx) * (1.0 - ty) * table[i, j] + tx * (1.0 - ty) * table[i + 1, j]
             + (1.0 - tx) * ty * table[i, j + 1] + tx * ty * table[i + 1, j + 1])
        return self.scale * 10.0 ** f

    def planck(self, rho, T):
        return self._interpolate(self.log_kappa_P, rho, T)

    def rosseland(self, rho, T):
        return self._interpolate(self.log_kappa_R, rho, T)
