"""Accretion of gas particles onto sinks (Bate, Bonnell & Price 1995, MNRAS 277, 362 [BBP95],
section 2.2; Price et al. 2018, PASA 35, e031, section 2.8.2).

A gas particle a at separation r from sink j (relative velocity v) is tested only if
r < r_acc,j.  It is accreted

* unconditionally if r < f_acc r_acc,j (f_acc = 0.8 by default, as Phantom);
* otherwise only if all of
  (a) it is bound to the sink: e_aj = |v|^2/2 - G (M_j + m_a)/r < 0, the specific energy of
      the two-body relative motion (unsoftened point masses, as BBP95);
  (b) its specific angular momentum is less than that of a circular orbit at the accretion
      radius: |r x v|^2 < G (M_j + m_a) r_acc,j;
  (c) it is more bound to sink j than to any other sink: e_aj = min_k e_ak over all sinks
      (also those whose accretion radius does not contain it).

A particle inside f_acc r_acc of several sinks goes to the one it is most bound to.  All tests
use the sink state at the start of the call; then each sink absorbs its particles in a
deterministic order.  With dx_a = x_a - x_j, dv_a = v_a - v_j, M' = M + sum m_a,
X = sum m_a dx_a / M', V = sum m_a dv_a / M':

    m' = M',  x' = x_j + X,  v' = v_j + V,
    S' = S + sum_a m_a dx_a x dv_a - M' X x V,

i.e. the sink moves to the centre of mass of sink + accreted gas, takes its momentum, and its
spin gains the orbital angular momentum of that subsystem about its centre of mass, so mass,
linear momentum, the mass-weighted position and the total (orbital + spin) angular momentum
are conserved to round-off.  The accreted particles are reported; the caller removes them.

In a periodic box (``period`` > 0 along an axis) every sink-gas separation dx_a is the minimum
image, so a sink near a face accretes the gas across it and moves to the right centre of mass;
the caller wraps the sinks back into the box.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..tree.walk import min_image

# reason codes of AccretionResult.reason
NOT_NEAR = 0              # not inside any accretion radius
ACCRETED_INNER = 1        # inside f_acc r_acc: accreted without further checks
ACCRETED = 2              # passed the bound / angular-momentum / most-bound tests
REJECT_UNBOUND = 3        # criterion (a)
REJECT_ANGMOM = 4         # criterion (b)
REJECT_NOT_MOST_BOUND = 5  # criterion (c)
NOT_ACCRETABLE = 6        # excluded by the caller's mask
REASON_NAMES = {NOT_NEAR: "not_near", ACCRETED_INNER: "accreted_inner", ACCRETED: "accreted",
                REJECT_UNBOUND: "unbound", REJECT_ANGMOM: "angular_momentum",
                REJECT_NOT_MOST_BOUND: "not_most_bound", NOT_ACCRETABLE: "not_accretable"}


@dataclass
class AccretionResult:
    """Outcome of :func:`accrete`.

    ``accreted`` (N,) bool mask of the particles swallowed (remove them from the gas);
    ``indices`` the same as sorted indices; ``sink_index`` (N,) index of the receiving sink
    or -1; ``reason`` (N,) int8 code per particle (``REASON_NAMES``); ``dm`` (M,) mass each
    sink gained; ``n_accreted`` (M,) number of particles each sink gained.
    """
    accreted: np.ndarray
    indices: np.ndarray
    sink_index: np.ndarray
    reason: np.ndarray
    dm: np.ndarray
    n_accreted: np.ndarray


@njit(parallel=True, cache=True)
def _classify(xg, vg, mg, ok, xs, vs, ms, racc, f_acc, period, target, reason):
    ngas = mg.shape[0]
    p0, p1, p2 = period[0], period[1], period[2]
    nsink = ms.shape[0]
    for a in prange(ngas):
        target[a] = -1
        if not ok[a]:
            reason[a] = NOT_ACCRETABLE
            continue
        xa, ya, za = xg[0, a], xg[1, a], xg[2, a]
        vxa, vya, vza = vg[0, a], vg[1, a], vg[2, a]
        emin = np.inf            # most bound over all sinks
        jmin = -1
        ein = np.inf             # most bound among sinks whose r_acc contains a
        jin = -1
        einner = np.inf          # most bound among sinks whose f_acc r_acc contains a
        jinner = -1
        for j in range(nsink):
            dx = min_image(xa - xs[0, j], p0)
            dy = min_image(ya - xs[1, j], p1)
            dz = min_image(za - xs[2, j], p2)
            r2 = dx * dx + dy * dy + dz * dz
            dvx, dvy, dvz = vxa - vs[0, j], vya - vs[1, j], vza - vs[2, j]
            v2 = dvx * dvx + dvy * dvy + dvz * dvz
            if r2 > 0.0:
                e = 0.5 * v2 - (ms[j] + mg[a]) / np.sqrt(r2)
            else:
                e = -np.inf
            if e < emin:
                emin = e
                jmin = j
            if r2 < racc[j] * racc[j]:
                if e < ein:
                    ein = e
                    jin = j
                rin = f_acc * racc[j]
                if r2 < rin * rin and e < einner:
                    einner = e
                    jinner = j
        if jinner >= 0:
            target[a] = jinner
            reason[a] = ACCRETED_INNER
        elif jin < 0:
            reason[a] = NOT_NEAR
        elif not (ein < 0.0):
            reason[a] = REJECT_UNBOUND
        else:
            j = jin
            dx = min_image(xa - xs[0, j], p0)
            dy = min_image(ya - xs[1, j], p1)
            dz = min_image(za - xs[2, j], p2)
            dvx, dvy, dvz = vxa - vs[0, j], vya - vs[1, j], vza - vs[2, j]
            lx = dy * dvz - dz * dvy
            ly = dz * dvx - dx * dvz
            lz = dx * dvy - dy * dvx
            if lx * lx + ly * ly + lz * lz >= (ms[j] + mg[a]) * racc[j]:
                reason[a] = REJECT_ANGMOM
            elif jmin != j:
                reason[a] = REJECT_NOT_MOST_BOUND
            else:
                target[a] = j
                reason[a] = ACCRETED


@njit(cache=True)
def _absorb(target, xg, vg, mg, xs, vs, ms, spin, macc, dm_window, period, dm_out, count_out):
    """Add the particles with target >= 0 to their sinks (serial, index order)."""
    nsink = ms.shape[0]
    sm = np.zeros(nsink)
    smx = np.zeros((3, nsink))
    smv = np.zeros((3, nsink))
    sl = np.zeros((3, nsink))
    for a in range(target.shape[0]):
        j = target[a]
        if j < 0:
            continue
        ma = mg[a]
        dx = min_image(xg[0, a] - xs[0, j], period[0])
        dy = min_image(xg[1, a] - xs[1, j], period[1])
        dz = min_image(xg[2, a] - xs[2, j], period[2])
        dvx, dvy, dvz = vg[0, a] - vs[0, j], vg[1, a] - vs[1, j], vg[2, a] - vs[2, j]
        sm[j] += ma
        smx[0, j] += ma * dx
        smx[1, j] += ma * dy
        smx[2, j] += ma * dz
        smv[0, j] += ma * dvx
        smv[1, j] += ma * dvy
        smv[2, j] += ma * dvz
        sl[0, j] += ma * (dy * dvz - dz * dvy)
        sl[1, j] += ma * (dz * dvx - dx * dvz)
        sl[2, j] += ma * (dx * dvy - dy * dvx)
        count_out[j] += 1
    for j in range(nsink):
        if count_out[j] == 0:
            continue
        mnew = ms[j] + sm[j]
        X0, X1, X2 = smx[0, j] / mnew, smx[1, j] / mnew, smx[2, j] / mnew
        V0, V1, V2 = smv[0, j] / mnew, smv[1, j] / mnew, smv[2, j] / mnew
        spin[0, j] += sl[0, j] - mnew * (X1 * V2 - X2 * V1)
        spin[1, j] += sl[1, j] - mnew * (X2 * V0 - X0 * V2)
        spin[2, j] += sl[2, j] - mnew * (X0 * V1 - X1 * V0)
        xs[0, j] += X0
        xs[1, j] += X1
        xs[2, j] += X2
        vs[0, j] += V0
        vs[1, j] += V1
        vs[2, j] += V2
        ms[j] = mnew
        macc[j] += sm[j]
        dm_window[j] += sm[j]
        dm_out[j] = sm[j]


def as_period(period) -> np.ndarray:
    """(3,) float64 box period per axis, 0 along open axes (None: an open box)."""
    if period is None:
        return np.zeros(3)
    period = np.ascontiguousarray(period, dtype=np.float64)
    if period.shape != (3,) or np.any(period < 0.0) or not np.all(np.isfinite(period)):
        raise ValueError(f"period must be 3 finite numbers >= 0 (0 = open axis); got {period}")
    return period


def minimum_image(d, period):
    """Minimum-image separations ``d`` (3, ...) in a box of ``period`` (3,), 0 = open axis."""
    d = np.array(d, dtype=np.float64)
    for k in range(3):
        if period[k] > 0.0:
            d[k] -= period[k] * np.round(d[k] / period[k])
    return d


def check_f_acc(f_acc: float) -> float:
    f_acc = float(f_acc)
    if not (0.0 < f_acc <= 1.0):
        raise ValueError(f"f_acc must be in (0, 1] (fraction of r_acc inside which gas is accreted "
                         f"unconditionally; Phantom's default is 0.8); got {f_acc}")
    return f_acc


def classify_accretion(sinks, xyz, vxyz, m, f_acc: float = 0.8, accretable=None, period=None):
    """The accretion tests only (no change to anything): ``(sink_index (N,), reason (N,))``."""
    f_acc = check_f_acc(f_acc)
    sinks.validate()
    xg = np.ascontiguousarray(xyz, dtype=np.float64)
    vg = np.ascontiguousarray(vxyz, dtype=np.float64)
    mg = np.ascontiguousarray(m, dtype=np.float64)
    n = mg.shape[0]
    if xg.shape != (3, n) or vg.shape != (3, n):
        raise ValueError(f"gas xyz and vxyz must have shape (3, {n}); got {xg.shape}, {vg.shape}")
    if np.any(mg < 0.0):
        raise ValueError("gas masses must be >= 0")
    if accretable is None:
        ok = np.ones(n, dtype=np.bool_)
    else:
        ok = np.ascontiguousarray(accretable, dtype=np.bool_)
    if ok.shape != (n,):
        raise ValueError(f"accretable must be a boolean mask of shape ({n},)")
    target = np.full(n, -1, dtype=np.int64)
    reason = np.zeros(n, dtype=np.int8)
    if sinks.n and n:
        _classify(xg, vg, mg, ok, sinks.xyz, sinks.vxyz, sinks.m, sinks.r_acc, f_acc,
                  as_period(period), target, reason)
    elif n:
        reason[:] = np.where(ok, NOT_NEAR, NOT_ACCRETABLE)
    return target, reason


def accrete(sinks, xyz, vxyz, m, f_acc: float = 0.8, accretable=None,
            period=None) -> AccretionResult:
    """Test every gas particle against every sink and accrete those that pass (in place).

    Parameters
    ----------
    sinks : :class:`~starsph.sinks.SinkSet`, updated in place (m, xyz, vxyz, spin, macc,
        dm_window).
    xyz, vxyz, m : gas positions/velocities (3, N) and masses (N); not modified.
    f_acc : fraction of r_acc inside which accretion is unconditional, in (0, 1].
    accretable : optional (N,) bool mask (e.g. gas type and, with individual timesteps,
        active particles); others are never accreted.
    period : optional (3,) box period per axis (0 = open): separations are minimum images.

    Returns an :class:`AccretionResult`; remove ``result.indices`` from the gas.
    Cost O(N M), parallel over gas particles.
    """
    period = as_period(period)
    target, reason = classify_accretion(sinks, xyz, vxyz, m, f_acc, accretable, period)
    dm = np.zeros(sinks.n)
    count = np.zeros(sinks.n, dtype=np.int64)
    if np.any(target >= 0):
        _absorb(target, np.ascontiguousarray(xyz, dtype=np.float64),
                np.ascontiguousarray(vxyz, dtype=np.float64), np.ascontiguousarray(m, dtype=np.float64),
                sinks.xyz, sinks.vxyz, sinks.m, sinks.spin, sinks.macc, sinks.dm_window, period,
                dm, count)
    accreted = target >= 0
    return AccretionResult(accreted, np.flatnonzero(accreted), target, reason, dm, count)


def add_to_sink(sinks, j: int, xyz, vxyz, m, period=None) -> None:
    """Absorb the given gas particles (3, k), (3, k), (k,) into sink ``j`` unconditionally.

    Same conservative update as :func:`accrete` (used by sink formation).
    """
    m = np.ascontiguousarray(m, dtype=np.float64)
    target = np.full(m.shape[0], int(j), dtype=np.int64)
    dm = np.zeros(sinks.n)
    count = np.zeros(sinks.n, dtype=np.int64)
    _absorb(target, np.ascontiguousarray(xyz, dtype=np.float64),
            np.ascontiguousarray(vxyz, dtype=np.float64), m,
            sinks.xyz, sinks.vxyz, sinks.m, sinks.spin, sinks.macc, sinks.dm_window,
            as_period(period), dm, count)
