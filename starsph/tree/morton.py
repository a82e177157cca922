"""Morton (Z-order) keys with 21 bits per axis."""
import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _spread_bits(v):
    """Insert two zero bits between each of the low 21 bits of v."""
    v = np.uint64(v) & np.uint64(0x1FFFFF)
    v = (v | (v << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
    v = (v | (v << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
    v = (v | (v << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
    v = (v | (v << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
    v = (v | (v << np.uint64(2))) & np.uint64(0x1249249249249249)
    return v


@njit(parallel=True, cache=True)
def morton_keys(xyz, lo, extent):
    """Keys of positions (3, N) inside the cube [lo, lo + extent)."""
    n = xyz.shape[1]
    keys = np.empty(n, dtype=np.uint64)
    scale = 2097152.0 / extent
    for i in prange(n):
        k = np.uint64(0)
        for d in range(3):
            c = int((xyz[d, i] - lo[d]) * scale)
            c = min(max(c, 0), 2097151)
            k |= _spread_bits(c) << np.uint64(d)
        keys[i] = k
    return keys


def morton_order(xyz: np.ndarray, lo=None, hi=None):
    """Permutation sorting positions along the Morton curve, and the sorted keys.

    ``lo``/``hi`` bound the domain (the periodic box); by default the particles' bounding box.
    """
    if lo is None:
        lo, hi = xyz.min(axis=1), xyz.max(axis=1)
    lo = np.asarray(lo, dtype=np.float64)
    extent = float(np.max(np.asarray(hi) - lo)) * (1.0 + 1e-12) or 1.0
    keys = morton_keys(xyz, lo, extent)
    perm = np.argsort(keys, kind="stable")
    return perm, keys[perm]


@njit(parallel=True, cache=True)
def _take_1d(a, index, out):
    for i in prange(index.shape[0]):
        out[i] = a[index[i]]


@njit(parallel=True, cache=True)
def _take_2d(a, index, out):
    for i in prange(index.shape[0]):
        j = index[i]
        for c in range(a.shape[0]):
            out[c, i] = a[c, j]


def take_particles(a: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``a[..., index]`` as a new contiguous array, gathered by all threads: the reordering of
    the per-particle arrays (N,) and (k, N) along the curve, which numpy's fancy indexing does on
    one thread (about 6 % of an MHD step at two threads)."""
    index = np.asarray(index)
    if a.ndim == 1:
        out = np.empty(index.shape[0], dtype=a.dtype)
        _take_1d(a, index, out)
    elif a.ndim == 2:
        out = np.empty((a.shape[0], index.shape[0]), dtype=a.dtype)
        _take_2d(a, index, out)
    else:
        out = np.ascontiguousarray(a[..., index])
    return out
