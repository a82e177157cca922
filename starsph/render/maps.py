"""Maps of particle data by SPH interpolation (Price 2007, PASA 24, 159, section 3).

A slice at z = z0 is A(x, y) = sum_j (m_j / rho_j) A_j W(|r - r_j|, h_j); a column density is
Sigma(x, y) = sum_j m_j Y(|R - R_j|, h_j) with the line-of-sight integral of the kernel
Y(R, h) = int W(sqrt(R^2 + z^2), h) dz = C F(R/h) / h^2, tabulated once per kernel.
Each particle adds to the pixels its kernel covers, so the cost is O(N (radkern h / dx)^2).
Maps that span a periodic box wrap the kernels across its edges.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit, prange

from ..kernels.shapes import evaluate_pieces, kernel_fdf, kernel_info

NTABLE = 2001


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
    return table


@njit(cache=True)
def _table_value(table, radkern, q):
    x = q / radkern * (table.shape[0] - 1)
    i = int(x)
    if i >= table.shape[0] - 1:
        return 0.0
    t = x - i
    return (1.0 - t) * table[i] + t * table[i + 1]


@njit(cache=True)
def _splat(image, weight_img, ix0, ix1, iy0, iy1, nx, ny, wrap, xmin, ymin, dx, dy, px, py,
           hinv, radkern, value, weight, mode, kid, cnorm, table, dz):
    for iy in range(iy0, iy1 + 1):
        jy = iy % ny if wrap else iy
        if jy < 0 or jy >= ny:
            continue
        yc = ymin + (iy + 0.5) * dy
        for ix in range(ix0, ix1 + 1):
            jx = ix % nx if wrap else ix
            if jx < 0 or jx >= nx:
                continue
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
            image[jy, jx] += weight * value * w
            weight_img[jy, jx] += weight * w


@njit(cache=True)
def _render(mode, kid, radkern, cnorm, table, x, y, z, z0, m, rho, h, values, xmin, xmax,
            ymin, ymax, nx, ny, wrap, zperiod):
    image = np.zeros((ny, nx))
    weight_img = np.zeros((ny, nx))
    dx = (xmax - xmin) / nx
    dy = (ymax - ymin) / ny
    for j in range(x.shape[0]):
        hj = h[j]
        support = radkern * hj
        dz = 0.0
        if mode == 0:
            dz = z[j] - z0
            if zperiod > 0.0:
                dz -= zperiod * np.round(dz / zperiod)
            if abs(dz) >= support:
                continue
        ix0 = int(np.floor((x[j] - support - xmin) / dx))
        ix1 = int(np.floor((x[j] + support - xmin) / dx))
        iy0 = int(np.floor((y[j] - support - ymin) / dy))
        iy1 = int(np.floor((y[j] + support - ymin) / dy))
        if not wrap:                  # only the pixels in the image (a large h costs nothing)
            ix0, ix1 = max(ix0, 0), min(ix1, nx - 1)
            iy0, iy1 = max(iy0, 0), min(iy1, ny - 1)
            if ix0 > ix1 or iy0 > iy1:
                continue
        weight = m[j] / rho[j] if mode == 0 else m[j]
        _splat(image, weight_img, ix0, ix1, iy0, iy1, nx, ny, wrap, xmin, ymin, dx, dy,
               x[j], y[j], 1.0 / hj, radkern, values[j], weight, mode, kid, cnorm, table, dz)
    return image, weight_img


def _prepare(xyz, axis, extent, npix):
    xyz = np.asarray(xyz, dtype=np.float64)
    if xyz.shape[0] != 3:
        xyz = xyz.T                                  # accept (N, 3) as read from a snapshot
    ia, ib = [k for k in range(3) if k != axis]
    xmin, xmax, ymin, ymax = (float(v) for v in extent)
    if not (xmax > xmin and ymax > ymin):
        raise ValueError(f"extent must be (xmin, xmax, ymin, ymax) with max > min, got {extent}")
    if isinstance(npix, int):
        nx = npix
        ny = max(1, int(round(npix * (ymax - ymin) / (xmax - xmin))))
    else:
        nx, ny = npix
    return (np.ascontiguousarray(xyz[ia]), np.ascontiguousarray(xyz[ib]),
            np.ascontiguousarray(xyz[axis]), xmin, xmax, ymin, ymax, nx, ny)


def slice_map(xyz, m, rho, h, values, extent, npix=256, axis=2, z0=0.0, kernel="cubic",
              wrap=False, zperiod=0.0, normalise=False):
    """Cross-section of ``values`` at coordinate ``z0`` along ``axis``: an (ny, nx) image.

    ``wrap`` treats the extent as one period of a periodic box; ``zperiod`` > 0 wraps along
    the slice axis.  ``normalise`` divides by the interpolated unity (a Shepard correction).
    """
    info = kernel_info(kernel)
    x, y, z, xmin, xmax, ymin, ymax, nx, ny = _prepare(xyz, axis, extent, npix)
    arr = [np.ascontiguousarray(a, dtype=np.float64) for a in (m, rho, h, values)]
    m, rho, h, values = (np.broadcast_to(a, x.shape).copy() for a in arr)
    image, weight = _render(0, info.kid, info.radkern, info.cnorm, np.zeros(2), x, y, z, z0,
                            m, rho, h, values, xmin, xmax, ymin, ymax, nx, ny, wrap, zperiod)
    if normalise:
        image = np.where(weight > 0, image / np.where(weight > 0, weight, 1.0), 0.0)
    return image


def column_map(xyz, m, h, extent, npix=256, axis=2, kernel="cubic", wrap=False, values=None):
    """Column density sum_j m_j Y(R, h_j) along ``axis`` (mass per area, code units).

    With ``values``, returns the column-density-weighted mean of that quantity instead.
    """
    info = kernel_info(kernel)
    table = projected_kernel_table(kernel)
    x, y, z, xmin, xmax, ymin, ymax, nx, ny = _prepare(xyz, axis, extent, npix)
    m = np.broadcast_to(np.asarray(m, dtype=np.float64), x.shape).copy()
    h = np.ascontiguousarray(h, dtype=np.float64)
    vals = np.ones_like(x) if values is None else np.ascontiguousarray(values, dtype=np.float64)
    image, weight = _render(1, info.kid, info.radkern, info.cnorm, table, x, y, z, 0.0, m,
                            np.ones_like(x), h, vals, xmin, xmax, ymin, ymax, nx, ny, wrap, 0.0)
    if values is None:
        return weight
    return np.where(weight > 0, image / np.where(weight > 0, weight, 1.0), 0.0)
