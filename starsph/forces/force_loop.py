"""The fused force loop: hydrodynamics, artificial dissipation, SPMHD and divergence cleaning.

One neighbour pass per particle gives every time derivative (Price et al. 2018, PASA 35, e031,
sections 2.3, 2.10).  With grad_a W_ab(h) = F_ab(h) rhat_ab, 1/(Omega rho^2) written o_a:

hydro, with the viscous pressure q^a_ab = -rho_a v_sig,a (v_ab.rhat)/2 for approaching pairs
(v_sig,a = alpha_a c_a + beta |v_ab.rhat|, Monaghan 1997; PASA eqs. 34-42):
  dv_a/dt = -sum_b m_b [(P_a + q^a) o_a F_ab(h_a) + (P_b + q^b) o_b F_ab(h_b)] rhat_ab
  du_a/dt =  sum_b m_b (P_a + q^a) o_a (v_ab.rhat) F_ab(h_a) + conductivity
with v_sig,u = sqrt(|P_a - P_b|/rho_ab) (Price 2008) or |v_ab.rhat| (Wadsley et al. 2008);

ideal SPMHD (Price & Monaghan 2005; Price 2012, JCP 231, 759, eqs. 120-131), mu_0 = 1:
  dv_a/dt += sum_b m_b [(B_a B_a.rhat - B_a^2 rhat/2) o_a F_ab(h_a) + (a <-> b, h_b)]
             - fhat_a B_a sum_b m_b [B_a.rhat o_a F_ab(h_a) + B_b.rhat o_b F_ab(h_b)]
the last term being the Borve et al. (2001) tensile-instability correction, applied in full for
plasma beta < 2, ramped to zero between beta = 2 and 10 (as in Phantom), or always/never.  It
is not a pair force, so it does not conserve momentum (Price 2012 section 4.3.3): its net
sum_a m_a f_a is removed by the caller as one uniform acceleration (see
:class:`starsph.mhd.stages.BorveMomentum`);
  d(B/rho)_a/dt = -o_a sum_b m_b v_ab (B_a.rhat) F_ab(h_a)
                  - sum_b m_b [psi_a o_a F_ab(h_a) + psi_b o_b F_ab(h_b)] rhat_ab
                  + sum_b m_b (alpha_B v_sig,B / 2) (B_a - B_b) Fbar_ab,
  Fbar_ab = [o_a F_ab(h_a) + o_b F_ab(h_b)]/2,  v_sig,B = |v_ab x rhat_ab| (Price et al. 2018),
  du_a/dt += -sum_b m_b (alpha_B v_sig,B / 4) |B_a - B_b|^2 Fbar_ab  (resistive heating),
constrained hyperbolic/parabolic cleaning evolving psi/c_h (Tricco & Price 2012; Tricco, Price
& Bate 2016, eq. 8), psi = c_h (psi/c_h), c_h = f_clean sqrt(c_s^2 + v_A^2) + f_comp h max(0, -div v)
(the second term lets the cleaning outrun compression, which amplifies div B; docs/physics.md),
or, where larger, the per-particle floor ``MHDArrays.chfloor`` (the sink-infall floor of
:mod:`starsph.mhd.infall`; empty = none):
  d(psi/c_h)_a/dt = -c_h (div B)_a - (psi/c_h)_a sigma c_h / h_a - (psi/c_h)_a (div v)_a / 2,
  (div B)_a = (1/(Omega_a rho_a)) sum_b m_b (B_b - B_a).rhat F_ab(h_a)   (difference operator,
the conjugate of the symmetric grad psi above, so that cleaning conserves E_mag + E_psi).
The viscosity and Courant signal speeds use the fast speed sqrt(c_s^2 + v_A^2), and the Courant
condition includes c_h.  With self-gravity the grad-softening term of Price & Monaghan (2007,
eqs. 25-27), -sum_b m_b [zeta_a/(2 Omega_a) grad W_ab(h_a) + zeta_b/(2 Omega_b) grad W_ab(h_b)],
rides on the pressure term (it does no thermodynamic work, so not in du/dt).  The accelerations
are added to ``axyz`` (which holds the gravity, or zero), and each particle's own timestep
(Courant and force, PASA eqs. 71-73) uses the total.
"""
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from ..kernels.shapes import kernel_fdf
from ..tree.walk import collect_candidates, min_image

