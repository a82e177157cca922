"""Node multipole moments for tree gravity: traceless quadrupoles and node radii.

The tree (:mod:`starsph.tree.build`) already holds each node's mass M and centre of mass c.
Here we add, for every node,

* the traceless quadrupole about c (Hernquist 1987, ApJS 64, 715)
  Q_ij = sum_k m_k (3 s_i s_j - s^2 delta_ij),  s = x_k - c,
  stored as the six components (xx, xy, xz, yy, yz, zz), so that the far field of the node is
  phi(x) = -G [M/r + x.Q.x/(2 r^5)] with x the separation from c (the dipole vanishes about c);
* a radius b bounding the distance of every particle of the node from c, used by the opening
  criterion of :mod:`starsph.gravity.walk` (the multipole series converges for r > b and its
  truncation error is controlled by b/r; Salmon & Warren 1994, J. Comp. Phys. 111, 136).

Leaves are summed directly over their particles (in parallel); parents are assembled from
their two children in one reverse sweep (children are stored after their parent) with the
parallel-axis theorem Q_parent = sum_c [Q_c + M_c (3 d d - d^2 I)], d = c_child - c_parent,
and b_parent = min(max_c(|d| + b_c), distance from c_parent to the farthest box corner),
both valid upper bounds, so the whole pass costs O(N).
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

QXX, QXY, QXZ, QYY, QYZ, QZZ = range(6)


@njit(parallel=True, cache=True)
def node_quadrupoles_pass(tree, xyz, m):
    """Traceless quadrupole (6, nnode) and bounding radius (nnode,) of every node.

    Arguments are a :class:`starsph.tree.Tree` and the particle positions (3, N) and masses
    the tree was built with; see the module docstring for the definitions.
    """
    start, end, right, leaves = tree.start, tree.end, tree.right, tree.leaves
    bmin, bmax, mass, com = tree.bmin, tree.bmax, tree.mass, tree.com
    nnode = start.shape[0]
    quad = np.zeros((6, nnode))
    radius = np.zeros(nnode)
    for k in prange(leaves.shape[0]):
        node = leaves[k]
        c0, c1, c2 = com[0, node], com[1, node], com[2, node]
        qxx = qxy = qxz = qyy = qyz = qzz = 0.0
        b2 = 0.0
        for i in range(start[node], end[node]):
            dx, dy, dz = xyz[0, i] - c0, xyz[1, i] - c1, xyz[2, i] - c2
            s2 = dx * dx + dy * dy + dz * dz
            mi = m[i]
            qxx += mi * (3.0 * dx * dx - s2)
            qxy += mi * 3.0 * dx * dy
            qxz += mi * 3.0 * dx * dz
            qyy += mi * (3.0 * dy * dy - s2)
            qyz += mi * 3.0 * dy * dz
            qzz += mi * (3.0 * dz * dz - s2)
            b2 = max(b2, s2)
        quad[0, node], quad[1, node], quad[2, node] = qxx, qxy, qxz
        quad[3, node], quad[4, node], quad[5, node] = qyy, qyz, qzz
        radius[node] = np.sqrt(b2)
    for node in range(nnode - 1, -1, -1):
        r = right[node]
        if r < 0:
            continue
        c0, c1, c2 = com[0, node], com[1, node], com[2, node]
        bound = 0.0
        for child in (node + 1, r):
            dx, dy, dz = com[0, child] - c0, com[1, child] - c1, com[2, child] - c2
            d2 = dx * dx + dy * dy + dz * dz
            mc = mass[child]
            quad[0, node] += quad[0, child] + mc * (3.0 * dx * dx - d2)
            quad[1, node] += quad[1, child] + mc * 3.0 * dx * dy
            quad[2, node] += quad[2, child] + mc * 3.0 * dx * dz
            quad[3, node] += quad[3, child] + mc * (3.0 * dy * dy - d2)
            quad[4, node] += quad[4, child] + mc * 3.0 * dy * dz
            quad[5, node] += quad[5, child] + mc * (3.0 * dz * dz - d2)
            bound = max(bound, np.sqrt(d2) + radius[child])
        e0 = max(c0 - bmin[0, node], bmax[0, node] - c0)
        e1 = max(c1 - bmin[1, node], bmax[1, node] - c1)
        e2 = max(c2 - bmin[2, node], bmax[2, node] - c2)
        radius[node] = min(bound, np.sqrt(e0 * e0 + e1 * e1 + e2 * e2))
    return quad, radius


def node_quadrupoles(tree, xyz: np.ndarray, m: np.ndarray):
    """``(quad, radius)`` for every node of ``tree``: see :func:`node_quadrupoles_pass`.

    ``xyz`` (3, N) and ``m`` (N,) must be the (Morton-sorted) arrays the tree was built from.
    """
    return node_quadrupoles_pass(tree, xyz, m)
