"""A floor on the cleaning speed of gas falling onto a sink (issue 13, docs/divb_near_sinks.md).

The hyperbolic cleaning moves div B with the gas at the characteristic speeds v_r +- c_h
(Dedner et al. 2002, J. Comput. Phys. 175, 645; Tricco & Price 2012, JCP 231, 7214).  In the
frame of a sink, gas falling in at a radial speed |v_r| > c_h has both characteristics
pointing into the sink: the divergence that the compression of the infall amplifies cannot
be carried outwards, nor spread over more than the gas it rides with, before it reaches the
accretion radius.  The floor

    c_h,a >= f_infall max(0, -(v_a - v_s).rhat_as) w(d_as / (k r_acc,s)),
    w(x) = 1 for x <= 1, 2 - x for 1 < x < 2, 0 beyond,

(f_infall = ``mhd.cleaning.infall``, k = ``mhd.cleaning.infall_radius``, maximum over the
sinks s, minimum-image distances) keeps the cleaning wave faster than the infall there.
Unlike the compression term (h max(0, -div v), a rate times h) it does not shrink with h,
so c_h/h grows as the resolution improves.  Any c_h that varies between particles and in
time keeps the psi/c_h cleaning conservative (Tricco, Price & Bate 2016, JCP 322, 326).
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(parallel=True, cache=True)
def infall_floor(xyz, vxyz, sxyz, svxyz, r_acc, factor, radius, period, out):
    """``out[a]`` = max over sinks of f max(0, -v_r) w(d/(k r_acc)) (module docstring);
    SoA (3, N) gas and (3, M) sink arrays, ``period`` 0 along open axes."""
    n, ns = xyz.shape[1], sxyz.shape[1]
    for a in prange(n):
        best = 0.0
        for s in range(ns):
            dx, dy, dz = xyz[0, a] - sxyz[0, s], xyz[1, a] - sxyz[1, s], xyz[2, a] - sxyz[2, s]
            if period[0] > 0.0:
                dx -= period[0] * np.rint(dx / period[0])
            if period[1] > 0.0:
                dy -= period[1] * np.rint(dy / period[1])
            if period[2] > 0.0:
                dz -= period[2] * np.rint(dz / period[2])
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            x = d / (radius * r_acc[s])
            if x >= 2.0 or d == 0.0:
                continue
            w = 1.0 if x <= 1.0 else 2.0 - x
            vr = ((vxyz[0, a] - svxyz[0, s]) * dx + (vxyz[1, a] - svxyz[1, s]) * dy
                  + (vxyz[2, a] - svxyz[2, s]) * dz) / d
            if vr < 0.0:
                best = max(best, -factor * vr * w)
        out[a] = best
