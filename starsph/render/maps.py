"""Maps of particle data by SPH interpolation (Price 2007, PASA 24, 159, section 3).

A slice at z = z0 is A(x, y) = sum_j (m_j / rho_j) A_j W(|r - r_j|, h_j); a column density is
Sigma(x, y) = sum_j m_j Y(|R - R_j|, h_j) with the line-of-sight integral of the kernel
Y(R, h) = int W(sqrt(R^2 + z^2), h) dz = C F(R/h) / h^2, tabulated once per kernel.
Each particle adds to the pixels its kernel covers, so the cost is O(N (radkern h / dx)^2).

Column maps conserve mass particle by particle: a particle with h below
``NORMALISE_BELOW`` pixels samples its projected kernel on sub-pixels no coarser than
``SUBSAMPLE_SPACING`` h, bins the samples into the pixels and scales them so that they hold
exactly m_j (a pixel-averaged kernel, cf. the exact pixel integrals of Petkova, Laibe &
Bonnell 2018, J. Comput. Phys. 353, 300); larger particles are sampled at pixel centres, whose
sum differs from m_j by less than 1e-5 there.  Periodic boxes wrap the kernels across their
edges: ``wrap`` treats the extent as one period, ``period`` gives the box's periods for any
window of it (every periodic image that reaches the window adds to it).  Particles can be fed
in chunks (:func:`column_map_chunks`), so the memory a map needs is the image plus one chunk.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from ..kernels.shapes import evaluate_pieces, kernel_fdf, kernel_info

NTABLE = 2001
#: a column-map particle with h < NORMALISE_BELOW pixels deposits exactly its mass
NORMALISE_BELOW = 3.0
#: largest spacing, in units of h, of the samples of such a particle's projected kernel
SUBSAMPLE_SPACING = 0.5
MAX_SUBSAMPLE = 1 << 20


@lru_cache(maxsize=None)
def projected_kernel_table(kernel: str) -> np.ndarray:
    """F(q) = int f(sqrt(q^2 + s^2)) ds over the line of sight, on NTABLE points in [0, radkern].

    Gauss-Legendre on each stretch of s between the kernel's piece boundaries (where
    sqrt(q^2 + s^2) crosses a break), so every stretch is smooth: accurate to round-off."""
    info = kernel_info(kernel)
    q = np.linspace(0.0, info.radkern, NTABLE)
    nodes, weights = np.polynomial.legendre.leggauss(24)
    table = np.zeros(NTABLE)
    for lo, hi in zip(info.breaks[:-1], info.breaks[1:]):
        s_lo = np.sqrt(np.maximum(lo * lo - q * q, 0.0))
        s_hi = np.sqrt(np.maximum(hi * hi - q * q, 0.0))
        half = 0.5 * (s_hi - s_lo)
        s = (s_lo + half)[:, None] + half[:, None] * nodes[None, :]
        r = np.sqrt(q[:, None] ** 2 + s ** 2)
        f = evaluate_pieces(info, r.ravel()).reshape(r.shape)
        table += 2.0 * half * (f @ weights)
    table.flags.writeable = False
    return table


def projected_kernel(q, kernel: str = "cubic") -> np.ndarray:
    """C F(q): the column of a particle of unit mass and h = 1 at projected distance q,
    as the maps evaluate it (linear interpolation in :func:`projected_kernel_table`)."""
    info = kernel_info(kernel)
    table = projected_kernel_table(kernel)
    q = np.asarray(q, dtype=np.float64)
    return info.cnorm * np.interp(q, np.linspace(0.0, info.radkern, table.size), table,
                                  right=0.0)


@njit(cache=True)
def _table_value(table, radkern, q):
    x = q / radkern * (table.shape[0] - 1)
    i = int(x)
    if i >= table.shape[0] - 1:
        return 0.0
    t = x - i
    return (1.0 - t) * table[i] + t * table[i + 1]


@njit(cache=True)
def _splat(image, weight_img, ix0, ix1, iy0, iy1, nx, ny, xmin, ymin, dx, dy, px, py,
           hinv, radkern, value, weight, mode, kid, cnorm, table, dz):
    """Pixel-centre sampling of one kernel over pixels [ix0, ix1] x [iy0, iy1] (in the image)."""
    for iy in range(iy0, iy1 + 1):
        yc = ymin + (iy + 0.5) * dy
        for ix in range(ix0, ix1 + 1):
            xc = xmin + (ix + 0.5) * dx
            r2 = (xc - px) ** 2 + (yc - py) ** 2
            if mode == 0:                                   # slice
                q = np.sqrt(r2 + dz * dz) * hinv
                if q >= radkern:
                    continue
                w, _ = kernel_fdf(kid, q)
                w *= cnorm * hinv ** 3
            else:                                           # column
                q = np.sqrt(r2) * hinv
                if q >= radkern:
                    continue
                w = cnorm * hinv * hinv * _table_value(table, radkern, q)
            image[iy, ix] += weight * value * w
            weight_img[iy, ix] += weight * w


@njit(cache=True)
def _splat_conserving(image, weight_img, nx, ny, xmin, ymin, dx, dy, px, py, h, radkern,
                      table, value, mass):
    """Column of a particle smaller than a few pixels, holding exactly ``mass``.

    The projected kernel is sampled at the centres of sub-pixels (each pixel cut into
    sx x sy, spacing <= SUBSAMPLE_SPACING h), the samples are normalised to sum to one over
    the whole footprint (inside the image or not) and binned into their pixels."""
    support = radkern * h
    sx = min(max(1, int(math.ceil(dx / (SUBSAMPLE_SPACING * h)))), MAX_SUBSAMPLE)
    sy = min(max(1, int(math.ceil(dy / (SUBSAMPLE_SPACING * h)))), MAX_SUBSAMPLE)
    ddx = dx / sx
    ddy = dy / sy
    i0 = int(math.floor((px - support - xmin) / ddx))
    i1 = int(math.floor((px + support - xmin) / ddx))
    j0 = int(math.floor((py - support - ymin) / ddy))
    j1 = int(math.floor((py + support - ymin) / ddy))
    if i1 // sx < 0 or i0 // sx >= nx or j1 // sy < 0 or j0 // sy >= ny:
        return
    hinv = 1.0 / h
    total = 0.0
    for j in range(j0, j1 + 1):
        yc = ymin + (j + 0.5) * ddy
        for i in range(i0, i1 + 1):
            xc = xmin + (i + 0.5) * ddx
            q = np.sqrt((xc - px) ** 2 + (yc - py) ** 2) * hinv
            if q < radkern:
                total += _table_value(table, radkern, q)
    if total <= 0.0:              # no sample inside the support (only past MAX_SUBSAMPLE)
        jx = int(math.floor((px - xmin) / dx))
        jy = int(math.floor((py - ymin) / dy))
        if 0 <= jx < nx and 0 <= jy < ny:
            w = mass / (dx * dy)
            image[jy, jx] += w * value
            weight_img[jy, jx] += w
        return
    scale = mass / (total * dx * dy)
    for j in range(j0, j1 + 1):
        jy = j // sy
        if jy < 0 or jy >= ny:
            continue
        yc = ymin + (j + 0.5) * ddy
        for i in range(i0, i1 + 1):
            jx = i // sx
            if jx < 0 or jx >= nx:
                continue
            xc = xmin + (i + 0.5) * ddx
            q = np.sqrt((xc - px) ** 2 + (yc - py) ** 2) * hinv
            if q < radkern:
                w = scale * _table_value(table, radkern, q)
                image[jy, jx] += w * value
                weight_img[jy, jx] += w


@njit(cache=True)
def _image_range(x, support, lo, hi, period):
    """Periodic images k (positions x + k period) whose support reaches [lo, hi]."""
    if period <= 0.0:
        return 0, 0
    return (int(math.ceil((lo - support - x) / period)),
            int(math.floor((hi + support - x) / period)))


@njit(cache=True)
def _render(image, weight_img, mode, kid, radkern, cnorm, table, x, y, z, z0, m, rho, h,
            values, xmin, xmax, ymin, ymax, xperiod, yperiod, zperiod):
    """Add every particle's kernel (and its periodic images) to ``image``/``weight_img``."""
    ny, nx = image.shape
    dx = (xmax - xmin) / nx
    dy = (ymax - ymin) / ny
    small = NORMALISE_BELOW * max(dx, dy)
    for j in range(x.shape[0]):
        hj = h[j]
        if not hj > 0.0:
            continue
        support = radkern * hj
        dz = 0.0
        if mode == 0:
            dz = z[j] - z0
            if zperiod > 0.0:
                dz -= zperiod * np.round(dz / zperiod)
            if abs(dz) >= support:
                continue
        weight = m[j] / rho[j] if mode == 0 else m[j]
        kx0, kx1 = _image_range(x[j], support, xmin, xmax, xperiod)
        ky0, ky1 = _image_range(y[j], support, ymin, ymax, yperiod)
        for ky in range(ky0, ky1 + 1):
            py = y[j] + ky * yperiod
            for kx in range(kx0, kx1 + 1):
                px = x[j] + kx * xperiod
                if mode == 1 and hj < small:
                    _splat_conserving(image, weight_img, nx, ny, xmin, ymin, dx, dy, px, py,
                                      hj, radkern, table, values[j], weight)
                    continue
                # only the pixels in the image (a large h costs nothing)
                ix0 = max(int(math.floor((px - support - xmin) / dx)), 0)
                ix1 = min(int(math.floor((px + support - xmin) / dx)), nx - 1)
                iy0 = max(int(math.floor((py - support - ymin) / dy)), 0)
                iy1 = min(int(math.floor((py + support - ymin) / dy)), ny - 1)
                if ix0 > ix1 or iy0 > iy1:
                    continue
                _splat(image, weight_img, ix0, ix1, iy0, iy1, nx, ny, xmin, ymin, dx, dy,
                       px, py, 1.0 / hj, radkern, values[j], weight, mode, kid, cnorm, table,
                       dz)


