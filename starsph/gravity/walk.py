"""Tree self-gravity with kernel-consistent softening (Price & Monaghan 2007, MNRAS 374, 1347).

Pair law.  With the dimensionless softening functions phi~(q), f~(q) = dphi~/dq of
:mod:`starsph.kernels.softening` (PM07 appendix A), a particle b of mass m_b and softening
length h produces at separation r the potential G m_b phi~(r/h)/h and the radial force
G m_b f~(r/h)/h^2 (exactly -G m_b/r and G m_b/r^2 outside the kernel support radkern*h).
The softening length of each particle is its smoothing length (PM07), and each pair uses
the symmetrised law

  phi_a = G sum_b m_b [phi~(r_ab/h_a)/h_a + phi~(r_ab/h_b)/h_b] / 2                    (1)
  a_a   = -G sum_b m_b [f~(r_ab/h_a)/h_a^2 + f~(r_ab/h_b)/h_b^2] / 2  rhat_ab          (2)

(PM07, with the average of the two softenings), whose pair forces are antisymmetric
so that direct summation conserves linear momentum to round-off.  The sum (1) includes b = a,
the self-energy G m_a phi~(0)/h_a of the particle's own smoothed mass, which is required for
consistency with the zeta term (:mod:`starsph.gravity.zeta`), where dphi_aa/dh_a != 0.
The total potential energy is E_pot = (1/2) sum_a m_a phi_a; (2) is -grad_a E_pot / m_a at fixed h.

Tree walk (Barnes & Hut 1986, Nature 324, 446, applied per group as in Barnes 1990,
J. Comp. Phys. 87, 161): each leaf of the tree (a group of <= leaf_size particles with a tight
bounding box B) walks the tree once.  A node with centre of mass c, bounding radius b
(:mod:`starsph.gravity.moments`) and largest smoothing length hmax_node is accepted as a
multipole (monopole + traceless quadrupole, Newtonian) when both

  (i)  b < theta * d(c, B), with d(c, B) the distance from c to the nearest point of B, so that
       every target particle sees the whole node inside a cone of half-opening ~theta and the
       relative truncation error is bounded by ~theta^3 (Salmon & Warren 1994) -- the
       classical failure of the Barnes-Hut cell-size test (centre of mass near a cell edge, a
       target inside the cell) cannot occur because b is a true bound on the particles and
       d is measured to the nearest target rather than to the group centre;
  (ii) the gap between the node's box and B is >= radkern * max(hmax_leaf, hmax_node), so that
       no pair (a, b) is inside either kernel support and the Newtonian expansion is exact
       pair by pair.

Otherwise the node is opened; a leaf that is opened is summed directly with (1)-(2) (with a
branch-free 1/r^2 loop when test (ii) holds for the leaf pair).  With theta -> 0 the pass
reduces to direct summation; theta must not exceed 1 (the series diverges for b >= d).
Boundaries are open (no periodic images).
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def softened_phi_force(q, breaks, phi_poly, phi_inv, force_poly, force_inv2):
    """phi~(q) and f~(q) from the tables of :func:`starsph.kernels.softening_tables`.

    The same values as :func:`starsph.kernels.softening.grav_phi_force`, evaluated with the
    two Horner recurrences interleaved and no array views, which makes the softened pair
    about 3x cheaper inside the gravity loops.
    """
    nb = breaks.shape[0]
    if q >= breaks[nb - 1]:
        qinv = 1.0 / q
        return -qinv, qinv * qinv
    k = 0
    while q >= breaks[k + 1]:
        k += 1
    deg = phi_poly.shape[1]
    p = phi_poly[k, deg - 1]
    f = force_poly[k, deg - 1]
    for c in range(deg - 2, -1, -1):
        p = p * q + phi_poly[k, c]
        f = f * q + force_poly[k, c]
    if k > 0:
        qinv = 1.0 / q
        p += phi_inv[k] * qinv
        f += force_inv2[k] * qinv * qinv
    return p, f


@njit(cache=True, inline="always")
def pair_softened(r2, hi, hj, radkern, breaks, phi_poly, phi_inv, force_poly, force_inv2):
    """Symmetrised pair potential and force/r per unit mass, eqs. (1)-(2): (phi, fr).

    ``phi`` is [phi~(r/h_i)/h_i + phi~(r/h_j)/h_j]/2 (negative) and ``fr`` the magnitude of the
    attractive force divided by r, so the acceleration of i is -m_j fr (x_i - x_j).
    """
    ri = radkern * hi
    rj = radkern * hj
    if r2 >= ri * ri and r2 >= rj * rj:
        rinv = 1.0 / np.sqrt(r2)
        return -rinv, rinv * rinv * rinv
    r = np.sqrt(r2)
    hiinv = 1.0 / hi
    hjinv = 1.0 / hj
    pi, fi = softened_phi_force(r * hiinv, breaks, phi_poly, phi_inv, force_poly, force_inv2)
    pj, fj = softened_phi_force(r * hjinv, breaks, phi_poly, phi_inv, force_poly, force_inv2)
    phi = 0.5 * (pi * hiinv + pj * hjinv)
    if r > 0.0:
        fr = 0.5 * (fi * hiinv * hiinv + fj * hjinv * hjinv) / r
    else:
        fr = 0.0
    return phi, fr


@njit(parallel=True, cache=True)
def gravity_pass(theta, radkern, soft, tree, quad, radius, xyz, m, h, axyz, phi, active):
    """Softened self-gravity of the ``active`` particles by a tree walk per leaf (module docstring).

    ``soft`` is ``softening_tables(kernel)``, ``tree`` a :class:`starsph.tree.Tree` (``hmax``
    current for ``h``); ``quad, radius`` from :func:`starsph.gravity.moments.node_quadrupoles`.
    Fills ``axyz`` (3, N) with the acceleration and ``phi`` (N,) with the potential (G = 1),
    overwriting them.  Returns the number of particle-node (multipole) and particle-particle
    interactions.
    """
    breaks, phi_poly, phi_inv, force_poly, force_inv2 = soft
    start, end, right, skip = tree.start, tree.end, tree.right, tree.skip
    bmin, bmax, hmax, leaves = tree.bmin, tree.bmax, tree.hmax, tree.leaves
    mass, com = tree.mass, tree.com
    nnode = start.shape[0]
    theta2 = theta * theta
    nint_node = 0
    nint_pair = 0
    for k in prange(leaves.shape[0]):
        leaf = leaves[k]
        s, e = start[leaf], end[leaf]
        any_active = False
        for i in range(s, e):
            any_active = any_active or active[i]
        if not any_active:
            continue
        n = e - s
        px = np.empty(n)
        py = np.empty(n)
        pz = np.empty(n)
        ax = np.zeros(n)
        ay = np.zeros(n)
        az = np.zeros(n)
        pot = np.zeros(n)
        for ii in range(n):
            px[ii], py[ii], pz[ii] = xyz[0, s + ii], xyz[1, s + ii], xyz[2, s + ii]
        lo0, lo1, lo2 = bmin[0, leaf], bmin[1, leaf], bmin[2, leaf]
        hi0, hi1, hi2 = bmax[0, leaf], bmax[1, leaf], bmax[2, leaf]
        hleaf = hmax[leaf]
        cnt_node = 0
        cnt_pair = 0
        node = 0
        while node < nnode:
            c0, c1, c2 = com[0, node], com[1, node], com[2, node]
            d0 = max(max(lo0 - c0, c0 - hi0), 0.0)
            d1 = max(max(lo1 - c1, c1 - hi1), 0.0)
            d2 = max(max(lo2 - c2, c2 - hi2), 0.0)
            dist2 = d0 * d0 + d1 * d1 + d2 * d2
            b = radius[node]
            isleaf = right[node] < 0
            accept = b * b < theta2 * dist2
            newtonian = False
            if accept or isleaf:
                g0 = max(max(bmin[0, node] - hi0, lo0 - bmax[0, node]), 0.0)
                g1 = max(max(bmin[1, node] - hi1, lo1 - bmax[1, node]), 0.0)
                g2 = max(max(bmin[2, node] - hi2, lo2 - bmax[2, node]), 0.0)
                rs = radkern * max(hleaf, hmax[node])
                newtonian = g0 * g0 + g1 * g1 + g2 * g2 >= rs * rs
                accept = accept and newtonian
            if accept:
                mn = mass[node]
                qxx, qxy, qxz = quad[0, node], quad[1, node], quad[2, node]
                qyy, qyz, qzz = quad[3, node], quad[4, node], quad[5, node]
                for ii in range(n):
                    dx = px[ii] - c0
                    dy = py[ii] - c1
                    dz = pz[ii] - c2
                    r2 = dx * dx + dy * dy + dz * dz
                    rinv = 1.0 / np.sqrt(r2)
                    rinv2 = rinv * rinv
                    rinv3 = rinv * rinv2
                    rinv5 = rinv3 * rinv2
                    qx = qxx * dx + qxy * dy + qxz * dz
                    qy = qxy * dx + qyy * dy + qyz * dz
                    qz = qxz * dx + qyz * dy + qzz * dz
                    xqx = dx * qx + dy * qy + dz * qz
                    # phi = -M/r - x.Q.x/(2 r^5);  a = -grad phi
                    fr = -mn * rinv3 - 2.5 * xqx * rinv5 * rinv2
                    ax[ii] += fr * dx + qx * rinv5
                    ay[ii] += fr * dy + qy * rinv5
                    az[ii] += fr * dz + qz * rinv5
                    pot[ii] -= mn * rinv + 0.5 * xqx * rinv5
                cnt_node += n
                node = skip[node]
            elif isleaf and newtonian:
                # every pair outside both kernels: plain 1/r^2, loop over the sources outside
                # so that the inner loop over the group has no branch and no reduction
                for j in range(start[node], end[node]):
                    xj, yj, zj, mj = xyz[0, j], xyz[1, j], xyz[2, j], m[j]
                    for ii in range(n):
                        dx = px[ii] - xj
                        dy = py[ii] - yj
                        dz = pz[ii] - zj
                        rinv = 1.0 / np.sqrt(dx * dx + dy * dy + dz * dz)
                        mr = mj * rinv
                        fr = mr * rinv * rinv
                        ax[ii] -= fr * dx
                        ay[ii] -= fr * dy
                        az[ii] -= fr * dz
                        pot[ii] -= mr
                cnt_pair += n * (end[node] - start[node])
                node = skip[node]
            elif isleaf:
                js, je = start[node], end[node]
                for ii in range(n):
                    i = s + ii
                    xi, yi, zi = px[ii], py[ii], pz[ii]
                    hi = h[i]
                    sax = say = saz = spot = 0.0
                    for j in range(js, je):
                        dx = xi - xyz[0, j]
                        dy = yi - xyz[1, j]
                        dz = zi - xyz[2, j]
                        r2 = dx * dx + dy * dy + dz * dz
                        ph, fr = pair_softened(r2, hi, h[j], radkern, breaks, phi_poly, phi_inv,
                                               force_poly, force_inv2)
                        mj = m[j]
                        spot += mj * ph
                        fr *= mj
                        sax -= fr * dx
                        say -= fr * dy
                        saz -= fr * dz
                    ax[ii] += sax
                    ay[ii] += say
                    az[ii] += saz
                    pot[ii] += spot
                cnt_pair += n * (je - js)
                node = skip[node]
            else:
                node += 1
        for ii in range(n):
            if active[s + ii]:
                axyz[0, s + ii] = ax[ii]
                axyz[1, s + ii] = ay[ii]
                axyz[2, s + ii] = az[ii]
                phi[s + ii] = pot[ii]
        nint_node += cnt_node
        nint_pair += cnt_pair
    return nint_node, nint_pair


@njit(parallel=True, cache=True)
def direct_gravity_pass(radkern, breaks, phi_poly, phi_inv, force_poly, force_inv2,
                        xyz, m, h, axyz, phi):
    """O(N^2) direct summation of the softened pair law (1)-(2) (self-term included).

    Any particle order; fills ``axyz`` (3, N) and ``phi`` (N,).  Each pair force is exactly
    antisymmetric, so sum_a m_a a_a = 0 to round-off.
    """
    n = xyz.shape[1]
    for i in prange(n):
        xi, yi, zi = xyz[0, i], xyz[1, i], xyz[2, i]
        hi = h[i]
        sax = say = saz = spot = 0.0
        for j in range(n):
            dx = xi - xyz[0, j]
            dy = yi - xyz[1, j]
            dz = zi - xyz[2, j]
            r2 = dx * dx + dy * dy + dz * dz
            ph, fr = pair_softened(r2, hi, h[j], radkern, breaks, phi_poly, phi_inv,
                                   force_poly, force_inv2)
            mj = m[j]
            spot += mj * ph
            fr *= mj
            sax -= fr * dx
            say -= fr * dy
            saz -= fr * dz
        axyz[0, i], axyz[1, i], axyz[2, i] = sax, say, saz
        phi[i] = spot
