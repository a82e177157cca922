"""Sink creation: the Bate, Bonnell & Price (1995, MNRAS 277, 362 [BBP95], section 2.3) tests
as summarised by Price et al. (2018, PASA 35, e031 [P18], section 2.8.4), plus an optional
magnetic-support test, and the conservative conversion of a clump into a sink.

The candidate is the densest gas particle above rho_crit that is on its active step and not
near a sink (:func:`find_candidate`); its clump is the candidate plus its neighbours within
r_acc.  The criteria, evaluated in this order (every one is always evaluated and all failures
are reported; the first is the "failed criterion"):

``density``            rho_cand > rho_crit
``near_sink``          no existing sink within max(r_crit, r_acc of that sink)
``smoothing_length``   2 h_cand < r_acc (the clump is resolved inside the accretion radius)
``divv``               (div v)_cand < 0 (collapsing)
``thermal_support``    alpha_th = E_th/|E_grav| <= 1/2
``magnetic_support``   (only with ``magnetic=True``) alpha_eff = alpha_th + alpha_mag/2 <= 1/2
``rotational_support`` alpha_eff + beta_rot <= 1, beta_rot = E_rot/|E_grav|
``total_energy``       E_kin + E_th + E_grav (+ E_mag with ``magnetic=True``) < 0
``potential_minimum``  phi_cand <= phi of every neighbour

Energies of the clump (members a, b; centre-of-mass position and velocity x_cm, v_cm):

* E_grav = sum_{a<b} m_a m_b [phi(r_ab, h_a) + phi(r_ab, h_b)]/2, direct summation with the
  kernel softening of Price & Monaghan (2007, MNRAS 374, 1347) at softening = h
  (``soften_egrav=False``: Newtonian -m_a m_b/r_ab); no self-energy terms.
* E_kin = sum m |v - v_cm|^2 / 2 (centre-of-mass frame; Phantom uses the candidate's velocity).
* E_rot = L . I^-1 L / 2 with L = sum m (x - x_cm) x (v - v_cm) and I the inertia tensor
  about x_cm: the kinetic energy of the rigid rotation omega = I^-1 L that carries the
  clump's angular momentum.  It equals E_kin for rigid rotation (about any axis), is
  invariant under rotations of the frame, and never exceeds E_kin (the rigid rotation is the
  least-energy velocity field with that L; pseudo-inverse for a degenerate I).  Phantom
  instead builds E_rot from three per-axis components (``ptmass_create``, src/main/ptmass.F90).
* E_th: ``thermal="virial"`` (default) E_th = (3/2) sum m P/rho, the thermal term of the
  virial theorem (2 E_th = 3 int P dV; e.g. Chandrasekhar & Fermi 1953, ApJ 118, 116;
  McKee & Ostriker 2007, ARA&A 45, 565, eq. 3), whatever the EOS.  BBP95's alpha <= 1/2 is
  "twice the thermal virial term below |E_grav|".  ``thermal="internal"`` uses the caller's
  specific internal energy, E_th = sum m u: Phantom's choice, which for a barotropic EOS
  (u = (P/rho)/(gamma - 1)) is 10 P/rho per unit mass at gamma = 1.1 and infinite at
  gamma = 1, the likely reason its 1.2e4-particle collapse never forms a sink
  (``ptmass_create`` in Phantom's src/main/ptmass.F90; that SETUP=jet run, 12 043 particles,
  failed all 156 creation attempts; docs/physics.md).
* E_mag = sum m |B|^2 / (2 rho) (mu_0 = 1, ideal MHD; the volume term of the magnetic virial
  energy, surface terms neglected).

Magnetic support (motivation: Phantom issue #701, MHD runs form 3-4 times more sinks than hydro
because nothing in the tests knows about the field): in the virial theorem
2 E_kin + 2 E_th + E_mag + E_grav = 0 the magnetic energy enters with weight 1 against the
thermal energy's 2, so the magnetic analogue of alpha_th <= 1/2 is 2 E_th + E_mag <= |E_grav|,
i.e. alpha_eff = alpha_th + alpha_mag/2 <= 1/2; a cold clump then forms a sink only if
E_mag < |E_grav|, i.e. if it is magnetically supercritical.  alpha_eff replaces alpha in the
alpha + beta test and E_mag is added to E_tot.

Note: because E_rot <= E_kin, E_tot < 0 implies alpha_eff + beta_rot < 1, so a clump that fails
``rotational_support`` always fails ``total_energy`` too (BBP95's tests overlap); the failure
list in the diagnostics shows both.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .accretion import add_to_sink, as_period, minimum_image
from .gravity import kernel_tables, pair_phi_fr

CRITERIA = ("density", "near_sink", "smoothing_length", "divv", "thermal_support",
            "magnetic_support", "rotational_support", "total_energy", "potential_minimum")
THERMAL_MODES = ("virial", "internal")


@njit(cache=True)
def clump_egrav(idx, xyz, m, h, soften, radkern, breaks, phi_poly, phi_inv, force_poly,
                force_inv2):
    """sum over pairs of members idx of m_a m_b (phi(r, h_a) + phi(r, h_b))/2 (G = 1)."""
    n = idx.shape[0]
    e = 0.0
    for ii in range(n):
        a = idx[ii]
        for jj in range(ii + 1, n):
            b = idx[jj]
            dx = xyz[0, a] - xyz[0, b]
            dy = xyz[1, a] - xyz[1, b]
            dz = xyz[2, a] - xyz[2, b]
            r2 = dx * dx + dy * dy + dz * dz
            if soften:
                pa, _ = pair_phi_fr(r2, h[a], radkern, breaks, phi_poly, phi_inv, force_poly, force_inv2)
                pb, _ = pair_phi_fr(r2, h[b], radkern, breaks, phi_poly, phi_inv, force_poly, force_inv2)
                p = 0.5 * (pa + pb)
            else:
                p, _ = pair_phi_fr(r2, 0.0, radkern, breaks, phi_poly, phi_inv, force_poly, force_inv2)
            e += m[a] * m[b] * p
    return e


def _positive(name, value, allow_zero=False):
    value = float(value)
    ok = value >= 0.0 if allow_zero else value > 0.0
    if not (ok and np.isfinite(value)):
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'}; got {value}")
    return value


def neighbours_within(icand: int, xyz, radius: float, period=None) -> np.ndarray:
    """Indices (excluding ``icand``) within ``radius`` of particle ``icand``; brute force O(N)
    (once per candidate); ``period`` (3,), 0 = open axis, for minimum-image separations."""
    xyz = np.asarray(xyz)
    d2 = np.sum(minimum_image(xyz - xyz[:, icand:icand + 1], as_period(period)) ** 2, axis=0)
    sel = d2 < float(radius) ** 2
    sel[icand] = False
    return np.flatnonzero(sel)


def _min_sink_ratio(x, sinks, r_crit, period):
    """(smallest distance to a sink, True if inside max(r_crit, r_acc) of any sink)."""
    if sinks is None or sinks.n == 0:
        return np.inf, False
    dx = minimum_image(sinks.xyz - np.asarray(x, dtype=np.float64).reshape(3, 1), period)
    d = np.sqrt(np.sum(dx ** 2, axis=0))
    return float(d.min()), bool(np.any(d < np.maximum(r_crit, sinks.r_acc)))


def find_candidate(rho, rho_crit: float, eligible=None, xyz=None, sinks=None,
                   r_crit: float = 0.0, period=None) -> int:
    """Index of the densest particle with rho > rho_crit, or -1.

    ``eligible``: optional (N,) bool mask (gas, active on this step).  With ``xyz`` and
    ``sinks`` given, particles within max(r_crit, r_acc) of a sink (minimum image in a box of
    ``period``) are skipped (Phantom's candidate search).
    """
    period = as_period(period)
    rho = np.asarray(rho)
    ok = rho > float(rho_crit)
    if eligible is not None:
        ok &= np.asarray(eligible, dtype=bool)
    if xyz is not None and sinks is not None and sinks.n:
        xyz = np.asarray(xyz)
        for j in range(sinks.n):
            d2 = np.sum(minimum_image(xyz - sinks.xyz[:, j:j + 1], period) ** 2, axis=0)
            ok &= d2 >= max(float(r_crit), float(sinks.r_acc[j])) ** 2
    if not np.any(ok):
        return -1
    cand = np.flatnonzero(ok)
    return int(cand[np.argmax(rho[cand])])


def clump_members(icand: int, neighbours) -> np.ndarray:
    """The candidate followed by its (unique) neighbours, as int64 indices."""
    neighbours = np.asarray(neighbours, dtype=np.int64).ravel()
    rest = np.unique(neighbours[neighbours != icand])
    return np.concatenate([np.array([icand], dtype=np.int64), rest])


def clump_energies(idx, xyz, vxyz, m, h, rho, pressure=None, u=None, B=None,
                   thermal: str = "virial", kernel: str = "cubic", soften_egrav: bool = True):
    """Energies of the clump with member indices ``idx`` (see the module docstring).

    Returns a dict with E_grav, E_kin, E_rot, E_th, E_mag (0 without B), mass, x_cm (3,),
    v_cm (3,), L (3,) (internal angular momentum about the centre of mass).
    """
    if thermal not in THERMAL_MODES:
        raise ValueError(f"thermal must be one of {THERMAL_MODES}; got {thermal!r}")
    idx = np.ascontiguousarray(idx, dtype=np.int64)
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    mc = np.asarray(m, dtype=np.float64)[idx]
    if np.any(mc < 0.0):
        raise ValueError("particle masses must be >= 0")
    M = mc.sum()
    xc = xyz[:, idx]
    vc = np.asarray(vxyz, dtype=np.float64)[:, idx]
    x_cm = (mc * xc).sum(axis=1) / M
    v_cm = (mc * vc).sum(axis=1) / M
    dx = xc - x_cm[:, None]
    dv = vc - v_cm[:, None]
    e_kin = 0.5 * float(np.sum(mc * np.sum(dv * dv, axis=0)))
    L = (mc * np.cross(dx, dv, axis=0)).sum(axis=1)
    r2 = np.sum(dx * dx, axis=0)
    inertia = np.eye(3) * np.sum(mc * r2) - (mc * dx) @ dx.T
    omega = np.linalg.pinv(inertia) @ L               # rigid rotation carrying L
    e_rot = max(0.0, 0.5 * float(L @ omega))
    rhoc = np.asarray(rho, dtype=np.float64)[idx]
    if thermal == "virial":
        if pressure is None:
            raise ValueError("thermal='virial' needs the pressure array (E_th = 3/2 sum m P/rho)")
        e_th = 1.5 * float(np.sum(mc * np.asarray(pressure, dtype=np.float64)[idx] / rhoc))
    else:
        if u is None:
            raise ValueError("thermal='internal' needs the specific internal energy u (E_th = sum m u)")
        e_th = float(np.sum(mc * np.asarray(u, dtype=np.float64)[idx]))
    e_mag = 0.0
    if B is not None:
        Bc = np.asarray(B, dtype=np.float64)[:, idx]
        e_mag = 0.5 * float(np.sum(mc * np.sum(Bc * Bc, axis=0) / rhoc))
    e_grav = float(clump_egrav(idx, xyz, np.ascontiguousarray(m, dtype=np.float64),
                               np.ascontiguousarray(h, dtype=np.float64), bool(soften_egrav),
                               *kernel_tables(kernel)))
    return {"E_grav": e_grav, "E_kin": e_kin, "E_rot": e_rot, "E_th": e_th, "E_mag": e_mag,
            "mass": float(M), "x_cm": x_cm, "v_cm": v_cm, "L": L}


def check_creation(icand: int, neighbours, xyz, vxyz, m, h, rho, divv, poten, sinks=None, *,
                   rho_crit: float, r_acc: float, r_crit: float = 0.0, pressure=None, u=None,
                   B=None, thermal: str = "virial", magnetic: bool = False,
                   kernel: str = "cubic", soften_egrav: bool = True, period=None):
    """Evaluate the sink-creation criteria for candidate ``icand`` (see the module docstring).

    Parameters
    ----------
    icand : index of the candidate gas particle.
    neighbours : indices of its neighbours within r_acc (the candidate itself may be included).
    xyz, vxyz : (3, N) positions and velocities (with individual timesteps pass velocities
        predicted to the current time for inactive neighbours).
    m, h, rho, divv : (N,) masses, smoothing lengths, densities, velocity divergences.
    poten : (N,) gravitational potential per unit mass (gas self-gravity + sinks).
    sinks : the existing :class:`~starsph.sinks.SinkSet` (or None).
    rho_crit, r_acc, r_crit : threshold density, accretion radius of the new sink, exclusion
        radius around existing sinks.
    pressure, u : (N,) pressure (``thermal="virial"``) or specific internal energy
        (``thermal="internal"``).
    B : optional (3, N) magnetic field (mu_0 = 1); ``magnetic=True`` turns on the
        magnetic-support criterion (requires B).
    period : optional (3,) box period per axis (0 = open): the clump is taken in the minimum
        image about the candidate, so one that straddles a face is the same clump.

    Returns ``(accepted, failed_criterion, diagnostics)``: ``failed_criterion`` is the first
    failed name of :data:`CRITERIA` ("" if accepted); ``diagnostics`` holds every quantity
    tested, ``"failed"`` (the list of all failed criteria, in order) and ``"members"`` (the
    clump's particle indices, candidate first).
    """
    rho_crit = _positive("rho_crit", rho_crit, allow_zero=True)
    r_acc = _positive("r_acc (accretion radius of new sinks)", r_acc)
    r_crit = _positive("r_crit (no new sink within r_crit of an existing one)", r_crit, allow_zero=True)
    if magnetic and B is None:
        raise ValueError("magnetic=True needs the magnetic field B (3, N)")
    icand = int(icand)
    idx = clump_members(icand, neighbours)
    period = as_period(period)
    xyz = local_positions(xyz, icand, period)
    rho = np.asarray(rho, dtype=np.float64)
    h = np.asarray(h, dtype=np.float64)
    poten = np.asarray(poten, dtype=np.float64)
    en = clump_energies(idx, xyz, vxyz, m, h, rho, pressure, u, B, thermal, kernel, soften_egrav)
    egrav_abs = abs(en["E_grav"])
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha_th = en["E_th"] / egrav_abs if egrav_abs > 0 else np.inf
        alpha_mag = en["E_mag"] / egrav_abs if egrav_abs > 0 else np.inf
        beta = en["E_rot"] / egrav_abs if egrav_abs > 0 else np.inf
    alpha_eff = alpha_th + 0.5 * alpha_mag if magnetic else alpha_th
    e_tot = en["E_kin"] + en["E_th"] + en["E_grav"] + (en["E_mag"] if magnetic else 0.0)
    d_sink, near = _min_sink_ratio(xyz[:, icand], sinks, r_crit, period)
    neigh = idx[1:]
    phi_min_neigh = float(poten[neigh].min()) if neigh.size else np.inf
    tests = {
        "density": rho[icand] > rho_crit,
        "near_sink": not near,
        "smoothing_length": 2.0 * h[icand] < r_acc,
        "divv": float(np.asarray(divv)[icand]) < 0.0,
        "thermal_support": alpha_th <= 0.5,
        "magnetic_support": (alpha_eff <= 0.5) if magnetic else True,
        "rotational_support": alpha_eff + beta <= 1.0,
        "total_energy": e_tot < 0.0,
        "potential_minimum": poten[icand] <= phi_min_neigh,
    }
    failed = [name for name in CRITERIA if not tests[name]]
    diag = dict(en)
    diag.update({
        "rho": float(rho[icand]), "rho_crit": rho_crit, "d_sink_min": d_sink, "r_crit": r_crit,
        "h": float(h[icand]), "r_acc": r_acc, "divv": float(np.asarray(divv)[icand]),
        "alpha_th": float(alpha_th), "alpha_mag": float(alpha_mag), "alpha_eff": float(alpha_eff),
        "beta_rot": float(beta), "E_tot": float(e_tot), "poten": float(poten[icand]),
        "poten_min_neighbours": phi_min_neigh, "n_members": int(idx.size), "members": idx,
        "thermal": thermal, "magnetic": bool(magnetic), "failed": failed,
    })
    return (not failed), (failed[0] if failed else ""), diag


def local_positions(xyz, icand: int, period) -> np.ndarray:
    """Positions (3, N) as minimum images about particle ``icand`` (a copy when periodic)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    if not np.any(period > 0.0):
        return xyz
    x0 = xyz[:, icand:icand + 1]
    return x0 + minimum_image(xyz - x0, period)


def form_sink(sinks, members, xyz, vxyz, m, r_acc: float, h_soft: float = 0.0,
              time: float = 0.0, icand: int | None = None, period=None) -> int:
    """Turn the gas particles ``members`` into one new sink, appended to ``sinks``; returns its index.

    The sink gets the members' total mass, centre of mass, centre-of-mass velocity and, as
    spin, their angular momentum about the centre of mass, so mass, momentum, the mass-weighted
    position and angular momentum are conserved to round-off.  It is built as a zero-mass
    sink at the candidate (``icand``, default the first member) that absorbs every member with
    the update of :mod:`starsph.sinks.accretion`; ``macc`` = the clump mass, ``t_form`` = time.
    The caller removes ``members`` from the gas.  In a periodic box (``period``) the members
    are taken as minimum images about the candidate; the caller wraps the sink into the box.
    """
    r_acc = _positive("r_acc (accretion radius of new sinks)", r_acc)
    h_soft = _positive("h_soft (softening of the new sink; 0 = unsoftened)", h_soft, allow_zero=True)
    members = np.asarray(members, dtype=np.int64).ravel()
    if members.size == 0:
        raise ValueError("form_sink needs at least one member particle")
    if np.unique(members).size != members.size:
        raise ValueError("form_sink: members contains duplicate indices")
    xyz = np.asarray(xyz, dtype=np.float64)
    vxyz = np.asarray(vxyz, dtype=np.float64)
    m = np.asarray(m, dtype=np.float64)
    i0 = members[0] if icand is None else int(icand)
    j = sinks.append(xyz[:, i0], vxyz[:, i0], 0.0, r_acc, h_soft=h_soft, macc=0.0, t_form=time)
    add_to_sink(sinks, j, xyz[:, members], vxyz[:, members], m[members], period)
    sinks.dm_window[j] = 0.0            # the formation mass is not an accretion rate
    return j
