"""The radiation pressure p_r = lambda E on the gas: its force and its work on the radiation,
as one conjugate pair of SPH sums.

The radiation momentum equation (1/c^2) dF/dt + div P = -kappa_R rho F / c gives the gas the
force kappa_R rho F / c per unit volume; with the flux-limited flux F = -(c lambda /
(kappa_R rho)) grad E that is -lambda grad E, and the radiation energy loses the work
grad v : P (Whitehouse & Bate 2004, MNRAS 350, 1078, section 2).  Both are written here with
the isotropic pressure p_r = lambda(R) E: in optically thick gas lambda = 1/3 and this is the
Eddington pressure E/3 of both terms; in thin gas p_r -> kappa_R rho E |grad E|^-1 E vanishes
with the opacity, as the force kappa_R rho F / c does (docs/radiation.md, "Radiation pressure",
gives the reasons against the tensor P = E [(1-f)/2 I + (3f-1)/2 n n] there).

The pair sums are those of the gas pressure in grad-h SPH (Price et al. 2018, PASA 35, e031,
section 2.3, with P -> p_r): the acceleration

    a_i = -sum_j m_j [p_i / (Omega_i rho_i^2) grad_i W_ij(h_i) + p_j / (Omega_j rho_j^2)
                      grad_i W_ij(h_j)]

and the work m_i dxi_i/dt = -(m_i / rho_i) p_i (div v)_i with the density pass's
(div v)_i = -1/(Omega_i rho_i) sum_j m_j v_ij . grad_i W_ij(h_i).  Swapping i and j in the
second term of sum_i m_i v_i . a_i gives sum_i (m_i/rho_i) p_i (div v)_i, so the kinetic
energy gains exactly what the radiation loses, and sum_i m_i a_i = 0 (the pair terms are
antisymmetric): energy and momentum are conserved by the SPH sums themselves.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..tree.walk import separation
from .implicit import _dwdr


@njit(parallel=True, cache=True)
def radiation_force_pass(kid, radkern, cnorm, offsets, nbrs, xyz, h, m, rho, omega, prad,
                         period, active, axyz):
    """Add the acceleration of the radiation pressure ``prad`` (module docstring) to ``axyz``
    of the ``active`` particles, over the CSR lists ``offsets``, ``nbrs``
    (:func:`starsph.tree.neighbours.neighbour_lists`, which hold every pair within the
    support of h_i or h_j)."""
    n = xyz.shape[1]
    for i in prange(n):
        if not active[i]:
            continue
        qi = prad[i] / (omega[i] * rho[i] * rho[i])
        ax = ay = az = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = nbrs[k]
            if j == i:
                continue
            dx, dy, dz, r = separation(xyz, i, j, period)
            if r == 0.0:
                continue
            qj = prad[j] / (omega[j] * rho[j] * rho[j])
            g = m[j] * (qi * _dwdr(kid, radkern, cnorm, r, 1.0 / h[i])
                        + qj * _dwdr(kid, radkern, cnorm, r, 1.0 / h[j])) / r
            ax += g * dx
            ay += g * dy
            az += g * dz
        axyz[0, i] -= ax
        axyz[1, i] -= ay
        axyz[2, i] -= az
