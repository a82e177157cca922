"""Density, smoothing length and velocity gradients in one fused neighbour pass.

rho_a = sum_b m_b W(r_ab, h_a) with h_a = hfact (m_a/rho_a)^(1/3), solved per particle by
Newton-Raphson on F(h) = sum_b m_b W_ab(h) - m_a (hfact/h)^3 (Price & Monaghan 2004b, 2007;
Price 2012, JCP 231, 759, eqs. 10-13), with the grad-h term
Omega_a = 1 + h_a/(3 rho_a) sum_b m_b dW_ab(h_a)/dh_a.
The same pass gives the SPH velocity gradient
(grad v)_a = 1/(Omega_a rho_a) sum_b m_b (v_b - v_a) (x) grad_a W_ab(h_a)  (Price 2012 eq. 79),
hence div v and curl v, and d(div v)/dt = div a - (grad v):(grad v)^T used by the
Cullen & Dehnen (2010) switch (Price et al. 2018, PASA 35, e031, eq. 44).
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from .kernels.shapes import kernel_fdf
from .tree.walk import collect_candidates, gather_within, pair_scratch

MAX_ITER = 100


@njit(cache=True)
def _sums(i, hi, cand, ncand, kid, radkern, cnorm, xyz, vxyz, axyz, m, period, out, sel, sep):
    """Neighbour sums for particle i at smoothing length hi; fills ``out`` (13 numbers).
    ``sel``, ``sep``: scratch for :func:`starsph.tree.walk.gather_within`."""
    vxi, vyi, vzi = vxyz[0, i], vxyz[1, i], vxyz[2, i]
    axi, ayi, azi = axyz[0, i], axyz[1, i], axyz[2, i]
    hinv = 1.0 / hi
    rho = 0.0
    drhodh = 0.0
    g00 = g01 = g02 = g10 = g11 = g12 = g20 = g21 = g22 = 0.0
    diva = 0.0
    nneigh = gather_within(i, (radkern * hi) ** 2, cand, ncand, xyz, period, sel, sep)
    for c in range(nneigh):
        j = sel[c]
        dx, dy, dz, r2 = sep[0, c], sep[1, c], sep[2, c], sep[3, c]
        r = np.sqrt(r2)
        q = r * hinv
        f, df = kernel_fdf(kid, q)
        mj = m[j]
        rho += mj * f
        drhodh -= mj * (3.0 * f + q * df)
        if r > 0.0:
            fr = mj * df / r                  # m_j (dW/dq)/r, scaled below by C/h^4
            ex, ey, ez = fr * dx, fr * dy, fr * dz
            dvx, dvy, dvz = vxyz[0, j] - vxi, vxyz[1, j] - vyi, vxyz[2, j] - vzi
            g00 += dvx * ex
            g01 += dvx * ey
            g02 += dvx * ez
            g10 += dvy * ex
            g11 += dvy * ey
            g12 += dvy * ez
            g20 += dvz * ex
            g21 += dvz * ey
            g22 += dvz * ez
            diva += (axyz[0, j] - axi) * ex + (axyz[1, j] - ayi) * ey + (axyz[2, j] - azi) * ez
    norm3 = cnorm * hinv * hinv * hinv
    out[0] = rho * norm3
    out[1] = drhodh * norm3 * hinv
    s = norm3 * hinv
    out[2], out[3], out[4] = g00 * s, g01 * s, g02 * s
    out[5], out[6], out[7] = g10 * s, g11 * s, g12 * s
    out[8], out[9], out[10] = g20 * s, g21 * s, g22 * s
    out[11] = diva * s
    out[12] = nneigh


@njit(parallel=True, cache=True)
def density_pass(kern, hfact, tol, hmax_allowed, tree, gas, period, active, ddivvdt, nneigh):
    """Solve h and rho for every ``active`` particle; returns the number that failed.

    ``kern`` is a :class:`starsph.tree.groups.KernelArgs`, ``tree`` the :class:`Tree` over
    ``gas`` (:class:`starsph.tree.groups.Gas`: reads xyz, vxyz, axyz, m; writes h, rho,
    omega, divv, curlv).  ``gas.h`` holds the initial guesses on entry and the solution on
    exit; inactive particles (individual timesteps) keep their values.
    """
    kid, radkern, cnorm = kern.kid, kern.radkern, kern.cnorm
    start, end, right, skip = tree.start, tree.end, tree.right, tree.skip
    bmin, bmax, hmax, leaves = tree.bmin, tree.bmax, tree.hmax, tree.leaves
    xyz, vxyz, axyz, m, h = gas.xyz, gas.vxyz, gas.axyz, gas.m, gas.h
    rho, omega, divv, curlv = gas.rho, gas.omega, gas.divv, gas.curlv
    nfail = 0
    for k in prange(leaves.shape[0]):
        leaf = leaves[k]
        s, e = start[leaf], end[leaf]
        buf = np.empty(1024, np.int64)
        out = np.empty(13)
        sel = np.empty(0, np.int64)
        sep = np.empty((4, 0))
        done = np.zeros(e - s, np.bool_)
        hsearch = 0.0
        for i in range(s, e):
            done[i - s] = not active[i]
            if active[i]:
                hsearch = max(hsearch, h[i])
        if hsearch == 0.0:
            continue
        failed = 0
        for attempt in range(MAX_ITER):
            buf, ncand = collect_candidates(leaf, radkern * hsearch, False, radkern, start, end,
                                            right, skip, bmin, bmax, hmax, xyz, h, period, buf)
            sel, sep = pair_scratch(sel, sep, ncand)
            hneed = 0.0
            for i in range(s, e):
                if done[i - s]:
                    continue
                hi = h[i]
                rhoh_coef = m[i] * hfact ** 3
                for it in range(MAX_ITER):
                    _sums(i, hi, buf, ncand, kid, radkern, cnorm, xyz, vxyz, axyz, m, period, out,
                          sel, sep)
                    rhoh = rhoh_coef / hi ** 3
                    func = out[0] - rhoh
                    dfunc = out[1] + 3.0 * rhoh / hi      # = 3 rhoh Omega / h
                    if not (dfunc > 0.0):
                        # Omega <= 0 (h far too large: sum >> rhoh): the Newton step would run
                        # away to h -> inf; take it with Omega = 1 instead (as Phantom does)
                        dfunc = 3.0 * rhoh / hi
                    hnew = hi - func / dfunc
                    if not (hnew > 0.7 * hi):       # safeguard the Newton step
                        hnew = 0.7 * hi
                    elif hnew > 1.4 * hi:
                        hnew = 1.4 * hi
                    if abs(hnew - hi) < tol * hi:
                        h[i] = hi
                        rho[i] = rhoh
                        om = 1.0 + hi * out[1] / (3.0 * rhoh)
                        omega[i] = om
                        inv = 1.0 / (om * rhoh)
                        g00, g01, g02 = out[2] * inv, out[3] * inv, out[4] * inv
                        g10, g11, g12 = out[5] * inv, out[6] * inv, out[7] * inv
                        g20, g21, g22 = out[8] * inv, out[9] * inv, out[10] * inv
                        divv[i] = g00 + g11 + g22
                        curlv[0, i] = g21 - g12
                        curlv[1, i] = g02 - g20
                        curlv[2, i] = g10 - g01
                        ddivvdt[i] = out[11] * inv - (g00 * g00 + g11 * g11 + g22 * g22
                                                      + 2.0 * (g01 * g10 + g02 * g20 + g12 * g21))
                        nneigh[i] = int(out[12])
                        done[i - s] = True
                        break
                    hi = hnew
                    if hi > hsearch or hi > hmax_allowed:
                        break
                if not done[i - s]:
                    h[i] = min(hi, hmax_allowed)
                    if hi > hmax_allowed:
                        failed += 1
                        done[i - s] = True
                    hneed = max(hneed, h[i])
            if hneed == 0.0:
                break
            hsearch = max(hsearch, 1.2 * hneed)
        for i in range(s, e):
            if not done[i - s]:
                failed += 1
        nfail += failed
    return nfail
