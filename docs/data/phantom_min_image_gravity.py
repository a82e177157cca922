"""Run `starsph` with minimum-image self-gravity in a periodic box, as Phantom's tree does.

Experiment for docs/phantom_collapse.md (issue 13).  starsph's gravity is isolated even in a
periodic box; Phantom's tree walk (src/main/kdtree.F90, get_sep) reduces every node-target
separation to its nearest periodic image, so each particle feels the mass in a cube of side L
centred on itself.  This script adds to starsph's isolated tree gravity the exact difference

    da_i = -sum_j m_j [ f(r_ij,w) rhat_ij,w - f(r_ij) rhat_ij ],  r_ij,w = minimum image,

over the pairs whose minimum image differs from the raw separation (the same softened pair
law, starsph.gravity.walk.pair_softened), and the same for the potential, then runs the CLI
unchanged:  python phantom_min_image_gravity.py run cloud.yaml --out DIR --set ...
(the grad-softening zeta pass is given the period as well).  Nothing in starsph is edited.
"""
import sys

import numpy as np
from numba import njit

import starsph.gravity.stages as S
from starsph.gravity.walk import pair_softened
from starsph.tree.walk import min_image
from starsph.gravity.zeta import zeta_pass
from starsph.gravity.moments import node_quadrupoles_pass
from starsph.gravity.walk import gravity_pass


@njit(cache=True)
def min_image_correction(xyz, m, h, period, radkern, breaks, phi_poly, phi_inv, force_poly,
                         force_inv2, axyz, phi, active):
    """Add to (axyz, phi) of the active particles, for every pair whose minimum image differs
    from the raw separation (|dx_k| > L_k/2 for some k), the wrapped pair minus the raw one
    (which the isolated tree summed).  O(N_active N); one thread."""
    n = xyz.shape[1]
    half0, half1, half2 = 0.5 * period[0], 0.5 * period[1], 0.5 * period[2]
    for i in range(n):
        if not active[i]:
            continue
        xi, yi, zi, hi = xyz[0, i], xyz[1, i], xyz[2, i], h[i]
        ax = 0.0
        ay = 0.0
        az = 0.0
        pot = 0.0
        for j in range(n):
            dx = xi - xyz[0, j]
            dy = yi - xyz[1, j]
            dz = zi - xyz[2, j]
            if abs(dx) <= half0 and abs(dy) <= half1 and abs(dz) <= half2:
                continue
            wx, wy, wz = min_image(dx, period[0]), min_image(dy, period[1]), min_image(dz, period[2])
            p_w, f_w = pair_softened(wx * wx + wy * wy + wz * wz, hi, h[j], radkern, breaks,
                                     phi_poly, phi_inv, force_poly, force_inv2)
            p_r, f_r = pair_softened(dx * dx + dy * dy + dz * dz, hi, h[j], radkern, breaks,
                                     phi_poly, phi_inv, force_poly, force_inv2)
            ax -= m[j] * (f_w * wx - f_r * dx)
            ay -= m[j] * (f_w * wy - f_r * dy)
            az -= m[j] * (f_w * wz - f_r * dz)
            pot += m[j] * (p_w - p_r)
        axyz[0, i] += ax
        axyz[1, i] += ay
        axyz[2, i] += az
        phi[i] += pot


def _gravity_min_image(self, sim, ev):
    """gravity.stages.Gravity with the period given to zeta and the minimum-image correction
    added."""
    p, tr, phys = sim.state.particles, sim.tree, sim.phys
    radkern, act = phys.kinfo.radkern, sim.active_mask()
    zeta_pass(radkern, self.soft, tr, p.xyz, p.m, p.h, p.rho, sim.period, p.zeta, act)
    quad, radius = node_quadrupoles_pass(tr, p.xyz, p.m)
    gravity_pass(phys.gravity.theta, radkern, self.soft, tr, quad, radius, p.xyz, p.m, p.h, p.axyz,
                 p.poten, act)
    if np.all(sim.period > 0):
        min_image_correction(p.xyz, p.m, p.h, sim.period, radkern, *self.soft,
                             p.axyz, p.poten, act)


S.Gravity.__call__ = _gravity_min_image

if __name__ == "__main__":
    from starsph.cli import main
    sys.exit(main())
