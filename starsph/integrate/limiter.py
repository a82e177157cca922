"""The neighbour timestep limiter of Saitoh & Makino (2009, ApJ 697, L99).

No particle may take a step more than 2^MAX_BIN_GAP times longer than any neighbour's, so a
shock cannot run into gas that is asleep on a long step.  ``required_bins`` scatters every
particle's bin to the particles inside its kernel support: req_j = max_a (ibin_a - gap).
It is serial (the scatter is a max over pairs and Numba has no atomic max), but only the
particles in ``source`` are visited.
"""
import numpy as np
from numba import njit

from ..tree.walk import collect_candidates, min_image

MAX_BIN_GAP = 2          # a factor 4 in dt (Saitoh & Makino 2009 use 4)


@njit(cache=True)
def required_bins(source, ibin, gap, radkern, tree, xyz, h, period, req):
    """req[j] = max(req[j], ibin[a] - gap) for every particle a in ``source`` and j inside
    either kernel support (the pair test of the force loop); ``tree`` is the :class:`Tree`."""
    start, end, right, skip = tree.start, tree.end, tree.right, tree.skip
    bmin, bmax, hmax, leaves = tree.bmin, tree.bmax, tree.hmax, tree.leaves
    buf = np.empty(1024, np.int64)
    p0, p1, p2 = period[0], period[1], period[2]
    for k in range(leaves.shape[0]):
        leaf = leaves[k]
        s, e = start[leaf], end[leaf]
        hleaf = 0.0
        for a in range(s, e):
            if source[a]:
                hleaf = max(hleaf, h[a])
        if hleaf == 0.0:
            continue
        buf, ncand = collect_candidates(leaf, radkern * hleaf, True, radkern, start, end, right,
                                        skip, bmin, bmax, hmax, xyz, h, period, buf)
        for a in range(s, e):
            if not source[a]:
                continue
            need = ibin[a] - gap
            ra2 = (radkern * h[a]) ** 2
            for c in range(ncand):
                j = buf[c]
                if req[j] >= need:
                    continue
                dx = min_image(xyz[0, a] - xyz[0, j], p0)
                dy = min_image(xyz[1, a] - xyz[1, j], p1)
                dz = min_image(xyz[2, a] - xyz[2, j], p2)
                r2 = dx * dx + dy * dy + dz * dz
                if r2 < ra2 or r2 < (radkern * h[j]) ** 2:
                    req[j] = need
