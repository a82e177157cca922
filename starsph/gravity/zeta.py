"""The grad-softening (zeta) term of Price & Monaghan (2007, MNRAS 374, 1347, eqs. 25-27).

With softening length = smoothing length, h_a depends on the positions through
rho_a(h_a) = sum_b m_b W_ab(h_a) and h_a = hfact (m_a/rho_a)^(1/3).  Differentiating the
potential energy E_pot = (G/2) sum_a sum_b m_a m_b phi_ab(h_a) (self-pair included) through h
gives, besides the pair force of :mod:`starsph.gravity.walk`, the acceleration

  a_a^zeta = -(G/2) sum_b m_b [ (zeta_a/Omega_a) grad_a W_ab(h_a)
                              + (zeta_b/Omega_b) grad_a W_ab(h_b) ]
  zeta_a   = (dh_a/drho_a) sum_b m_b dphi_ab(h_a)/dh_a,   dh_a/drho_a = -h_a/(3 rho_a)

with Omega_a the grad-h term of :mod:`starsph.density` and dphi_ab/dh = (dphi~/dh)(q)/h^2 from
:func:`starsph.kernels.softening.grav_dphidh` (PM07 eq. A5; zero outside the kernel), here
evaluated with the faster :func:`starsph.gravity.walk.softened_phi_force`.  The pair
terms are antisymmetric, so sum_a m_a a_a^zeta = 0 to round-off; the term is what makes the total
energy of a self-gravitating SPH/N-body system with adaptive softening conserved.

Both sums are local (kernel range): :func:`zeta_pass` is a density-like gather, and the
acceleration is a term of the fused force loop (:mod:`starsph.forces.force_loop`, which
:func:`starsph.gravity.zeta_acceleration` calls); ``period`` is honoured (minimum image)
because these local sums do not care about the long-range boundary treatment.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..tree.walk import collect_candidates, gather_within, pair_scratch
from .walk import softened_phi_force


@njit(parallel=True, cache=True)
def zeta_pass(radkern, soft, tree, xyz, m, h, rho, period, zeta, active):
    """zeta_a = -1/(3 rho_a h_a) sum_b m_b (dphi~/dh)(r_ab/h_a) for every particle.

    The sum includes b = a (dphi~/dh(0) = -phi~(0)).  Fills ``zeta`` (N,), of dimension
    G x length^2; ``rho`` and ``h`` are the converged density and smoothing length of
    ``starsph.density.density_pass`` (the :class:`Tree` ``tree``'s ``hmax`` current for
    ``h``); ``soft`` is ``softening_tables(kernel)``.
    """
    breaks, phi_poly, phi_inv, force_poly, force_inv2 = soft
    start, end, right, skip = tree.start, tree.end, tree.right, tree.skip
    bmin, bmax, hmax, leaves = tree.bmin, tree.bmax, tree.hmax, tree.leaves
    for k in prange(leaves.shape[0]):
        leaf = leaves[k]
        s, e = start[leaf], end[leaf]
        buf = np.empty(1024, np.int64)
        hleaf = 0.0
        for i in range(s, e):
            hleaf = max(hleaf, h[i])
        buf, ncand = collect_candidates(leaf, radkern * hleaf, False, radkern, start, end, right,
                                        skip, bmin, bmax, hmax, xyz, h, period, buf)
        sel, sep = pair_scratch(np.empty(0, np.int64), np.empty((4, 0)), ncand)
        for i in range(s, e):
            if not active[i]:
                continue
            hi = h[i]
            hinv = 1.0 / hi
            nb = gather_within(i, (radkern * hi) ** 2, buf, ncand, xyz, period, sel, sep)
            acc = 0.0
            for c in range(nb):
                j = sel[c]
                q = np.sqrt(sep[3, c]) * hinv
                ph, f = softened_phi_force(q, breaks, phi_poly, phi_inv, force_poly, force_inv2)
                acc -= m[j] * (ph + q * f)              # dphi~/dh = -(phi~ + q f~), PM07 eq. A5
            zeta[i] = -acc / (3.0 * rho[i] * hi)