SIGNAL_PRESSURE, SIGNAL_VELOCITY = 0, 1
TENSILE_NONE, TENSILE_ALWAYS, TENSILE_BETA_RAMP = 0, 1, 2

# slots of the MHD parameter array
MHD_ALPHA_B, MHD_SIGMA, MHD_OVERCLEAN, MHD_TENSILE, MHD_COMPRESSION = 0, 1, 2, 3, 4
MHD_NPAR = 5


@njit(cache=True, inline="always")
def tensile_fraction(mode, pressure, b2):
    """Fraction of the Borve correction applied at plasma beta = 2P/B^2."""
    if mode == TENSILE_ALWAYS:
        return 1.0
    if mode == TENSILE_NONE or b2 <= 0.0:
        return 0.0
    beta = 2.0 * pressure / b2
    if beta < 2.0:
        return 1.0
    if beta < 10.0:
        return (10.0 - beta) / 8.0
    return 0.0


@njit(cache=True, inline="always")
def cleaning_speed(overclean, compression, fast, h, divv, floor=0.0):
    """c_h = max(f_clean v_fast + f_comp h max(0, -div v), floor); zero when cleaning is off
    (f_clean = 0).  ``floor`` is the particle's sink-infall floor (:mod:`starsph.mhd.infall`)."""
    if overclean <= 0.0:
        return 0.0
    return max(overclean * fast + compression * h * max(-divv, 0.0), floor)


class ForceParams(NamedTuple):
    """The scalar parameters of :func:`force_pass` (PASA eqs. 34-42, 71-73)."""

    beta: float            # viscosity beta
    alpha_u: float         # conductivity alpha_u (0: off)
    cond_signal: int       # SIGNAL_PRESSURE or SIGNAL_VELOCITY
    evolve_u: bool         # compute du/dt
    c_cour: float
    c_force: float


class MHDArrays(NamedTuple):
    """The MHD inputs and outputs of :func:`force_pass`; without ``on`` the arrays may be
    empty (:meth:`off`) and are not touched."""

    on: bool
    par: np.ndarray        # the MHD_* slots
    B: np.ndarray          # (3, N) total field
    psi: np.ndarray        # psi/c_h
    dBevoldt: np.ndarray   # (3, N) d(B/rho)/dt
    dpsidt: np.ndarray     # d(psi/c_h)/dt
    divB: np.ndarray
    curlB: np.ndarray      # (3, N)
    borve: np.ndarray      # (3, N) or (3, 0): each particle's Borve acceleration
    chfloor: np.ndarray    # (N,) or (0,): a lower bound on each particle's c_h

    @classmethod
    def off(cls) -> "MHDArrays":
        e3, e = np.zeros((3, 0)), np.zeros(0)
        return cls(False, np.zeros(MHD_NPAR), e3, e, e3, e, e, e3, e3, e)


