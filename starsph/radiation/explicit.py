"""Explicit flux-limited diffusion: ``radiation.mode: explicit``.

The same equations and SPH operator as the implicit update (:mod:`.implicit`), with the
diffusion integrated forward in time (the explicit scheme of Whitehouse & Bate 2004, MNRAS
350, 1078, sec. 3.1) by substeps inside each hydro step or block:

    V_i dE_i/dt = sum_j K_ij (E_i - E_j)                 (forward Euler),

then, over the same substep, the gas-radiation exchange of each particle by backward Euler,

    E_i' = E_i - dt' rho_i c kappa_P (E_i' - a T_i'^4),   u_i' = u_i + dt' c kappa_P (E_i' - a T_i'^4),

a quartic in T_i' (Whitehouse, Bate & Monaghan 2005, MNRAS 364, 1367, eq. 22), solved by
Newton's method: the exchange is stiff (its rate c kappa_P rho exceeds the diffusion rate by
(kappa rho h)^2 in thick gas) and local, so it needs no global solve and no shorter step.
lambda, kappa and the coefficients are re-evaluated every substep.  A substep is ``safety``
times 2 / s with s = max_i 2 sum_j |K_ij| / V_i, which bounds the spectral radius of the
diffusion operator (Gershgorin), so forward Euler is stable and, for safety <= 1/2, keeps E
positive.  Each substep conserves sum m (u + xi) to round-off (K_ij = K_ji, and the exchange
moves energy between u and E of one particle).  The substep is the diffusion time of a
smoothing length, ~ kappa rho h^2 / c: the scheme is for comparison runs on test problems,
not for clouds (``max_substeps`` stops a run that would need more).
"""
from __future__ import annotations

import numpy as np

from .implicit import ImplicitFLD, RadiationStepReport, _residual
from .solver import RadiationSolveError


class ExplicitFLD(ImplicitFLD):
    """Forward-Euler substeps of FLD and exchange (module docstring), with the implicit
    update's limiter and operator; ``step`` has :meth:`ImplicitFLD.step`'s arguments and
    results (``report.picard_iterations`` counts the substeps, no Krylov solve is made)."""

    def __init__(self, opacity, c_v: float, a_rad: float, c_light: float, kernel_info,
                 safety: float = 0.5, max_substeps: int = 100_000):
        super().__init__(opacity, c_v, a_rad, c_light, kernel_info)
        if not (0.0 < safety <= 1.0):
            raise ValueError(f"radiation.explicit.safety must lie in (0, 1], got {safety!r}")
        if int(max_substeps) < 1:
            raise ValueError(f"radiation.explicit.max_substeps must be >= 1, got {max_substeps!r}")
        self.safety, self.max_substeps = float(safety), int(max_substeps)

    def step(self, dt, offsets, nbrs, xyz, h, m, rho, omega, u, xi, period, fixed=None,
             theta=None):
        """Advance u and xi = E/rho by dt in substeps; ``theta`` (the integral of div v over
        the step) applies the work of the radiation pressure lambda E as exp(-lambda theta
        dt_sub / dt) per substep (the exact propagator of dE/dt = -lambda E div v at constant
        div v), booked in ``report.work``; ``fixed`` rows keep their E (:meth:`ImplicitFLD.step`)."""
        period = np.asarray(period, np.float64)
        n = m.shape[0]
        fixed = None if fixed is None or not np.any(fixed) else np.asarray(fixed, np.bool_)
        rows = np.repeat(np.arange(n), np.diff(offsets))
        diagonal = np.flatnonzero(nbrs == rows)             # one self entry per row
        if diagonal.shape[0] != n:
            raise ValueError("radiation: each neighbour list must hold the particle itself")
        c, cv = self.c, self.c_v
        vol = m / rho
        E, u = rho * np.asarray(xi, np.float64), np.array(u, np.float64)
        values, flux = np.empty(nbrs.shape[0]), np.empty(n)
        geometry = self.geometry(offsets, nbrs, xyz, h, m, rho, omega, period)
        zero = np.zeros(n)
        report = RadiationStepReport()
        done, work = 0.0, 0.0
        while done < dt:
            if report.picard_iterations == self.max_substeps:
                raise RadiationSolveError(
                    f"radiation: the explicit update needs more than radiation.explicit."
                    f"max_substeps = {self.max_substeps} substeps of {sub:.3e} for the step "
                    f"of {dt:.3e} (the diffusion time of a smoothing length, kappa rho h^2/c): "
                    "use radiation.mode implicit, or raise radiation.explicit.max_substeps")
            T = u / cv
            kp = self.opacity.planck(rho, T)
            lam, kr_rho = self.limiter(geometry, rho, E, T)
            geometry.assemble(c * lam / kr_rho, 1.0, zero, values)   # diagonal: sum|K_ij|
            _residual(offsets, nbrs, values, E, zero, flux)       # sum_j K_ij (E_i - E_j)
            bound = float(np.max(2.0 * values[diagonal] / vol))
            sub = dt - done if bound == 0.0 else min(2.0 * self.safety / bound, dt - done)
            if done + sub >= dt * (1.0 - 1e-12):                 # the last substep ends at dt
                sub = dt - done
            E_new = E + sub * flux / vol
            u, E_new = self._exchange(sub, rho, kp, u, E_new)
            if theta is not None:
                keep = np.exp(-lam * theta * (sub / dt))
                work += float(np.sum(vol * E_new * (1.0 - keep)))
                E_new = E_new * keep
            if fixed is not None:
                E_new[fixed] = E[fixed]
            E = E_new
            done = dt if sub == dt - done else done + sub
            report.picard_iterations += 1
        if np.any(E <= 0.0) or not np.all(np.isfinite(E)) or np.any(u <= 0.0):
            raise RadiationSolveError("radiation: the explicit update gave a non-positive or "
                                      "non-finite radiation or gas energy (lower "
                                      "radiation.explicit.safety)")
        report.work = work
        return u, E / rho, report

    def _exchange(self, dt, rho, kp, u, E):
        """Backward Euler of the exchange of each particle over dt (module docstring), at
        kappa_P of the substep's start: Newton on the new u of
        f(u') = u' - u - dt c kappa_P (E + rho (u - u') - a (u'/c_v)^4), which increases
        monotonically, from u' = u; returns (u', E + rho (u - u'))."""
        a, c, cv = self.a, self.c, self.c_v
        rate = dt * c * kp
        total = E + rho * u                       # rho u + E, which the exchange keeps
        v = u.copy()
        for _ in range(100):
            f = v - u - rate * (total - rho * v - a * (v / cv) ** 4)
            df = 1.0 + rate * (rho + 4.0 * a * v ** 3 / cv ** 4)
            v_new = np.maximum(v - f / df, 0.5 * v)
            if np.max(np.abs(v_new - v) / v_new) < 1e-13:
                v = v_new
                break
            v = v_new
        else:
            raise RadiationSolveError("radiation: the explicit update's exchange (Newton on "
                                      "each particle's quartic) did not converge")
        return v, total - rho * v
