"""Sedov-Taylor point explosion in a uniform, cold medium: the similarity solution.

An energy E released at t = 0 at the origin of a medium of density rho0 and zero pressure drives a
strong shock at R_s(t) = xi0 (E t^2 / rho0)^(1/(j+2)), j = 1, 2, 3 for planar, cylindrical and
spherical geometry (Sedov 1959, *Similarity and Dimensional Methods in Mechanics*, ch. IV;
Landau & Lifshitz, *Fluid Mechanics*, sect. 106; Kamm & Timmes 2007, LA-UR-07-2849). For j = 1
the energy E counts both sides of the plane.

With lambda = r/R_s, delta = 2/(j+2) and shock speed D = dR_s/dt = delta R_s/t, the flow is
written as rho = rho0 g(lambda), v = D lambda F(lambda), p = rho0 D^2 h(lambda) (F is Sedov's and
Landau & Lifshitz's V). With s = ln(lambda), G = d ln g/ds, H = d ln h/ds and Z = h/(g lambda^2),
mass, momentum and entropy conservation become (Sedov 1959, ch. IV; Landau & Lifshitz sect. 106,
written here for general j)

    dF/ds + (F - 1) G           = -j F
    (F - 1) dF/ds + Z H         = -(F - 1) F + (j/2) F
    (F - 1) (H - gamma G)       = j.

Integrated inwards as they stand, these have a spurious mode growing like lambda^(-j) near the
centre. As in Sedov (1959, ch. IV) and Landau & Lifshitz (sect. 106), the entropy
equation is therefore replaced by its exact first integral, the vanishing energy flux through
every surface lambda = const, e (D lambda - v) = p v, i.e.

    Z = (gamma - 1) F^2 (1 - F) / (2 (gamma F - 1)),

which leaves dF/ds = F P(F) 2 eps/Q(F) and G(F) (see ``_rhs``), with eps = gamma F - 1 -> 0 as
lambda^(k+2) at the centre, k = j/(gamma - 1) (then g ~ lambda^k, h -> const). These are
integrated in (ln eps, ln g) from the strong-shock limit of the Rankine-Hugoniot conditions at
lambda = 1 (F = 2/(gamma+1), g = (gamma+1)/(gamma-1), h = 2/(gamma+1)) inwards. The energy
E = sigma_j rho0 D^2 R_s^j I, I = int_0^1 (g F^2 lambda^2/2 + h/(gamma-1)) lambda^(j-1) d lambda,
with sigma_j = 2, 2 pi, 4 pi, then fixes xi0 = (sigma_j delta^2 I)^(-1/(j+2)) (Sedov 1959, ch. IV;
Kamm & Timmes 2007, sect. 2).
"""
from __future__ import annotations

import functools
import math

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["sedov_xi0", "shock_radius", "profile"]

# Inner end of the integration in lambda; below it the centre asymptotics eps ~ lambda^(k+2),
# g ~ lambda^k, h = const are used (the neglected energy, ~ h(0) LAMBDA_MIN^j, is added).
_LAMBDA_MIN = 1e-8
_RTOL, _ATOL = 1e-12, 1e-14


def _check_gamma_j(gamma, j):
    gamma = float(gamma)
    if not (math.isfinite(gamma) and gamma > 1.0):
        raise ValueError(f"Sedov solution: gamma must be a finite number > 1, got {gamma!r}")
    if j not in (1, 2, 3):
        raise ValueError(f"Sedov solution: geometry j must be 1, 2 or 3, got {j!r}")
    if j == 3 and gamma >= 7.0:
        # dF/ds changes sign behind the shock (P(F) < 0 at F = 2/(gamma+1)): the solution then has
        # an evacuated centre, which this standard (continuous) solution does not describe.
        raise ValueError(f"Sedov solution: spherical (j = 3) case requires gamma < 7, got {gamma!r}")
    return gamma, int(j)


def _geometry_factor(j):
    """sigma_j: 'area' of the unit sphere in j dimensions (2 for planar: both sides)."""
    return {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}[j]


