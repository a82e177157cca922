"""Build the binary radix tree over Morton-sorted particles, and its node moments."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange


class Tree(NamedTuple):
    start: np.ndarray      # first particle of each node
    end: np.ndarray        # one past its last particle
    right: np.ndarray      # second child (first child is node + 1); -1 for a leaf
    skip: np.ndarray       # node after this node's subtree (depth-first order)
    leaves: np.ndarray     # indices of the leaf nodes, in particle order
    bmin: np.ndarray       # (3, nnode) tight bounding box of the node's particles
    bmax: np.ndarray
    hmax: np.ndarray       # largest smoothing length in the node
    mass: np.ndarray       # node mass and centre of mass (for gravity)
    com: np.ndarray

    @property
    def nnode(self) -> int:
        return self.start.shape[0]


@njit(cache=True)
def _highest_bit(d):
    b = 0
    for s in (32, 16, 8, 4, 2, 1):
        if d >> np.uint64(s):
            d >>= np.uint64(s)
            b += s
    return b


@njit(cache=True)
def _topology(keys, leaf_size):
    n = keys.shape[0]
    cap = max(16, 4 * (n // max(leaf_size, 1)) + 16)
    start = np.empty(cap, np.int64)
    end = np.empty(cap, np.int64)
    right = np.full(cap, -1, np.int64)
    stack_s = np.empty(256, np.int64)
    stack_e = np.empty(256, np.int64)
    stack_parent = np.empty(256, np.int64)
    top = 0
    stack_s[0], stack_e[0], stack_parent[0] = 0, n, -1
    top = 1
    nnode = 0
    while top > 0:
        top -= 1
        s, e, parent = stack_s[top], stack_e[top], stack_parent[top]
        if nnode == cap:                              # grow the node arrays
            cap *= 2
            start = np.concatenate((start, np.empty(cap - start.shape[0], np.int64)))
            end = np.concatenate((end, np.empty(cap - end.shape[0], np.int64)))
            right = np.concatenate((right, np.full(cap - right.shape[0], -1, np.int64)))
        node = nnode
        nnode += 1
        start[node], end[node], right[node] = s, e, -1
        if parent >= 0 and parent != node - 1:
            right[parent] = node                      # we are the second child
        if e - s <= leaf_size:
            continue
        d = keys[s] ^ keys[e - 1]
        if d == 0:
            mid = (s + e) // 2                        # identical keys: split by count
        else:
            mask = np.uint64(1) << np.uint64(_highest_bit(d))
            lo, hi = s, e - 1                         # first index with the bit set
            while lo < hi:
                m = (lo + hi) // 2
                if keys[m] & mask:
                    hi = m
                else:
                    lo = m + 1
            mid = lo
        if top + 2 > stack_s.shape[0]:
            stack_s = np.concatenate((stack_s, np.empty(stack_s.shape[0], np.int64)))
            stack_e = np.concatenate((stack_e, np.empty(stack_e.shape[0], np.int64)))
            stack_parent = np.concatenate((stack_parent, np.empty(stack_parent.shape[0], np.int64)))
        stack_s[top], stack_e[top], stack_parent[top] = mid, e, node      # second child
        stack_s[top + 1], stack_e[top + 1], stack_parent[top + 1] = s, mid, node  # first child, next
        top += 2
    start, end, right = start[:nnode], end[:nnode], right[:nnode]
    skip = np.empty(nnode, np.int64)
    size = np.empty(nnode, np.int64)
    for i in range(nnode - 1, -1, -1):
        size[i] = 1 if right[i] < 0 else 1 + size[i + 1] + size[right[i]]
        skip[i] = i + size[i]
    nleaf = 0
    for i in range(nnode):
        if right[i] < 0:
            nleaf += 1
    leaves = np.empty(nleaf, np.int64)
    k = 0
    for i in range(nnode):
        if right[i] < 0:
            leaves[k] = i
            k += 1
    return start, end, right, skip, leaves


@njit(parallel=True, cache=True)
def _node_moments(start, end, right, leaves, xyz, h, m):
    nnode = start.shape[0]
    bmin = np.empty((3, nnode))
    bmax = np.empty((3, nnode))
    hmax = np.empty(nnode)
    mass = np.empty(nnode)
    com = np.empty((3, nnode))
    for k in prange(leaves.shape[0]):
        node = leaves[k]
        lo0 = lo1 = lo2 = np.inf
        hi0 = hi1 = hi2 = -np.inf
        hm, mt, c0, c1, c2 = 0.0, 0.0, 0.0, 0.0, 0.0
        for i in range(start[node], end[node]):
            x, y, z = xyz[0, i], xyz[1, i], xyz[2, i]
            lo0, lo1, lo2 = min(lo0, x), min(lo1, y), min(lo2, z)
            hi0, hi1, hi2 = max(hi0, x), max(hi1, y), max(hi2, z)
            hm = max(hm, h[i])
            mt += m[i]
            c0 += m[i] * x
            c1 += m[i] * y
            c2 += m[i] * z
        bmin[0, node], bmin[1, node], bmin[2, node] = lo0, lo1, lo2
        bmax[0, node], bmax[1, node], bmax[2, node] = hi0, hi1, hi2
        hmax[node], mass[node] = hm, mt
        com[0, node], com[1, node], com[2, node] = c0 / mt, c1 / mt, c2 / mt
    for node in range(nnode - 1, -1, -1):              # children come after their parent
        r = right[node]
        if r < 0:
            continue
        l = node + 1
        for d in range(3):
            bmin[d, node] = min(bmin[d, l], bmin[d, r])
            bmax[d, node] = max(bmax[d, l], bmax[d, r])
        hmax[node] = max(hmax[l], hmax[r])
        mass[node] = mass[l] + mass[r]
        for d in range(3):
            com[d, node] = (mass[l] * com[d, l] + mass[r] * com[d, r]) / mass[node]
    return bmin, bmax, hmax, mass, com


@njit(parallel=True, cache=True)
def _node_hmax(start, end, right, leaves, h, hmax):
    for k in prange(leaves.shape[0]):
        node = leaves[k]
        hm = 0.0
        for i in range(start[node], end[node]):
            hm = max(hm, h[i])
        hmax[node] = hm
    for node in range(start.shape[0] - 1, -1, -1):
        if right[node] >= 0:
            hmax[node] = max(hmax[node + 1], hmax[right[node]])


def build_tree(keys: np.ndarray, xyz: np.ndarray, h: np.ndarray, m: np.ndarray,
               leaf_size: int = 16) -> Tree:
    """Tree over particles already sorted by their Morton ``keys``."""
    if xyz.shape[1] == 0:
        raise ValueError("cannot build a tree with no particles")
    start, end, right, skip, leaves = _topology(keys, leaf_size)
    bmin, bmax, hmax, mass, com = _node_moments(start, end, right, leaves, xyz, h, m)
    return Tree(start, end, right, skip, leaves, bmin, bmax, hmax, mass, com)


def update_node_h(tree: Tree, h: np.ndarray) -> None:
    """Refresh the nodes' largest smoothing length after h has changed."""
    _node_hmax(tree.start, tree.end, tree.right, tree.leaves, h, tree.hmax)
