"""Compressed-sparse-row (CSR) neighbour lists over the tree.

Row ``i`` lists, in ascending (tree) order, every particle ``j`` with
``|x_i - x_j| < radkern * max(h_i, h_j)`` (minimum image in periodic boxes), the particle
itself included: the pairs of a symmetric SPH operator, so that row ``i`` is also the sparsity
pattern of row ``i`` of the matrix such an operator defines (the implicit radiation solve,
``starsph.radiation``).  ``offsets`` has N + 1 entries, row ``i`` is
``neighbours[offsets[i]:offsets[i + 1]]`` and holds local (tree-order) indices; a particle's
global identity is ``iorig[neighbours]``, so the same lists can be laid out by global id over
ranks.  Built in two parallel passes over the leaves (count, then fill), each reusing the
leaf's candidates from one tree walk.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from .build import Tree
from .walk import collect_candidates, min_image


@njit(cache=True)
def _leaf_rows(leaf, radkern, tree, xyz, h, period, buf, offsets, neighbours, fill):
    """Count (``fill`` false) or write the rows of the particles of one leaf."""
    start, end, right, skip = tree.start, tree.end, tree.right, tree.skip
    bmin, bmax, hmax = tree.bmin, tree.bmax, tree.hmax
    s, e = start[leaf], end[leaf]
    hleaf = 0.0
    for i in range(s, e):
        hleaf = max(hleaf, h[i])
    buf, ncand = collect_candidates(leaf, radkern * hleaf, True, radkern, start, end, right,
                                    skip, bmin, bmax, hmax, xyz, h, period, buf)
    p0, p1, p2 = period[0], period[1], period[2]
    for i in range(s, e):
        pos = offsets[i] if fill else 0
        for c in range(ncand):
            j = buf[c]
            dx = min_image(xyz[0, i] - xyz[0, j], p0)
            dy = min_image(xyz[1, i] - xyz[1, j], p1)
            dz = min_image(xyz[2, i] - xyz[2, j], p2)
            rmax = radkern * max(h[i], h[j])
            if dx * dx + dy * dy + dz * dz < rmax * rmax:
                if fill:
                    neighbours[pos] = j
                pos += 1
        if not fill:
            offsets[i + 1] = pos
    return buf


@njit(parallel=True, cache=True)
def _pass(fill, radkern, tree, xyz, h, period, offsets, neighbours):
    leaves = tree.leaves
    for k in prange(leaves.shape[0]):
        buf = np.empty(1024, np.int64)
        _leaf_rows(leaves[k], radkern, tree, xyz, h, period, buf, offsets, neighbours, fill)


def neighbour_lists(tree: Tree, xyz: np.ndarray, h: np.ndarray, period: np.ndarray,
                    radkern: float) -> tuple[np.ndarray, np.ndarray]:
    """CSR lists of the symmetric neighbours (self included); returns ``(offsets, neighbours)``.

    ``tree`` must be built over ``xyz`` and its node ``hmax`` must hold the current ``h``
    (``update_node_h``); ``period`` is the box side per axis (0: open).
    """
    n = xyz.shape[1]
    offsets = np.zeros(n + 1, np.int64)
    args = (float(radkern), tree, xyz, h, np.asarray(period, np.float64))
    _pass(False, *args, offsets, np.zeros(0, np.int64))
    np.cumsum(offsets, out=offsets)
    neighbours = np.empty(offsets[-1], np.int64)
    _pass(True, *args, offsets, neighbours)
    return offsets, neighbours