def _grid(extent, npix):
    xmin, xmax, ymin, ymax = (float(v) for v in extent)
    if not (xmax > xmin and ymax > ymin):
        raise ValueError(f"extent must be (xmin, xmax, ymin, ymax) with max > min, got {extent}")
    if isinstance(npix, (int, np.integer)):
        nx = int(npix)
        ny = max(1, int(round(nx * (ymax - ymin) / (xmax - xmin))))
    else:
        nx, ny = (int(n) for n in npix)
    if nx < 1 or ny < 1:
        raise ValueError(f"npix must be positive, got {npix}")
    return xmin, xmax, ymin, ymax, nx, ny


def _in_plane(axis):
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2 (x, y, z), got {axis!r}")
    ia, ib = [k for k in range(3) if k != axis]
    return ia, ib


def _coordinates(xyz):
    """(3, N) float64 positions from (3, N) or (N, 3) input (a (3, 3) array is taken as (3, N))."""
    xyz = np.asarray(xyz, dtype=np.float64)
    if xyz.ndim != 2 or 3 not in xyz.shape:
        raise ValueError(f"positions must have shape (3, N) or (N, 3), got {xyz.shape}")
    return xyz if xyz.shape[0] == 3 else xyz.T


def _periods(extent, wrap, period):
    xmin, xmax, ymin, ymax = (float(v) for v in extent)
    if wrap:
        return xmax - xmin, ymax - ymin
    if period is None:
        return 0.0, 0.0
    px, py = (float(p) if p else 0.0 for p in period)
    if px < 0 or py < 0 or not (math.isfinite(px) and math.isfinite(py)):
        raise ValueError(f"period must be two non-negative numbers (0 = open), got {period}")
    return px, py


