"""Backward-Euler flux-limited diffusion and gas-radiation exchange over one step.

For particle i with volume V_i = m_i/rho_i, radiation energy density E_i = rho_i xi_i and
K_ij = V_i V_j (D_i + D_j) Fbar_ij / r_ij  (<= 0; D = c lambda / (kappa_R rho)),

    V_i (E_i - E_i^n) = dt sum_j K_ij (E_i - E_j) + dt m_i c kappa_P (a T_i^4 - E_i),
    u_i - u_i^n       = dt c kappa_P (E_i - a T_i^4),

all at the new time (with moving gas, V_i E_i on the left becomes V_i exp(lambda_i theta_i)
E_i, the work of the radiation pressure lambda E: :meth:`ImplicitFLD.step`).  The diffusion
term is the SPH second-derivative operator of Brookshaw (1985, Proc. ASA 6, 207) and Cleary &
Monaghan (1999, JCP 148, 227) with the sum of the two
coefficients, as Whitehouse & Bate (2004, sec. 3) and Whitehouse, Bate & Monaghan (2005) use,
on the kernel gradient averaged over h_i and h_j, so K_ij = K_ji and the operator conserves
sum m (u + xi) exactly.  The quartic a T^4(u) is linearised about the current iterate
(T = u/c_v), which eliminates u particle by particle (the role of WBM05's per-particle
quartic) and leaves a symmetric, diagonally dominant, positive-definite system for E.  Each Picard
iteration (over the linearisation, lambda and kappa) solves that system for the correction to
the current iterate, so the Krylov tolerance applies to the change and not to E itself (where
E >> rho u, an error of rtol in E would be a large error in u); the system is scaled by E
(S A S z = S r, S = diag(E)/max E), so that the Krylov norm is of each particle's relative
change.  The iteration is inexact Picard, after the forcing terms of inexact Newton methods
(Dembo, Eisenstat & Steihaug 1982, SIAM J. Numer. Anal. 19, 400): a correction the stop test
is not expected to accept (from the estimated rate) is solved only to ``forcing``
(``radiation.nonlinear.forcing``, 1e-2), below the iteration's own contraction, since what it
leaves in the iterate the next iteration removes; the correction that ends the iteration is
always solved to the Krylov ``rtol`` (a loose one the stop test accepts is finished from where
it stopped): the result agrees with that of solving every correction to ``rtol`` within
the Picard tolerance, and sum m (u + xi), which the update conserves only as far as its last
linear system is solved (the sum of that residual is the energy error), is kept as well.
The pair weights of the operators are computed once per update (:class:`PairGeometry`).
The iteration converges linearly, and it stops when the estimated distance to its fixed point (the backward-Euler
solution of the nonlinear equations) is below ``tol`` relative in both E and u: the last
relative change times min(1, r/(1 - r)) (for a contraction with rate r the error is at most
r/(1 - r) times the last change), with the rate estimated as in the nonlinear solves of
SUNDIALS' CVODE (Hindmarsh et al. 2005, ACM TOMS 31, 363): r = 1 before the second
iteration, then r = max(0.3 r, ratio of the last two changes), so that one fast step after
the large first correction does not pass for the rate; on the first iteration the error is
the change itself.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from ..kernels.shapes import kernel_fdf
from ..tree.walk import separation
from .limiter import flux_limiter
from .solver import KrylovSettings, KrylovSolver, RadiationSolveError


@njit(cache=True, inline="always")
def _dwdr(kid, radkern, cnorm, r, hinv):
    """dW/dr at separation r for smoothing length 1/hinv (0 outside the support)."""
    q = r * hinv
    if q >= radkern:
        return 0.0
    f, df = kernel_fdf(kid, q)
    h2 = hinv * hinv
    return cnorm * df * (h2 * h2)


@njit(parallel=True, cache=True)
def _pair_weights(kid, radkern, cnorm, offsets, nbrs, xyz, h, m, rho, omega, period,
                  with_coupling, grad, coupling):
    """The weights of the two SPH operators on the CSR pairs (the self pair: 0):
    grad[:, k] = m_j grad_i W_ij(h_i) / (Omega_i rho_i) and, ``with_coupling``,
    coupling[k] = V_i V_j Fbar_ij / r_ij with Fbar = (F(h_i) + F(h_j)) / 2, F = dW/dr (<= 0)."""
    n = xyz.shape[1]
    hinv = 1.0 / h
    vol = m / rho
    for i in prange(n):
        norm = 1.0 / (omega[i] * rho[i])
        for k in range(offsets[i], offsets[i + 1]):
            j = nbrs[k]
            grad[0, k] = grad[1, k] = grad[2, k] = 0.0
            if with_coupling:
                coupling[k] = 0.0
            if j == i:
                continue
            dx, dy, dz, r = separation(xyz, i, j, period)
            if r == 0.0:
                continue
            rinv = 1.0 / r
            fi = _dwdr(kid, radkern, cnorm, r, hinv[i])
            w = m[j] * fi * rinv * norm
            grad[0, k] = w * dx
            grad[1, k] = w * dy
            grad[2, k] = w * dz
            if with_coupling:
                fbar = 0.5 * (fi + _dwdr(kid, radkern, cnorm, r, hinv[j]))
                coupling[k] = (vol[i] * vol[j]) * fbar * rinv


@njit(parallel=True, cache=True)
def _gradient_norm(offsets, nbrs, grad, E, out):
    """|grad E|_i = |1/(Omega_i rho_i) sum_j m_j (E_j - E_i) grad_i W_ij(h_i)| (Price 2012,
    JCP 231, 759, eq. 79 form) on the pair weights of :func:`_pair_weights`."""
    for i in prange(offsets.shape[0] - 1):
        gx = gy = gz = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            dE = E[nbrs[k]] - E[i]
            gx += dE * grad[0, k]
            gy += dE * grad[1, k]
            gz += dE * grad[2, k]
        out[i] = np.sqrt(gx * gx + gy * gy + gz * gz)


@njit(parallel=True, cache=True)
def _assemble(offsets, nbrs, coupling, D, dt, diag, scale, values, rowsum):
    """The matrix S A S on the CSR pattern, S = diag(scale), for A with off-diagonal
    dt K_ij = dt coupling_ij (D_i + D_j) and diagonal diag_i + dt sum|K_ij|, and its row sums
    (S A S 1 = S A (S 1): with scale = E / max E, (S A E) = max E times them)."""
    for i in prange(offsets.shape[0] - 1):
        si = scale[i]
        dsum = 0.0
        total = 0.0
        kself = -1
        for k in range(offsets[i], offsets[i + 1]):
            j = nbrs[k]
            if j == i:
                kself = k
                continue
            kij = dt * coupling[k] * (D[i] + D[j])
            v = (si * scale[j]) * kij
            values[k] = v
            total += v
            dsum -= kij
        values[kself] = (si * si) * (diag[i] + dsum)
        rowsum[i] = total + values[kself]


@dataclass
class PairGeometry:
    """The pair weights of the SPH operators on one set of CSR neighbour lists at fixed
    positions and smoothing lengths (:func:`_pair_weights`): built once per update, read by
    every Picard iteration (or explicit substep), which then evaluates no kernel."""
    offsets: np.ndarray
    nbrs: np.ndarray
    grad: np.ndarray            # (3, pairs): m_j grad_i W_ij(h_i) / (Omega_i rho_i)
    coupling: np.ndarray        # (pairs,): V_i V_j Fbar_ij / r_ij; empty if not built

    def gradient_norm(self, E):
        out = np.empty(self.offsets.shape[0] - 1)
        _gradient_norm(self.offsets, self.nbrs, self.grad, E, out)
        return out

    def assemble(self, D, dt, diag, values, scale=None):
        """``values`` := the step matrix A = V + dt (exchange) + dt L(D) on the pattern, with
        ``diag`` the non-diffusive part of its diagonal, or S A S with S = diag(``scale``);
        returns the row sums of what it wrote (:func:`_assemble`)."""
        if self.coupling.shape[0] != self.nbrs.shape[0]:
            raise ValueError("PairGeometry built without the diffusion coupling")
        n = self.offsets.shape[0] - 1
        rowsum = np.empty(n)
        _assemble(self.offsets, self.nbrs, self.coupling, D, float(dt), diag,
                  np.ones(n) if scale is None else scale, values, rowsum)
        return rowsum


@njit(parallel=True, cache=True)
def _residual(offsets, cols, values, x, rhs, out):
    """out = rhs - A x for the CSR matrix A."""
    for i in prange(rhs.shape[0]):
        s = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            s += values[k] * x[cols[k]]
        out[i] = rhs[i] - s


@dataclass
class RadiationStepReport:
    """What one implicit radiation update did (written to the .ev file per step)."""
    picard_iterations: int = 0
    krylov_iterations: list = field(default_factory=list)
    residual: float = 0.0           # the last Krylov solve's final residual norm
    change: float = 0.0             # the last Picard iteration's relative change
    error: float = 0.0              # its estimated distance to the fixed point (stop test)
    work: float = 0.0               # energy the work of the radiation pressure took from E
    changes: list = field(default_factory=list)    # the relative change of each iteration


class ImplicitFLD:
    """The implicit radiation update of :mod:`starsph.radiation` for ideal gas u = c_v T.

    ``a_rad``, ``c_light``, ``c_v`` and the opacity must be in one consistent unit system.
    """

    def __init__(self, opacity, c_v: float, a_rad: float, c_light: float, kernel_info,
                 solver: KrylovSettings = KrylovSettings(), tol: float = 1e-8,
                 max_iterations: int = 50, forcing: float = 0.0):
        if not (c_v > 0 and a_rad > 0 and c_light > 0):
            raise ValueError("radiation: c_v, a_rad and c_light must be positive")
        if not (0.0 < tol < 1.0):
            raise ValueError(f"radiation.tol must lie in (0, 1), got {tol!r}")
        self.opacity, self.c_v, self.a, self.c = opacity, float(c_v), float(a_rad), float(c_light)
        self.kid, self.radkern, self.cnorm = kernel_info.kid, kernel_info.radkern, kernel_info.cnorm
        if not (0.0 <= forcing < 1.0):
            raise ValueError(f"radiation.nonlinear.forcing must lie in [0, 1), got {forcing!r}")
        self.solver, self.tol, self.max_iterations = solver, float(tol), int(max_iterations)
        self.forcing = float(forcing)

    def geometry(self, offsets, nbrs, xyz, h, m, rho, omega, period, coupling=True):
        """The :class:`PairGeometry` of these lists (``coupling``: also the diffusion's)."""
        pairs = nbrs.shape[0]
        grad = np.empty((3, pairs))
        kbar = np.empty(pairs if coupling else 0)
        _pair_weights(self.kid, self.radkern, self.cnorm, offsets, nbrs, xyz, h, m, rho, omega,
                      np.asarray(period, np.float64), bool(coupling), grad, kbar)
        return PairGeometry(offsets, nbrs, grad, kbar)

    def limiter(self, geometry, rho, E, T, kappa_R=None):
        """``(lambda, kappa_R rho)``: the flux limiter lambda(R), R = |grad E| / (kappa_R rho E),
        and the Rosseland absorption coefficient (``kappa_R``: the Rosseland mean at (rho, T),
        if known)."""
        kr_rho = (self.opacity.rosseland(rho, T) if kappa_R is None else kappa_R) * rho
        return flux_limiter(geometry.gradient_norm(E) / (kr_rho * E)), kr_rho

    @staticmethod
    def _advance(x, E_k, u_k, u_n, aT4, g, rate_cdt, rate, changes):
        """The iterate after the correction ``x`` of E: ``(E, u, change, rate,
        error)``, with u from the linearised exchange (``rate_cdt`` = dt c kappa_P) and the
        stop test's estimated error (module docstring)."""
        E_new = E_k + x
        u_new = (u_n + rate_cdt * (E_new - aT4) + g * u_k) / (1.0 + g)
        u_new = np.maximum(u_new, 0.1 * u_k)        # a far-off iterate cannot go negative
        change = max(np.max(np.abs(E_new - E_k) / np.abs(E_new)),
                     np.max(np.abs(u_new - u_k) / u_new))
        error = change
        if changes:                             # the damped rate estimate (docstring)
            rate = max(0.3 * rate, change / changes[-1])
            if rate < 1.0:
                error = change * min(1.0, rate / (1.0 - rate))
        return E_new, u_new, change, rate, error

    def step(self, dt, offsets, nbrs, xyz, h, m, rho, omega, u, xi, period, fixed=None,
             theta=None):
        """Advance u and xi = E/rho by dt at fixed positions and density; returns
        ``(u, xi, report)``.  Raises :class:`RadiationSolveError` if PETSc or the Picard
        iteration does not converge (the caller keeps its last good state).

        ``theta`` (per particle; None = static gas) is the integral of div v over the interval,
        for the work of the radiation pressure p = lambda E (:mod:`.pressure`): the row of
        particle i becomes V_i (exp(lambda_i theta_i) E_i - E_i^n) = ..., the exact propagator
        of dE/dt = -lambda E div v over the interval (E ~ rho^(4/3) where lambda = 1/3) on the
        diagonal, which stays positive under any compression.  ``report.work`` is the energy
        that term took from the radiation, sum_i V_i (exp(lambda_i theta_i) - 1) E_i, the
        fixed rows included: there the boundary, which holds E, supplies what the force of their
        pressure gave the gas.

        ``fixed`` (boolean, per particle; None = none) marks boundary particles whose E stays
        at its value in ``xi``: their rows become identity rows with zero correction, and
        their columns are dropped from the other rows (they multiply a zero correction), so
        the matrix stays symmetric; their gas still exchanges energy with that E."""
        period = np.asarray(period, np.float64)
        if fixed is not None:
            fixed = np.asarray(fixed, np.bool_)
            if not np.any(fixed):
                fixed = None
            else:
                n = m.shape[0]
                rows = np.repeat(np.arange(n), np.diff(offsets))
                drop = fixed[rows] | fixed[nbrs]
                fixed_diag = fixed[rows] & (nbrs == rows)
        a, c, cv = self.a, self.c, self.c_v
        vol = m / rho
        E_n, u_n = rho * xi, np.asarray(u, np.float64)
        E_k, u_k = E_n.copy(), u_n.copy()
        report = RadiationStepReport()
        geometry = self.geometry(offsets, nbrs, xyz, h, m, rho, omega, period)
        krylov = KrylovSolver(offsets, nbrs, self.solver)   # one pattern for every iteration
        scaled = krylov.values                  # assembled in place: PETSc reads this array
        one_mean = type(self.opacity).planck is type(self.opacity).rosseland
        rate = 1.0
        for it in range(1, self.max_iterations + 1):
            T_k = u_k / cv
            kp = self.opacity.planck(rho, T_k)
            lam, kr_rho = self.limiter(geometry, rho, E_k, T_k, kp if one_mean else None)
            D = c * lam / kr_rho
            aT4 = a * T_k ** 4
            g = dt * c * kp * 4.0 * aT4 / (T_k * cv)        # d(exchange)/du * dt
            inertia = vol                                   # the coefficient of E_i: V_i
            if theta is not None:                # (exp(lambda_i theta_i) with the work term)
                work = vol * np.expm1(lam * theta)
                inertia = vol + work
            diag = inertia + dt * m * c * kp / (1.0 + g)
            rhs = vol * E_n + (dt * m * c * kp * aT4 + m * g * (u_n - u_k)) / (1.0 + g)
            # the correction x = S z to E_k, solved as (S A S) z = S (rhs - A E_k) with
            # S = diag(E_k) / max E_k: the Krylov norm then measures the change of each
            # particle's E relative to that E (the normalisation keeps S A S in range), and
            # S A E_k = max E_k (S A S) 1, the row sums of the assembly
            E_max = np.max(E_k)
            scale = E_k / E_max
            rhs_z = scale * rhs - E_max * geometry.assemble(D, dt, diag, scaled, scale)
            if fixed is not None:                # boundary rows: zero correction
                scaled[drop] = 0.0
                scaled[fixed_diag] = 1.0
                rhs_z[fixed] = 0.0
            # inexact Picard (docstring): the correction is solved loosely unless the stop
            # test is expected to accept it; one it accepts is always solved fully, with a
            # preconditioner of its own matrix (a kept one is stale by then: 8000-particle
            # cloud, 42 CG iterations against 17)
            expected = (math.inf if rate >= 1.0 else
                        rate * report.changes[-1] * min(1.0, rate / (1.0 - rate)))
            loose = self.forcing > self.solver.rtol and expected >= self.tol
            sol = krylov.solve(scaled, rhs_z, rtol=self.forcing if loose else self.solver.rtol,
                               fresh=not loose)
            iterations = sol.iterations
            E_new, u_new, change, new_rate, error = self._advance(
                scale * sol.x, E_k, u_k, u_n, aT4, g, dt * c * kp, rate, report.changes)
            if loose and error < self.tol:           # accepted: finish this solve, from it
                sol = krylov.solve(scaled, rhs_z, x0=sol.x, rtol=self.solver.rtol, fresh=True)
                iterations += sol.iterations
                E_new, u_new, change, new_rate, error = self._advance(
                    scale * sol.x, E_k, u_k, u_n, aT4, g, dt * c * kp, rate, report.changes)
            report.krylov_iterations.append(iterations)
            report.residual = sol.residual
            E_k, u_k, rate = E_new, u_new, new_rate
            report.picard_iterations, report.change = it, float(change)
            report.error = float(error)
            report.changes.append(float(change))
            if error < self.tol:
                break
        else:
            krylov.close()
            raise RadiationSolveError(
                f"radiation: the Picard iteration did not converge in {self.max_iterations} "
                f"iterations (relative change {report.change:.3e}, estimated error "
                f"{report.error:.3e} > tol {self.tol:.1e}); raise "
                "radiation.max_iterations or shorten the timestep")
        krylov.close()
        if np.any(E_k <= 0.0) or not np.all(np.isfinite(E_k)):
            raise RadiationSolveError("radiation: the implicit solve gave a non-positive or "
                                      "non-finite radiation energy")
        if theta is not None:
            report.work = float(np.sum(work * E_k))
        return u_k, E_k / rho, report
