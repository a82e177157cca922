"""The neighbour layer: stackless tree walks that gather neighbour candidates for a group of
particles (a leaf), and the gather of one particle's neighbours among them.

Every pair loop has the same skeleton: for each leaf (in parallel), the candidates of
:func:`collect_candidates` within the kernel support of the leaf's largest h (``symmetric``:
or within the neighbour's own support), then, per particle, the pairs inside the support.
The density and zeta passes take their pairs from :func:`gather_within`; the force loop,
the limiter and the CSR lists (:mod:`.neighbours`) test r < R max(h_i, h_j) in their own
loops.  The per-pair bodies stay in their modules, written out: a generic walker taking the
body as a first-class function needs each body's per-particle state (the force loop keeps
about twenty running sums) passed through a tuple, and a branch-free gather in front of the
force loop made it 3 % faster on Sedov and 6 % slower on Orszag-Tang (docs/benchmarks.md).
Candidate lists are in tree order, so any superset of the true neighbours gives the same
sums to the bit.
"""
import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def interval_gap(lo_a, hi_a, lo_b, hi_b, period):
    """Gap between intervals [lo_a, hi_a] and [lo_b, hi_b]; on a circle if period > 0."""
    if period > 0.0:
        d = abs(0.5 * (lo_a + hi_a) - 0.5 * (lo_b + hi_b))
        if d >= period:                 # only for positions outside the box: fmod is slow
            d %= period
        if d > 0.5 * period:
            d = period - d
        g = d - 0.5 * (hi_a - lo_a) - 0.5 * (hi_b - lo_b)
    else:
        g = max(lo_b - hi_a, lo_a - hi_b)
    return max(g, 0.0)


@njit(cache=True, inline="always")
def point_gap(lo, hi, centre, half, x, period):
    """:func:`interval_gap` of [lo, hi] (centre, half-width given) and the point x, with the
    same arithmetic (0.5 (x + x) = x and x - x = 0 exactly)."""
    if period > 0.0:
        d = abs(centre - x)
        if d >= period:
            d %= period
        if d > 0.5 * period:
            d = period - d
        g = d - half
    else:
        g = max(x - hi, lo - x)
    return max(g, 0.0)


@njit(cache=True, inline="always")
def min_image(dx, period):
    """Minimum-image separation along one axis (period <= 0: open axis)."""
    if period > 0.0:
        if dx > 0.5 * period:
            dx -= period
        elif dx < -0.5 * period:
            dx += period
    return dx


@njit(cache=True, inline="always")
def separation(xyz, i, j, period):
    """Minimum-image x_i - x_j of particles i and j of the (3, N) positions, and its length."""
    dx = min_image(xyz[0, i] - xyz[0, j], period[0])
    dy = min_image(xyz[1, i] - xyz[1, j], period[1])
    dz = min_image(xyz[2, i] - xyz[2, j], period[2])
    return dx, dy, dz, np.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True)
def collect_candidates(leaf, radius, symmetric, radkern, start, end, right, skip, bmin, bmax,
                       hmax, xyz, h, period, buf):
    """Particles that may lie within ``radius`` of leaf ``leaf``'s bounding box.

    With ``symmetric`` a particle j is also taken if the box lies within radkern*h_j of it
    (the pairs of the momentum equation, where either kernel may overlap).  Returns the
    (possibly enlarged) buffer and the number of candidates written to it.
    """
    lo0, lo1, lo2 = bmin[0, leaf], bmin[1, leaf], bmin[2, leaf]
    hi0, hi1, hi2 = bmax[0, leaf], bmax[1, leaf], bmax[2, leaf]
    p0, p1, p2 = period[0], period[1], period[2]
    c0, c1, c2 = 0.5 * (lo0 + hi0), 0.5 * (lo1 + hi1), 0.5 * (lo2 + hi2)
    w0, w1, w2 = 0.5 * (hi0 - lo0), 0.5 * (hi1 - lo1), 0.5 * (hi2 - lo2)
    nnode = start.shape[0]
    count = 0
    node = 0
    r2self = radius * radius
    while node < nnode:
        g0 = interval_gap(lo0, hi0, bmin[0, node], bmax[0, node], p0)
        g1 = interval_gap(lo1, hi1, bmin[1, node], bmax[1, node], p1)
        g2 = interval_gap(lo2, hi2, bmin[2, node], bmax[2, node], p2)
        gap2 = g0 * g0 + g1 * g1 + g2 * g2
        r2 = r2self
        if symmetric:
            rn = radkern * hmax[node]
            r2 = max(r2, rn * rn)
        if gap2 >= r2:
            node = skip[node]
            continue
        if right[node] >= 0:
            node += 1
            continue
        if count + (end[node] - start[node]) > buf.shape[0]:
            new = np.empty(2 * buf.shape[0] + (end[node] - start[node]), np.int64)
            new[:count] = buf[:count]
            buf = new
        for j in range(start[node], end[node]):      # no branch on the test (see gather_within)
            g0 = point_gap(lo0, hi0, c0, w0, xyz[0, j], p0)
            g1 = point_gap(lo1, hi1, c1, w1, xyz[1, j], p1)
            g2 = point_gap(lo2, hi2, c2, w2, xyz[2, j], p2)
            gap2 = g0 * g0 + g1 * g1 + g2 * g2
            r2 = r2self
            if symmetric:
                rj = radkern * h[j]
                r2 = max(r2, rj * rj)
            buf[count] = j
            count += gap2 < r2
        node = skip[node]
    return buf, count


@njit(cache=True)
def gather_within(i, rlim2, cand, ncand, xyz, period, sel, sep):
    """The candidates j of particle i with r_ij^2 < rlim2 (minimum image), in candidate order:
    their indices in ``sel`` and (dx, dy, dz, r^2) of x_i - x_j in ``sep`` (4, >= ncand).

    Returns their number.  Written without a branch on the test, which is about as likely to
    fail as to pass, so that the pair loops that follow run over true neighbours only.
    """
    xi, yi, zi = xyz[0, i], xyz[1, i], xyz[2, i]
    p0, p1, p2 = period[0], period[1], period[2]
    n = 0
    for c in range(ncand):
        j = cand[c]
        dx = min_image(xi - xyz[0, j], p0)
        dy = min_image(yi - xyz[1, j], p1)
        dz = min_image(zi - xyz[2, j], p2)
        r2 = dx * dx + dy * dy + dz * dz
        sel[n] = j
        sep[0, n], sep[1, n], sep[2, n], sep[3, n] = dx, dy, dz, r2
        n += r2 < rlim2
    return n


@njit(cache=True)
def pair_scratch(sel, sep, ncand):
    """``sel``, ``sep`` for :func:`gather_within`, enlarged if they hold fewer than ncand."""
    if sel.shape[0] < ncand:
        sel = np.empty(2 * ncand, np.int64)
        sep = np.empty((4, 2 * ncand))
    return sel, sep