def _similarity_state(s, ln_eps, ln_g, gamma):
    """(F, g, h) from the integration variables (numpy-vectorised); h = Z g lambda^2 with Z from
    the energy first integral Z = (gamma-1) F^2 (1-F)/(2 eps)."""
    eps = np.exp(ln_eps)
    F = (1.0 + eps) / gamma
    ln_Z = np.log(0.5 * (gamma - 1.0) * F**2 * (1.0 - F)) - ln_eps
    return F, np.exp(ln_g), np.exp(ln_Z + ln_g + 2.0 * s)


def _rhs(s, y, gamma, j):
    """d/ds of (ln eps, ln g, I(s)), eps = gamma F - 1, for the similarity ODEs (module docstring).

    Eliminating H and Z = (gamma-1) F^2 (1-F)/(2 eps) from the three conservation laws gives,
    with a = 1 - F and Q = gamma (gamma-1) F^2 - 2 a eps (> 0: the flow is subsonic relative to
    the similarity surfaces),
      d ln eps/ds = 2 gamma F [1 + j/2 - F (1 + j (gamma-1)/2)] / Q,
      G = d ln g/ds = [eps F (j - 2 (j-1) a) + j (gamma-1) F^2] / (a Q),
    free of cancellations as eps -> 0 (where d ln eps/ds -> k + 2, G -> k = j/(gamma-1)).
    dI/ds is the energy integrand lambda^j (g F^2 lambda^2/2 + h/(gamma-1)).
    """
    ln_eps, ln_g, _ = y
    eps = math.exp(ln_eps)
    F = (1.0 + eps) / gamma
    a = 1.0 - F
    Q = gamma * (gamma - 1.0) * F**2 - 2.0 * a * eps
    d_ln_eps = 2.0 * gamma * F * (1.0 + 0.5 * j - F * (1.0 + 0.5 * j * (gamma - 1.0))) / Q
    G = (eps * F * (j - 2.0 * (j - 1.0) * a) + j * (gamma - 1.0) * F**2) / (a * Q)
    _, g, h = (float(q) for q in _similarity_state(s, ln_eps, ln_g, gamma))
    lam2 = math.exp(2.0 * s)
    dI = lam2 ** (0.5 * j) * (0.5 * g * F**2 * lam2 + h / (gamma - 1.0))
    return [d_ln_eps, G, dI]


@functools.lru_cache(maxsize=64)
def _similarity_solution(gamma, j):
    """Integrate from lambda = 1 to _LAMBDA_MIN; return (dense solution in s, centre slopes, xi0)."""
    eps1 = (gamma - 1.0) / (gamma + 1.0)          # F = 2/(gamma+1) behind the strong shock
    g1 = (gamma + 1.0) / (gamma - 1.0)
    s_min = math.log(_LAMBDA_MIN)
    sol = solve_ivp(_rhs, (0.0, s_min), [math.log(eps1), math.log(g1), 0.0],
                    method="DOP853", rtol=_RTOL, atol=_ATOL, dense_output=True,
                    args=(gamma, j))
    if not sol.success:
        raise RuntimeError(f"Sedov similarity ODE integration failed: {sol.message}")
    ln_eps_min, ln_g_min, I_partial = sol.y[:, -1]
    centre_slopes = tuple(_rhs(s_min, sol.y[:, -1], gamma, j)[:2])
    h_min = float(_similarity_state(s_min, ln_eps_min, ln_g_min, gamma)[2])
    # I(s_min) = -int_{lambda_min}^1 ...; add the core lambda < lambda_min (h = const there)
    energy_integral = -I_partial + h_min / (gamma - 1.0) * _LAMBDA_MIN**j / j
    delta = 2.0 / (j + 2.0)
    xi0 = (_geometry_factor(j) * delta**2 * energy_integral) ** (-1.0 / (j + 2.0))
    return sol.sol, centre_slopes, float(xi0)