@njit(parallel=True, cache=True)
def force_pass(kern, par, tree, gas, mhd_arrays, selfgrav, zeta, period, active, ibin,
               dt_particle, ibin_neigh):
    """All derivatives of the ``active`` particles, added to ``gas.axyz``.

    ``kern`` is a :class:`starsph.tree.groups.KernelArgs`, ``par`` a :class:`ForceParams`,
    ``tree`` the :class:`Tree` over ``gas`` (:class:`starsph.tree.groups.Gas`; writes axyz
    and dudt), ``mhd_arrays`` an :class:`MHDArrays`; ``zeta`` (without ``selfgrav``) may be
    empty.  ``mhd_arrays.borve``, if not empty, receives each active particle's Borve
    acceleration (already included in ``axyz``), for the caller's momentum correction.
    ``dt_particle`` receives each active particle's Courant/force step and ``ibin_neigh``
    the largest timestep bin ``ibin`` among its neighbours (for the timestep limiter).
    """
    kid, radkern, cnorm = kern.kid, kern.radkern, kern.cnorm
    beta, alpha_u, cond_signal = par.beta, par.alpha_u, par.cond_signal
    evolve_u, c_cour, c_force = par.evolve_u, par.c_cour, par.c_force
    start, end, right, skip = tree.start, tree.end, tree.right, tree.skip
    bmin, bmax, hmax, leaves = tree.bmin, tree.bmax, tree.hmax, tree.leaves
    xyz, vxyz, u, m, h = gas.xyz, gas.vxyz, gas.u, gas.m, gas.h
    rho, omega, pressure, cs, alpha = gas.rho, gas.omega, gas.pressure, gas.cs, gas.alpha
    divv, axyz, dudt = gas.divv, gas.axyz, gas.dudt
    mhd, mhd_par, Bxyz, psi = mhd_arrays.on, mhd_arrays.par, mhd_arrays.B, mhd_arrays.psi
    dBevoldt, dpsidt, divB = mhd_arrays.dBevoldt, mhd_arrays.dpsidt, mhd_arrays.divB
    curlB, borve, chfloor = mhd_arrays.curlB, mhd_arrays.borve, mhd_arrays.chfloor
    has_floor = chfloor.shape[0] > 0
    alpha_B = mhd_par[MHD_ALPHA_B]
    sigma_clean = mhd_par[MHD_SIGMA]
    overclean = mhd_par[MHD_OVERCLEAN]
    tensile = int(mhd_par[MHD_TENSILE])
    compression = mhd_par[MHD_COMPRESSION]
    for k in prange(leaves.shape[0]):
        leaf = leaves[k]
        s, e = start[leaf], end[leaf]
        buf = np.empty(1024, np.int64)
        hleaf = 0.0
        for i in range(s, e):
            if active[i]:
                hleaf = max(hleaf, h[i])
        if hleaf == 0.0:
            continue
        buf, ncand = collect_candidates(leaf, radkern * hleaf, True, radkern, start, end, right,
                                        skip, bmin, bmax, hmax, xyz, h, period, buf)
        p0, p1, p2 = period[0], period[1], period[2]
        for i in range(s, e):
            if not active[i]:
                continue
            xi, yi, zi = xyz[0, i], xyz[1, i], xyz[2, i]
            vxi, vyi, vzi = vxyz[0, i], vxyz[1, i], vxyz[2, i]
            hi = h[i]
            bin_max = ibin[i]
            hi_inv = 1.0 / hi
            rlim2_i = (radkern * hi) ** 2
            rhoi = rho[i]
            o_i = 1.0 / (omega[i] * rhoi * rhoi)
            pro_i = pressure[i] * o_i
            grav_i = 0.5 * zeta[i] / omega[i] if selfgrav else 0.0
            cond_i = 1.0 / (omega[i] * rhoi)
            norm_i = cnorm * hi_inv ** 4
            alphai = alpha[i]
            ci = cs[i]
            Bxi = Byi = Bzi = b2i = psii = chi = 0.0
            if mhd:
                Bxi, Byi, Bzi = Bxyz[0, i], Bxyz[1, i], Bxyz[2, i]
                b2i = Bxi * Bxi + Byi * Byi + Bzi * Bzi
                ci = np.sqrt(ci * ci + b2i / rhoi)                   # fast speed
                chi = cleaning_speed(overclean, compression, ci, hi, divv[i],
                                     chfloor[i] if has_floor else 0.0)
                psii = chi * psi[i]                                  # psi = c_h (psi/c_h)
            ax, ay, az = axyz[0, i], axyz[1, i], axyz[2, i]
            du = 0.0
            vsig_max = max(ci, chi) if mhd else ci
            dbx = dby = dbz = 0.0                                    # d(B/rho)/dt
            divb_sym = 0.0                                           # sum for the Borve term
            divb = cbx = cby = cbz = 0.0                             # div B and curl B sums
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
                bin_max = max(bin_max, ibin[j])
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
                dvx, dvy, dvz = vxi - vxyz[0, j], vyi - vxyz[1, j], vzi - vxyz[2, j]
                vdotr = dvx * rx + dvy * ry + dvz * rz
                rhoj = rho[j]
                o_j = 1.0 / (omega[j] * rhoj * rhoj)
                pro_j = pressure[j] * o_j
                mj = m[j]
                cj = cs[j]
                Bxj = Byj = Bzj = b2j = 0.0
                if mhd:
                    Bxj, Byj, Bzj = Bxyz[0, j], Bxyz[1, j], Bxyz[2, j]
                    b2j = Bxj * Bxj + Byj * Byj + Bzj * Bzj
                    cj = np.sqrt(cj * cj + b2j / rhoj)
                qterm_i = 0.0
                qterm_j = 0.0
                if vdotr < 0.0:
                    qterm_i = -0.5 * (alphai * ci - beta * vdotr) * vdotr / (omega[i] * rhoi)
                    qterm_j = -0.5 * (alpha[j] * cj - beta * vdotr) * vdotr / (omega[j] * rhoj)
                fterm = mj * ((pro_i + qterm_i) * fi + (pro_j + qterm_j) * fj)
                if selfgrav:
                    fterm += mj * (grav_i * fi + 0.5 * zeta[j] / omega[j] * fj)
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
                if mhd:
                    bri = Bxi * rx + Byi * ry + Bzi * rz
                    brj = Bxj * rx + Byj * ry + Bzj * rz
                    wi = mj * fi * o_i
                    wj = mj * fj * o_j
                    # magnetic stress (Price 2012 eq. 125)
                    ax += wi * (Bxi * bri - 0.5 * b2i * rx) + wj * (Bxj * brj - 0.5 * b2j * rx)
                    ay += wi * (Byi * bri - 0.5 * b2i * ry) + wj * (Byj * brj - 0.5 * b2j * ry)
                    az += wi * (Bzi * bri - 0.5 * b2i * rz) + wj * (Bzj * brj - 0.5 * b2j * rz)
                    divb_sym += wi * bri + wj * brj
                    # induction (Price 2012 eq. 131) and symmetric grad psi (TPB16 eq. 10)
                    dbx -= wi * dvx * bri
                    dby -= wi * dvy * bri
                    dbz -= wi * dvz * bri
                    psij = cleaning_speed(overclean, compression, cj, hj, divv[j],
                                          chfloor[j] if has_floor else 0.0) * psi[j]
                    gpsi = wi * psii + wj * psij
                    dbx -= gpsi * rx
                    dby -= gpsi * ry
                    dbz -= gpsi * rz
                    # difference-operator div B and curl B (times Omega_i rho_i)
                    ex, ey, ez = mj * fi * rx, mj * fi * ry, mj * fi * rz
                    dBx, dBy, dBz = Bxj - Bxi, Byj - Byi, Bzj - Bzi
                    divb += dBx * ex + dBy * ey + dBz * ez
                    cbx += ey * dBz - ez * dBy
                    cby += ez * dBx - ex * dBz
                    cbz += ex * dBy - ey * dBx
                    # artificial resistivity (Price et al. 2018 eq. 127 form)
                    if alpha_B > 0.0:
                        cx = dvy * rz - dvz * ry
                        cy = dvz * rx - dvx * rz
                        cz = dvx * ry - dvy * rx
                        vsig_b = np.sqrt(cx * cx + cy * cy + cz * cz)
                        res = 0.25 * alpha_B * vsig_b * mj * (fi * o_i + fj * o_j)
                        dbx -= res * dBx
                        dby -= res * dBy
                        dbz -= res * dBz
                        if evolve_u:
                            du -= 0.5 * res * (dBx * dBx + dBy * dBy + dBz * dBz)
            if mhd:
                fhat = tensile_fraction(tensile, pressure[i], b2i)
                bvx, bvy, bvz = fhat * Bxi * divb_sym, fhat * Byi * divb_sym, fhat * Bzi * divb_sym
                ax -= bvx
                ay -= bvy
                az -= bvz
                if borve.shape[1] > 0:
                    borve[0, i], borve[1, i], borve[2, i] = -bvx, -bvy, -bvz
                divb *= cond_i
                divB[i] = divb
                curlB[0, i], curlB[1, i], curlB[2, i] = cbx * cond_i, cby * cond_i, cbz * cond_i
                dBevoldt[0, i], dBevoldt[1, i], dBevoldt[2, i] = dbx, dby, dbz
                dpsidt[i] = -chi * divb - psi[i] * (sigma_clean * chi * hi_inv + 0.5 * divv[i])
            axyz[0, i], axyz[1, i], axyz[2, i] = ax, ay, az
            dudt[i] = du
            dt_c = c_cour * hi / vsig_max if vsig_max > 0.0 else np.inf
            amag = np.sqrt(ax * ax + ay * ay + az * az)
            dt_f = c_force * np.sqrt(hi / amag) if amag > 0.0 else np.inf
            dt_particle[i] = min(dt_c, dt_f)
            ibin_neigh[i] = bin_max