def slice_map(xyz, m, rho, h, values, extent, npix=256, axis=2, z0=0.0, kernel="cubic",
              wrap=False, zperiod=0.0, normalise=False, period=None):
    """Cross-section of ``values`` at coordinate ``z0`` along ``axis``: an (ny, nx) image.

    ``wrap`` treats the extent as one period of a periodic box; ``period`` gives the periods
    of the two in-plane axes (0 = open) for a window of a periodic box; ``zperiod`` > 0 wraps
    along the slice axis.  ``normalise`` divides by the interpolated unity (Shepard).
    """
    info = kernel_info(kernel)
    xyz = _coordinates(xyz)
    ia, ib = _in_plane(axis)
    xmin, xmax, ymin, ymax, nx, ny = _grid(extent, npix)
    xper, yper = _periods(extent, wrap, period)
    n = xyz.shape[1]
    m, rho, h, values = (np.ascontiguousarray(np.broadcast_to(
        np.asarray(a, dtype=np.float64), (n,))) for a in (m, rho, h, values))
    image, weight = np.zeros((ny, nx)), np.zeros((ny, nx))
    _render(image, weight, 0, info.kid, info.radkern, info.cnorm, np.zeros(2),
            np.ascontiguousarray(xyz[ia]), np.ascontiguousarray(xyz[ib]),
            np.ascontiguousarray(xyz[axis]), float(z0), m, rho, h, values,
            xmin, xmax, ymin, ymax, xper, yper, float(zperiod))
    if normalise:
        image = np.where(weight > 0, image / np.where(weight > 0, weight, 1.0), 0.0)
    return image