def sedov_xi0(gamma, j=3):
    """Dimensionless xi0 in R_s = xi0 (E t^2/rho0)^(1/(j+2)) (Sedov 1959, ch. IV).

    E is the total blast energy (for j = 1: both sides of the plane). E.g. xi0 = 1.15167 for
    gamma = 5/3, j = 3 and 1.03278 for gamma = 1.4, j = 3.
    """
    gamma, j = _check_gamma_j(gamma, j)
    return _similarity_solution(gamma, j)[2]


def shock_radius(t, E=1.0, rho0=1.0, gamma=5.0 / 3.0, j=3):
    """Shock radius R_s(t) = xi0 (E t^2/rho0)^(1/(j+2)); ``t`` may be an array (t >= 0)."""
    gamma, j = _check_gamma_j(gamma, j)
    _check_positive(E=E, rho0=rho0)
    t = np.asarray(t, dtype=float)
    if np.any(~np.isfinite(t)) or np.any(t < 0.0):
        raise ValueError("Sedov solution: times t must be finite and >= 0")
    radius = _similarity_solution(gamma, j)[2] * (E * t**2 / rho0) ** (1.0 / (j + 2.0))
    return radius if radius.ndim else float(radius)


def _check_positive(**values):
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"Sedov solution: {name} must be a positive finite number, got {value!r}")


def profile(r, t, E=1.0, rho0=1.0, gamma=5.0 / 3.0, j=3):
    """Density, velocity and pressure (rho, v, p) of the Sedov-Taylor blast at radii ``r``.

    ``r`` is an array of any shape (for j = 1 a signed distance from the plane of the explosion,
    with v carrying the sign of r; for j = 2, 3 a radius >= 0). Inside R_s the similarity
    profiles rho0 g(lambda), D lambda F(lambda), rho0 D^2 h(lambda) are evaluated from the
    integrated ODEs (see module docstring; Sedov 1959 ch. IV; Kamm & Timmes 2007); at r = R_s they
    equal the post-shock values rho0 (gamma+1)/(gamma-1), 2D/(gamma+1), 2 rho0 D^2/(gamma+1);
    for |r| > R_s the medium is undisturbed (rho0, 0, 0). Requires t > 0.
    """
    gamma, j = _check_gamma_j(gamma, j)
    _check_positive(E=E, rho0=rho0, t=float(t))
    r = np.asarray(r, dtype=float)
    if np.any(~np.isfinite(r)):
        raise ValueError("Sedov solution: radii r must be finite")
    if j > 1 and np.any(r < 0.0):
        raise ValueError("Sedov solution: radii r must be >= 0 for j = 2, 3")
    dense, centre_slopes, xi0 = _similarity_solution(gamma, j)
    radius = xi0 * (E * t**2 / rho0) ** (1.0 / (j + 2.0))
    shock_speed = 2.0 / (j + 2.0) * radius / t

    lam = np.abs(r) / radius
    inside = lam <= 1.0
    rho = np.full(r.shape, float(rho0))
    v = np.zeros(r.shape)
    p = np.zeros(r.shape)

    lam_in = lam[inside]
    with np.errstate(divide="ignore"):
        s = np.log(lam_in)                                  # -inf at the centre
    s_min = math.log(_LAMBDA_MIN)
    s_clipped = np.maximum(s, s_min)
    ln_eps, ln_g, _ = dense(s_clipped) if s.size else np.empty((3, 0))
    F, g, h = _similarity_state(s_clipped, ln_eps, ln_g, gamma)
    # centre, lambda < lambda_min: h stays at its lambda_min value, while eps ~ lambda^(k+2) and
    # g ~ lambda^k follow their asymptotic power laws
    depth = s - s_clipped                                   # 0 outside the core, <= 0 inside
    core = depth < 0.0
    if np.any(core):
        F[core] = (1.0 + np.exp(ln_eps[core] + centre_slopes[0] * depth[core])) / gamma
        g[core] = np.exp(ln_g[core] + centre_slopes[1] * depth[core])

    direction = np.sign(r[inside]) if j == 1 else 1.0
    rho[inside] = rho0 * g
    v[inside] = direction * shock_speed * lam_in * F
    p[inside] = rho0 * shock_speed**2 * h
    return rho, v, p
