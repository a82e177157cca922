"""Optional merging of sink particles (Phantom's ptmass merging: Price et al. 2018, PASA 35,
e031, section 2.8; sinks after Bate, Bonnell & Price 1995, MNRAS 277, 362).

Two sinks i, j at separation r (relative velocity v) are merged if

* r < ``merge_radius_unconditional`` (Phantom ``r_merge_uncond``; default 0, i.e. never), or
* r < ``merge_radius`` (Phantom ``r_merge_cond``) and, with ``require_bound`` (the default),
  the pair is bound:  E = mu v^2 / 2 + m_i m_j phi(r) < 0,  mu = m_i m_j / (m_i + m_j),
  with phi the sink-sink pair potential of :mod:`starsph.sinks.gravity` (softening length
  ``h_soft_sinksink`` and ``kernel``; -1/r when unsoftened, G = 1).  Coincident unsoftened
  sinks count as bound (E = -inf).

All tests use the sink state at the start of the call.  Candidate pairs are then taken closest
first (ties by index), and a sink takes part in at most one merger per call: a chain or cluster
needs further calls to cascade (call once per step, or loop until ``len(result) == 0``).

With dx = x_j - x_i, dv = v_j - v_i, M = m_i + m_j the merged sink has

    m = M,  x = x_i + (m_j/M) dx,  v = v_i + (m_j/M) dv,  S = S_i + S_j + mu dx x dv,

i.e. the centre of mass and its velocity, and the spin gains the pair's orbital angular
momentum about its centre of mass, so mass, linear momentum, the mass-weighted position and the
total (orbital + spin) angular momentum about the origin are conserved to round-off.  ``macc``,
``dm_window`` and ``mdot`` are summed; ``r_acc`` and ``h_soft`` are the larger of the two; the
merged sink keeps the slot, ``id``, ``t_form`` and ``t_window`` of the older sink (earlier
``t_form``; ties: the more massive, then the lower id).  The other sink is removed; ids are not
reused.  Cost O(n^2) in the number of sinks (plain Python; n is small).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .gravity import kernel_tables, pair_phi_fr
from .sinkset import SinkSet


@dataclass
class MergeResult:
    """Outcome of :func:`merge_sinks`, one entry per merger in the order performed.

    ``kept_id`` id of the surviving sink, ``absorbed_id`` id of the removed one,
    ``separation`` their separation and ``energy`` the pair energy E (before merging), and
    ``unconditional`` whether the pair was inside ``merge_radius_unconditional`` (no bound
    test).  ``len(result)`` is the number of mergers; :meth:`records` gives the tuples
    ``(kept_id, absorbed_id, separation, E)`` for logging.
    """
    kept_id: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    absorbed_id: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    separation: np.ndarray = field(default_factory=lambda: np.zeros(0))
    energy: np.ndarray = field(default_factory=lambda: np.zeros(0))
    unconditional: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    def __len__(self) -> int:
        return int(self.kept_id.shape[0])

    def records(self) -> list[tuple[int, int, float, float]]:
        return [(int(k), int(a), float(r), float(e)) for k, a, r, e in
                zip(self.kept_id, self.absorbed_id, self.separation, self.energy)]


def _number(value, name: str, positive: bool, meaning: str = "") -> float:
    """``value`` as a finite float, > 0 (``positive``) or >= 0, else a ValueError naming it."""
    bound = "> 0" if positive else ">= 0"
    message = f"{name} must be a finite number {bound}{meaning}; got {value!r}"
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(message) from None
    if not (math.isfinite(x) and (x > 0.0 if positive else x >= 0.0)):
        raise ValueError(message)
    return x


def _check_params(merge_radius, merge_radius_unconditional, require_bound, h_soft_sinksink,
                  kernel):
    rm = _number(merge_radius, "merge_radius", True)
    ru = _number(merge_radius_unconditional, "merge_radius_unconditional", False, " (0 = none)")
    if ru > rm:
        raise ValueError(f"merge_radius_unconditional ({ru}) must be <= merge_radius ({rm})")
    if not isinstance(require_bound, (bool, np.bool_)):
        raise ValueError(f"require_bound must be True or False; got {require_bound!r}")
    eps = _number(h_soft_sinksink, "h_soft_sinksink", False, " (0 = unsoftened)")
    try:
        tables = kernel_tables(kernel)
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"kernel: {exc}") from None
    return rm, ru, bool(require_bound), eps, tables


def pair_energy(sinks: SinkSet, i: int, j: int, h_soft_sinksink: float = 0.0,
                kernel: str = "cubic", _tables=None) -> tuple[float, float]:
    """``(separation, E)`` of sinks i, j: E = mu v_rel^2/2 + m_i m_j phi(r) (G = 1)."""
    tables = kernel_tables(kernel) if _tables is None else _tables
    dx = sinks.xyz[:, j] - sinks.xyz[:, i]
    dv = sinks.vxyz[:, j] - sinks.vxyz[:, i]
    r2 = float(dx @ dx)
    mi, mj = float(sinks.m[i]), float(sinks.m[j])
    mtot = mi + mj
    mu = mi * mj / mtot if mtot > 0.0 else 0.0
    eps = float(h_soft_sinksink)
    if r2 <= 0.0 and eps == 0.0:
        phi = -math.inf if mi * mj > 0.0 else 0.0
    else:
        phi = mi * mj * float(pair_phi_fr(r2, eps, *tables)[0])
    return math.sqrt(r2), 0.5 * mu * float(dv @ dv) + phi


def _older(sinks: SinkSet, i: int, j: int) -> bool:
    """True if sink i is the older one (earlier t_form; ties: more massive, then lower id)."""
    key_i = (sinks.t_form[i], -sinks.m[i], sinks.id[i])
    key_j = (sinks.t_form[j], -sinks.m[j], sinks.id[j])
    return key_i < key_j


def _merge_into(s: SinkSet, k: int, a: int) -> None:
    """Merge sink a into sink k in place (sink a is left for the caller to remove)."""
    mk, ma = s.m[k], s.m[a]
    mtot = mk + ma
    dx = s.xyz[:, a] - s.xyz[:, k]
    dv = s.vxyz[:, a] - s.vxyz[:, k]
    if mtot > 0.0:
        w = ma / mtot
        mu = mk * ma / mtot
    else:                                   # two massless sinks: midpoint, no orbital spin
        w, mu = 0.5, 0.0
    s.spin[:, k] += s.spin[:, a] + mu * np.cross(dx, dv)
    s.xyz[:, k] += w * dx
    s.vxyz[:, k] += w * dv
    s.m[k] = mtot
    s.macc[k] += s.macc[a]
    s.dm_window[k] += s.dm_window[a]
    s.mdot[k] += s.mdot[a]
    s.r_acc[k] = max(s.r_acc[k], s.r_acc[a])
    s.h_soft[k] = max(s.h_soft[k], s.h_soft[a])


def merge_sinks(sinks: SinkSet, merge_radius: float, *, require_bound: bool = True,
                merge_radius_unconditional: float = 0.0, h_soft_sinksink: float = 0.0,
                kernel: str = "cubic") -> MergeResult:
    """Merge close (bound) pairs of sinks in place; see the module docstring for the rules.

    Parameters
    ----------
    sinks : :class:`~starsph.sinks.SinkSet`, modified in place (merged sinks replace the older
        member of each pair; the other is removed).
    merge_radius : separation below which a pair may merge (> 0, finite).
    require_bound : also require E < 0 for separations >= ``merge_radius_unconditional``.
    merge_radius_unconditional : separation below which pairs merge without the bound test
        (0 <= it <= merge_radius; 0 = none).
    h_soft_sinksink, kernel : the pair potential's softening, as in
        :func:`starsph.sinks.gravity.sink_sink_accel`.

    Returns a :class:`MergeResult`.  One pass: each sink merges at most once per call.
    """
    rm, ru, require_bound, eps, tables = _check_params(
        merge_radius, merge_radius_unconditional, require_bound, h_soft_sinksink, kernel)
    if not isinstance(sinks, SinkSet):
        raise ValueError(f"sinks must be a SinkSet; got {type(sinks).__name__}")
    sinks.validate()
    n = sinks.n
    cand = []                                # (r, i, j, E, unconditional)
    for i in range(n):
        for j in range(i + 1, n):
            r, e = pair_energy(sinks, i, j, eps, _tables=tables)
            if not (r < rm):
                continue
            uncond = r < ru
            if uncond or not require_bound or e < 0.0:
                cand.append((r, i, j, e, uncond))
    cand.sort(key=lambda c: (c[0], c[1], c[2]))
    used = np.zeros(n, dtype=bool)
    kept, absorbed, sep, energy, unc, remove = [], [], [], [], [], []
    for r, i, j, e, uncond in cand:
        if used[i] or used[j]:
            continue
        used[i] = used[j] = True
        k, a = (i, j) if _older(sinks, i, j) else (j, i)
        kept.append(sinks.id[k])
        absorbed.append(sinks.id[a])
        sep.append(r)
        energy.append(e)
        unc.append(uncond)
        remove.append(a)
        _merge_into(sinks, k, a)
    if remove:
        sinks.remove(remove)
    return MergeResult(np.asarray(kept, dtype=np.int64), np.asarray(absorbed, dtype=np.int64),
                       np.asarray(sep, dtype=np.float64), np.asarray(energy, dtype=np.float64),
                       np.asarray(unc, dtype=bool))