def column_map_chunks(chunks, extent, npix=256, axis=2, kernel="cubic", wrap=False,
                      period=None, weighted=False):
    """Column density of particles given in chunks: an iterable of ``(xyz, m, h)`` or, with
    ``weighted``, ``(xyz, m, h, values)``; ``xyz`` is (3, n) or (n, 3), ``m`` may be a scalar.

    Returns the (ny, nx) image sum_j m_j Y(R, h_j) (mass per area, code units), and with
    ``weighted`` also the image sum_j m_j A_j Y(R, h_j) (the pair ``(sigma, sigma_a)``).
    Only one chunk is in memory at a time, besides the two images.
    """
    info = kernel_info(kernel)
    table = projected_kernel_table(kernel)
    ia, ib = _in_plane(axis)
    xmin, xmax, ymin, ymax, nx, ny = _grid(extent, npix)
    xper, yper = _periods(extent, wrap, period)
    sigma_a, sigma = np.zeros((ny, nx)), np.zeros((ny, nx))
    for chunk in chunks:
        xyz, m, h = chunk[:3]
        xyz = _coordinates(xyz)
        n = xyz.shape[1]
        if n == 0:
            continue
        m = np.ascontiguousarray(np.broadcast_to(np.asarray(m, dtype=np.float64), (n,)))
        h = np.ascontiguousarray(h, dtype=np.float64)
        if h.shape != (n,):
            raise ValueError(f"h has shape {h.shape}, expected ({n},)")
        vals = (np.ascontiguousarray(np.broadcast_to(np.asarray(chunk[3], dtype=np.float64),
                                                     (n,)))
                if weighted else np.ones(n))
        _render(sigma_a, sigma, 1, info.kid, info.radkern, info.cnorm, table,
                np.ascontiguousarray(xyz[ia]), np.ascontiguousarray(xyz[ib]),
                np.ascontiguousarray(xyz[axis]), 0.0, m, np.ones(n), h, vals,
                xmin, xmax, ymin, ymax, xper, yper, 0.0)
    return (sigma, sigma_a) if weighted else sigma


def column_map(xyz, m, h, extent, npix=256, axis=2, kernel="cubic", wrap=False, values=None,
               period=None):
    """Column density sum_j m_j Y(R, h_j) along ``axis`` (mass per area, code units).

    With ``values``, returns the column-density-weighted mean of that quantity instead.
    ``wrap`` and ``period`` as in :func:`slice_map`.
    """
    if values is None:
        return column_map_chunks([(xyz, m, h)], extent, npix, axis, kernel, wrap, period)
    sigma, sigma_a = column_map_chunks([(xyz, m, h, values)], extent, npix, axis, kernel,
                                       wrap, period, weighted=True)
    return np.where(sigma > 0, sigma_a / np.where(sigma > 0, sigma, 1.0), 0.0)
