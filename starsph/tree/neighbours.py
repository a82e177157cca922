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
    """Count (``fill`` false) or write the rows of the particles of one leaf.

    The candidates are gathered once per leaf into ``near``: x, y, z, radkern h and, per
    axis, the period that moves j to its image nearest the leaf's centre c.  Where
    radkern h_max + half the leaf's width is below half the period, that is the minimum image
    of j from every particle i of the leaf it neighbours (|x_j - c| <= |x_j - x_i| +
    |x_i - c|), and x_i - x_j plus that period is the minimum-image separation to the last
    bit, so rows stay exactly those of the pair's own minimum image (and symmetric); elsewhere
    the pairs take their own minimum image.  The test is applied without a branch (it passes
    for about one in four candidates): vectorised into a mask, then compacted."""
    start, end, right, skip = tree.start, tree.end, tree.right, tree.skip
    bmin, bmax, hmax = tree.bmin, tree.bmax, tree.hmax
    s, e = start[leaf], end[leaf]
    hleaf = 0.0
    for i in range(s, e):
        hleaf = max(hleaf, h[i])
    buf, ncand = collect_candidates(leaf, radkern * hleaf, True, radkern, start, end, right,
                                    skip, bmin, bmax, hmax, xyz, h, period, buf)
    row, inside = np.empty(ncand, np.int64), np.empty(ncand, np.int64)
    near = np.empty((7, ncand))
    reach = radkern * hleaf
    for c in range(ncand):
        reach = max(reach, radkern * h[buf[c]])
    shifted = True
    centre = np.empty(3)
    for a in range(3):
        centre[a] = 0.5 * (bmin[a, leaf] + bmax[a, leaf])
        if period[a] > 0.0 and reach + 0.5 * (bmax[a, leaf] - bmin[a, leaf]) >= 0.5 * period[a]:
            shifted = False
    if shifted:
        for c in range(ncand):
            j = buf[c]
            for a in range(3):
                near[a, c] = xyz[a, j]
                # the period to add to x_i - x_j: that of j's image nearest the centre
                d = xyz[a, j] - centre[a]
                near[4 + a, c] = (period[a] if period[a] > 0.0 and d > 0.5 * period[a] else
                                  -period[a] if period[a] > 0.0 and d < -0.5 * period[a] else
                                  0.0)
            near[3, c] = radkern * h[j]
    p0, p1, p2 = period[0], period[1], period[2]
    for i in range(s, e):
        xi, yi, zi, ri = xyz[0, i], xyz[1, i], xyz[2, i], radkern * h[i]
        pos = 0
        if shifted and not fill:
            for c in range(ncand):             # a reduction: vectorised
                dx = (xi - near[0, c]) + near[4, c]
                dy = (yi - near[1, c]) + near[5, c]
                dz = (zi - near[2, c]) + near[6, c]
                rmax = max(ri, near[3, c])
                pos += dx * dx + dy * dy + dz * dz < rmax * rmax
        elif shifted:
            for c in range(ncand):             # the test, vectorised ...
                dx = (xi - near[0, c]) + near[4, c]
                dy = (yi - near[1, c]) + near[5, c]
                dz = (zi - near[2, c]) + near[6, c]
                rmax = max(ri, near[3, c])
                inside[c] = dx * dx + dy * dy + dz * dz < rmax * rmax
            for c in range(ncand):             # ... then the compaction
                row[pos] = buf[c]
                pos += inside[c]
        else:
            for c in range(ncand):
                j = buf[c]
                dx = min_image(xi - xyz[0, j], p0)
                dy = min_image(yi - xyz[1, j], p1)
                dz = min_image(zi - xyz[2, j], p2)
                rmax = max(ri, radkern * h[j])
                row[pos] = j
                pos += dx * dx + dy * dy + dz * dz < rmax * rmax
        if fill:
            o = offsets[i]
            for k in range(pos):
                neighbours[o + k] = row[k]
        else:
            offsets[i + 1] = pos


@njit(parallel=True, cache=True)
def _pass(fill, radkern, tree, xyz, h, period, offsets, neighbours):
    leaves = tree.leaves
    for k in prange(leaves.shape[0]):
        _leaf_rows(leaves[k], radkern, tree, xyz, h, period, np.empty(1024, np.int64),
                   offsets, neighbours, fill)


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


class ListCache:
    """The CSR lists of the last state asked for: asked again for the same tree (the same
    object), positions, smoothing lengths, box and kernel radius, it returns them without a
    rebuild (the lists depend on nothing else), so that the radiation's force stage of an
    evaluation and the update after it share one build."""

    def __init__(self):
        self._key = None
        self._lists = None

    def lists(self, tree: Tree, xyz: np.ndarray, h: np.ndarray, period: np.ndarray,
              radkern: float) -> tuple[np.ndarray, np.ndarray]:
        key = self._key
        if (key is not None and key[0] is tree and key[1] == radkern
                and np.array_equal(key[2], period) and np.array_equal(key[3], xyz)
                and np.array_equal(key[4], h)):
            return self._lists
        self._lists = neighbour_lists(tree, xyz, h, period, radkern)
        self._key = (tree, float(radkern), np.array(period, np.float64), xyz.copy(), h.copy())
        return self._lists
