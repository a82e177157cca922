"""Hydrodynamic forces with grad-h terms, artificial viscosity and conductivity.

Momentum and energy equations of Price et al. (2018, PASA 35, e031) eqs. 34-42
(Springel & Hernquist 2002; Monaghan 2002; Price 2012 eqs. 92-96), in the pairwise form

  dv_a/dt = -sum_b m_b [ (P_a + q^a_ab)/(Omega_a rho_a^2) F_ab(h_a)
                        + (P_b + q^b_ab)/(Omega_b rho_b^2) F_ab(h_b) ] rhat_ab
  du_a/dt =  sum_b m_b (P_a + q^a_ab)/(Omega_a rho_a^2) (v_ab . rhat_ab) F_ab(h_a)
            + sum_b m_b alpha_u v_sig,u (u_a - u_b) [F_ab(h_a)/(Omega_a rho_a) + F_ab(h_b)/(Omega_b rho_b)]/2

with grad_a W_ab(h) = F_ab(h) rhat_ab, the viscous pressure q^a_ab = -rho_a v_sig,a (v_ab.rhat)/2
for approaching pairs (v_sig,a = alpha_a c_a + beta |v_ab.rhat|, Monaghan 1997) and the
conductivity signal speed v_sig,u = sqrt(|P_a - P_b|/rho_ab) (Price 2008) or |v_ab.rhat|
(Wadsley et al. 2008).  Each pair term is antisymmetric, so momentum and angular momentum are
conserved to round-off and sum m (v.a + du/dt) = 0 pairwise.  The loop also returns the
Courant and force timestep of every particle (Price et al. 2018 eqs. 71-73).
"""
import numpy as np
from numba import njit, prange

from ..kernels.shapes import kernel_fdf
from ..tree.walk import collect_candidates, min_image

SIGNAL_PRESSURE, SIGNAL_VELOCITY = 0, 1


@njit(parallel=True, cache=True)
def force_pass(kid, radkern, cnorm, beta, alpha_u, cond_signal, evolve_u, c_cour, c_force,
               start, end, right, skip, bmin, bmax, hmax, leaves,
               xyz, vxyz, u, m, h, rho, omega, pressure, cs, alpha, period,
               axyz, dudt, dt_particle):
    for k in prange(leaves.shape[0]):
        leaf = leaves[k]
        s, e = start[leaf], end[leaf]
        buf = np.empty(1024, np.int64)
        hleaf = 0.0
        for i in range(s, e):
            hleaf = max(hleaf, h[i])
        buf, ncand = collect_candidates(leaf, radkern * hleaf, True, radkern, start, end, right,
                                        skip, bmin, bmax, hmax, xyz, h, period, buf)
        p0, p1, p2 = period[0], period[1], period[2]
        for i in range(s, e):
            xi, yi, zi = xyz[0, i], xyz[1, i], xyz[2, i]
            vxi, vyi, vzi = vxyz[0, i], vxyz[1, i], vxyz[2, i]
            hi = h[i]
            hi_inv = 1.0 / hi
            rlim2_i = (radkern * hi) ** 2
            rhoi = rho[i]
            ci = cs[i]
            alphai = alpha[i]
            pro_i = pressure[i] / (omega[i] * rhoi * rhoi)
            cond_i = 1.0 / (omega[i] * rhoi)
            norm_i = cnorm * hi_inv ** 4
            ax = ay = az = 0.0
            du = 0.0
            vsig_max = ci
            for c in range(ncand):
                j = buf[c]
                if j == i:
                    continue
                dx = min_image(xi - xyz[0, j], p0)
                dy = min_image(yi - xyz[1, j], p1)
                dz = min_image(zi - xyz[2, j], p2)
                r2 = dx * dx + dy * dy + dz * dz
                hj = h[j]
                rlim2_j = (radkern * hj) ** 2
                if r2 >= rlim2_i and r2 >= rlim2_j:
                    continue
                r = np.sqrt(r2)
                rinv = 1.0 / r
                rx, ry, rz = dx * rinv, dy * rinv, dz * rinv
                if r2 < rlim2_i:
                    _, dfi = kernel_fdf(kid, r * hi_inv)
                    fi = norm_i * dfi
                else:
                    fi = 0.0
                if r2 < rlim2_j:
                    hj_inv = 1.0 / hj
                    _, dfj = kernel_fdf(kid, r * hj_inv)
                    fj = cnorm * hj_inv ** 4 * dfj
                else:
                    fj = 0.0
                vdotr = (vxi - vxyz[0, j]) * rx + (vyi - vxyz[1, j]) * ry + (vzi - vxyz[2, j]) * rz
                rhoj = rho[j]
                cj = cs[j]
                pro_j = pressure[j] / (omega[j] * rhoj * rhoj)
                qterm_i = 0.0
                qterm_j = 0.0
                if vdotr < 0.0:
                    vsig_i = alphai * ci - beta * vdotr
                    vsig_j = alpha[j] * cj - beta * vdotr
                    qterm_i = -0.5 * vsig_i * vdotr / (omega[i] * rhoi)     # q^a/(Omega rho^2)
                    qterm_j = -0.5 * vsig_j * vdotr / (omega[j] * rhoj)
                mj = m[j]
                fterm = mj * ((pro_i + qterm_i) * fi + (pro_j + qterm_j) * fj)
                ax -= fterm * rx
                ay -= fterm * ry
                az -= fterm * rz
                if evolve_u:
                    du += mj * (pro_i + qterm_i) * vdotr * fi
                    if alpha_u > 0.0:
                        if cond_signal == SIGNAL_PRESSURE:
                            vsig_u = np.sqrt(abs(pressure[i] - pressure[j]) / (0.5 * (rhoi + rhoj)))
                        else:
                            vsig_u = abs(vdotr)
                        du += mj * alpha_u * vsig_u * (u[i] - u[j]) * 0.5 * (
                            fi * cond_i + fj / (omega[j] * rhoj))
                vsig_max = max(vsig_max, max(ci, cj) - beta * min(vdotr, 0.0))
            axyz[0, i], axyz[1, i], axyz[2, i] = ax, ay, az
            dudt[i] = du
            dt_c = c_cour * hi / vsig_max if vsig_max > 0.0 else np.inf
            amag = np.sqrt(ax * ax + ay * ay + az * az)
            dt_f = c_force * np.sqrt(hi / amag) if amag > 0.0 else np.inf
            dt_particle[i] = min(dt_c, dt_f)
