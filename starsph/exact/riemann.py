"""Exact Riemann solver for the 1D Euler equations with an ideal (gamma-law) gas.

Follows Toro (2009), *Riemann Solvers and Numerical Methods for Fluid Dynamics*, 3rd ed., ch. 4:

* the pressure functions f_K(p) (eqs. 4.6-4.7) and the star-region pressure p* as the root of
  f(p) = f_L(p) + f_R(p) + (u_R - u_L) = 0 (eq. 4.5), found by Newton-Raphson (sect. 4.3.2);
* u* = (u_L + u_R)/2 + (f_R(p*) - f_L(p*))/2 (eq. 4.9);
* star densities from the shock Hugoniot (eqs. 4.50, 4.57) or the isentrope (eqs. 4.53, 4.60);
* sampling of the self-similar solution W(x/t) (sect. 4.5), including the rarefaction fans
  (eqs. 4.56, 4.63).

The initial discontinuity at x0 separates the left state (rho_L, u_L, p_L) for x < x0 from the
right state (rho_R, u_R, p_R) for x >= x0.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["star_state", "sample"]

_NEWTON_RTOL = 1e-14
_NEWTON_MAXITER = 200


def _check_inputs(rhoL, uL, pL, rhoR, uR, pR, gamma):
    """Validate the two states and gamma; return them as floats."""
    values = dict(rhoL=rhoL, uL=uL, pL=pL, rhoR=rhoR, uR=uR, pR=pR, gamma=gamma)
    values = {name: float(v) for name, v in values.items()}
    for name, v in values.items():
        if not math.isfinite(v):
            raise ValueError(f"Riemann problem: {name} must be finite, got {v!r}")
    for name in ("rhoL", "rhoR"):
        if values[name] <= 0.0:
            raise ValueError(f"Riemann problem: density {name} must be positive, got {values[name]!r}")
    for name in ("pL", "pR"):
        if values[name] <= 0.0:
            raise ValueError(f"Riemann problem: pressure {name} must be positive, got {values[name]!r}")
    if values["gamma"] <= 1.0:
        raise ValueError(f"Riemann problem: gamma must be > 1, got {values['gamma']!r}")
    return tuple(values[k] for k in ("rhoL", "uL", "pL", "rhoR", "uR", "pR", "gamma"))


def _pressure_function(p, rho_K, p_K, c_K, gamma):
    """Toro (2009) eqs. 4.6-4.7 and 4.37: f_K(p) and its derivative df_K/dp.

    Shock branch (p > p_K): f_K = (p - p_K) sqrt(A_K / (p + B_K)), A_K = 2/((gamma+1) rho_K),
    B_K = (gamma-1) p_K/(gamma+1). Rarefaction branch (p <= p_K):
    f_K = 2 c_K/(gamma-1) [(p/p_K)^((gamma-1)/(2 gamma)) - 1].
    """
    if p > p_K:
        A_K = 2.0 / ((gamma + 1.0) * rho_K)
        B_K = (gamma - 1.0) / (gamma + 1.0) * p_K
        root = math.sqrt(A_K / (p + B_K))
        f = (p - p_K) * root
        df = root * (1.0 - 0.5 * (p - p_K) / (p + B_K))
    else:
        ratio = p / p_K
        f = 2.0 * c_K / (gamma - 1.0) * (ratio ** ((gamma - 1.0) / (2.0 * gamma)) - 1.0)
        df = ratio ** (-(gamma + 1.0) / (2.0 * gamma)) / (rho_K * c_K)
    return f, df


def _solve_star_pressure(rhoL, uL, pL, cL, rhoR, uR, pR, cR, gamma):
    """Root p* of f_L(p) + f_R(p) + (u_R - u_L) = 0 (Toro 2009, eq. 4.5, sect. 4.3.2).

    Newton-Raphson from the two-rarefaction guess (Toro eq. 4.46), safeguarded by bisection on a
    bracket [p_lo, p_hi] with f(p_lo) < 0 < f(p_hi) (f is monotone increasing, Toro sect. 4.3.1).
    """
    du = uR - uL

    def total(p):
        fL, dfL = _pressure_function(p, rhoL, pL, cL, gamma)
        fR, dfR = _pressure_function(p, rhoR, pR, cR, gamma)
        return fL + fR + du, dfL + dfR

    z = (gamma - 1.0) / (2.0 * gamma)
    guess = ((cL + cR - 0.5 * (gamma - 1.0) * du)
             / (cL / pL**z + cR / pR**z)) ** (1.0 / z)
    # f(0) = du - 2 (cL + cR)/(gamma - 1) < 0 by the no-vacuum condition checked by the caller.
    p_lo, p_hi = 0.0, max(guess, pL, pR)
    while total(p_hi)[0] < 0.0:
        p_lo, p_hi = p_hi, 2.0 * p_hi

    p = min(max(guess, p_lo), p_hi)
    if p <= 0.0:
        p = 0.5 * p_hi
    for _ in range(_NEWTON_MAXITER):
        f, df = total(p)
        if f == 0.0:
            return p
        if f < 0.0:
            p_lo = max(p_lo, p)
        else:
            p_hi = min(p_hi, p)
        p_new = p - f / df
        if not (p_lo < p_new < p_hi):
            p_new = 0.5 * (p_lo + p_hi)
        if 2.0 * abs(p_new - p) / (p_new + p) < _NEWTON_RTOL:
            return p_new
        p = p_new
    raise RuntimeError("Riemann solver: Newton iteration for p* did not converge")


def star_state(rhoL, uL, pL, rhoR, uR, pR, gamma):
    """Exact star-region state and wave speeds of a Riemann problem (Toro 2009, ch. 4).

    Returns a dict with
      ``p_star``, ``u_star`` (eqs. 4.5, 4.9), ``rho_star_L``, ``rho_star_R``
      (shock: eqs. 4.50/4.57; rarefaction: eqs. 4.53/4.60), ``c_star_L``, ``c_star_R``,
      ``left_wave``, ``right_wave`` (``"shock"`` or ``"rarefaction"``), ``c_L``, ``c_R``, and
      ``speeds``, a dict with ``contact`` = u* and, per side, either ``left_shock``
      (eq. 4.52) or ``left_head``, ``left_tail`` (eqs. 4.55), and either ``right_shock``
      (eq. 4.59) or ``right_head``, ``right_tail`` (eqs. 4.62).

    Raises ValueError for non-positive densities or pressures, gamma <= 1, or initial data that
    generate vacuum, 2/(gamma-1) (c_L + c_R) <= u_R - u_L (Toro eq. 4.40).
    """
    rhoL, uL, pL, rhoR, uR, pR, gamma = _check_inputs(rhoL, uL, pL, rhoR, uR, pR, gamma)
    cL = math.sqrt(gamma * pL / rhoL)
    cR = math.sqrt(gamma * pR / rhoR)
    if 2.0 / (gamma - 1.0) * (cL + cR) <= uR - uL:
        raise ValueError(
            "Riemann problem generates vacuum (pressure positivity condition, Toro 2009 eq. 4.40, "
            f"violated): 2/(gamma-1)(cL+cR) = {2.0 / (gamma - 1.0) * (cL + cR):.6g} "
            f"<= uR - uL = {uR - uL:.6g}")

    p_star = _solve_star_pressure(rhoL, uL, pL, cL, rhoR, uR, pR, cR, gamma)
    fL, _ = _pressure_function(p_star, rhoL, pL, cL, gamma)
    fR, _ = _pressure_function(p_star, rhoR, pR, cR, gamma)
    u_star = 0.5 * (uL + uR) + 0.5 * (fR - fL)

    g_ratio = (gamma - 1.0) / (gamma + 1.0)
    z = (gamma - 1.0) / (2.0 * gamma)
    speeds = {"contact": u_star}
    result = {"p_star": p_star, "u_star": u_star, "c_L": cL, "c_R": cR}

    for side, rho_K, u_K, p_K, c_K, sign in (("left", rhoL, uL, pL, cL, -1.0),
                                               ("right", rhoR, uR, pR, cR, +1.0)):
        ratio = p_star / p_K
        if p_star > p_K:
            rho_star = rho_K * (ratio + g_ratio) / (g_ratio * ratio + 1.0)
            speeds[f"{side}_shock"] = u_K + sign * c_K * math.sqrt(
                (gamma + 1.0) / (2.0 * gamma) * ratio + z)
            wave = "shock"
        else:
            rho_star = rho_K * ratio ** (1.0 / gamma)
            speeds[f"{side}_head"] = u_K + sign * c_K
            speeds[f"{side}_tail"] = u_star + sign * c_K * ratio**z
            wave = "rarefaction"
        suffix = side[0].upper()
        result[f"rho_star_{suffix}"] = rho_star
        result[f"c_star_{suffix}"] = math.sqrt(gamma * p_star / rho_star)
        result[f"{side}_wave"] = wave

    result["speeds"] = speeds
    return result


def _fan(xi, rho_K, u_K, c_K, gamma, sign):
    """State inside a rarefaction fan at x/t = xi (Toro 2009, eq. 4.56 left, 4.63 right).

    ``sign`` is -1 for the left fan and +1 for the right fan.
    """
    gp1, gm1 = gamma + 1.0, gamma - 1.0
    u = 2.0 / gp1 * (-sign * c_K + 0.5 * gm1 * u_K + xi)
    c = 2.0 / gp1 * (c_K - sign * 0.5 * gm1 * (u_K - xi))
    c_ratio = c / c_K
    rho = rho_K * c_ratio ** (2.0 / gm1)
    p_K = rho_K * c_K**2 / gamma
    p = p_K * c_ratio ** (2.0 * gamma / gm1)
    return rho, u, p


def sample(x, t, x0, rhoL, uL, pL, rhoR, uR, pR, gamma):
    """Exact solution (rho, u, p) at positions ``x`` and time ``t`` (Toro 2009, sect. 4.5).

    ``x`` may be a scalar or an array of any shape; the outputs have its shape. The solution is
    self-similar in xi = (x - x0)/t; at t = 0 the initial data are returned (left state for
    x < x0, right state for x >= x0). Discontinuities are sampled as the state on their left
    for x/t exactly at a wave speed, except the contact (left star state). Raises ValueError as
    :func:`star_state` does, and for t < 0.
    """
    star = star_state(rhoL, uL, pL, rhoR, uR, pR, gamma)
    rhoL, uL, pL, rhoR, uR, pR, gamma = _check_inputs(rhoL, uL, pL, rhoR, uR, pR, gamma)
    t = float(t)
    if not (math.isfinite(t) and t >= 0.0):
        raise ValueError(f"Riemann sample: time t must be finite and >= 0, got {t!r}")
    x = np.asarray(x, dtype=float)

    rho = np.empty_like(x)
    u = np.empty_like(x)
    p = np.empty_like(x)
    if t == 0.0:
        left = x < x0
        rho[...] = np.where(left, rhoL, rhoR)
        u[...] = np.where(left, uL, uR)
        p[...] = np.where(left, pL, pR)
        return rho, u, p

    xi = (x - x0) / t
    speeds = star["speeds"]
    p_star, u_star = star["p_star"], star["u_star"]

    # Constant regions (mask, rho, u, p) and fans (mask, rho_K, u_K, c_K, sign); masks partition xi.
    constant_regions, fans = [], []
    left_of_contact = xi <= u_star
    if star["left_wave"] == "shock":
        outer = left_of_contact & (xi <= speeds["left_shock"])
        inner = left_of_contact & ~outer
    else:
        outer = left_of_contact & (xi <= speeds["left_head"])
        inner = left_of_contact & (xi >= speeds["left_tail"]) & ~outer
        fans.append((left_of_contact & ~outer & ~inner, rhoL, uL, star["c_L"], -1.0))
    constant_regions += [(outer, rhoL, uL, pL), (inner, star["rho_star_L"], u_star, p_star)]

    right_of_contact = ~left_of_contact
    if star["right_wave"] == "shock":
        outer = right_of_contact & (xi > speeds["right_shock"])
        inner = right_of_contact & ~outer
    else:
        outer = right_of_contact & (xi > speeds["right_head"])
        inner = right_of_contact & (xi <= speeds["right_tail"]) & ~outer
        fans.append((right_of_contact & ~outer & ~inner, rhoR, uR, star["c_R"], +1.0))
    constant_regions += [(outer, rhoR, uR, pR), (inner, star["rho_star_R"], u_star, p_star)]

    for mask, rho_value, u_value, p_value in constant_regions:
        rho[mask], u[mask], p[mask] = rho_value, u_value, p_value
    for mask, rho_K, u_K, c_K, sign in fans:
        rho[mask], u[mask], p[mask] = _fan(xi[mask], rho_K, u_K, c_K, gamma, sign)
    return rho, u, p
