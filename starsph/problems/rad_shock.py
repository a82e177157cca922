"""Sub- and supercritical radiating shocks (Ensman 1994, ApJ 424, 275; Whitehouse & Bate 2004,
MNRAS 350, 1078, "WB04"; Zel'dovich & Raizer 1967, Physics of Shock Waves and High-Temperature
Hydrodynamic Phenomena, ch. VII; Mihalas & Mihalas 1984, Foundations of Radiation
Hydrodynamics).

Ensman's set-up is gas driven into a wall (the piston problem).  Here two streams collide at
x = 0 in a long, thin periodic box: by symmetry the collision plane is a wall (no mass,
momentum or radiative flux through it), and |x| is the distance from the wall.  Each stream is
uniform over ``length``; beyond it its speed falls linearly to zero at the periodic edge over
``ramp`` (a periodic box must hold a diverging flow somewhere: the ramp spreads it over its
width instead of opening a vacuum, whose smoothing lengths would outgrow the thin box).  The
periodic edge is a plane of symmetry too, so it is an insulating, reflecting far boundary.

References computed here:

- :func:`jump_conditions`: the Rankine-Hugoniot state behind a shock reflected from a wall
  (the downstream gas at rest).  Mass and momentum hold across the whole radiating structure
  whatever the energy exchange (the radiation pressure is negligible and off by default);
  the energy condition gives the adiabatic T2, which a subcritical shock reaches far behind
  its front (Zel'dovich & Raizer ch. VII);
- :func:`precursor_estimate`: the pre-shock gas temperature of a subcritical shock, heated by
  the flux 2 sigma T2^4 / sqrt(3) from the front, T_- = (gamma - 1) mu m_H / (rho1 W k_B)
  * 2 sigma T2^4 / sqrt(3) (Zel'dovich & Raizer ch. VII; Mihalas & Mihalas 1984), and
  the critical speed at which T_- reaches T2.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import constants
from ..config import DENSITY, LENGTH, TIME, VELOCITY, to_code
from ..ics.lattice import lattice, lattice_spacing_factor
from ..particles import ParticleSet
from ..state import Box, SimState
from ._report import pyplot, run_snapshots

SIGMA_SB = constants.a_rad * constants.c / 4.0


def _kelvin(q) -> float:
    return float(getattr(q, "value", q))


def geometry(cfg) -> dict:
    """Code-unit geometry: cell side a, length, ramp, half-box Lh, width W, cells along the
    half-box and across."""
    prob, units = cfg.problem, cfg.units.code_units()
    length = to_code(prob.length, units, LENGTH)
    u = to_code(prob.velocity, units, VELOCITY)
    ramp = (u * to_code(cfg.time.t_end, units, TIME) if prob.ramp is None
            else to_code(prob.ramp, units, LENGTH))
    a = length / prob.resolution
    nhalf = prob.resolution + max(1, int(math.ceil(ramp / a - 1e-9)))
    return {"a": a, "length": length, "ramp": (nhalf - prob.resolution) * a,
            "half": nhalf * a, "nhalf": nhalf, "width": prob.width * a, "u": u,
            "rho": to_code(prob.rho, units, DENSITY)}


def initial_conditions(cfg, phys) -> SimState:
    g = geometry(cfg)
    w = 0.5 * g["width"]
    n = cfg.problem.width
    xyz = lattice("close_packed", (-g["half"], -w, -w), (g["half"], w, w), (2 * g["nhalf"], n, n))
    npart = xyz.shape[1]
    mass = g["rho"] * 2.0 * g["half"] * g["width"] ** 2 / npart
    dx = g["a"] / lattice_spacing_factor("close_packed")
    p = ParticleSet.from_arrays(xyz, mass, phys.hfact * dx)
    ax = np.abs(xyz[0])
    p.vxyz[0] = -np.sign(xyz[0]) * g["u"] * np.clip((g["half"] - ax) / g["ramp"], 0.0, 1.0)
    p.u[:] = phys.radiation.gas.u_of_temperature(_kelvin(cfg.problem.temperature))
    return SimState(particles=p, box=Box((-g["half"], -w, -w), (g["half"], w, w)))


# ---------------------------------------------------------------------------------------------
# the references, in cgs

def cgs_parameters(cfg) -> dict:
    """rho1 (g/cm3), u (cm/s), T1 (K), gamma, mu, kappa (cm2/g) of the run."""
    units = cfg.units.code_units()
    prob = cfg.problem
    return {"rho1": to_code(prob.rho, units, DENSITY) * units.udens,
            "u": to_code(prob.velocity, units, VELOCITY) * units.uvel,
            "T1": _kelvin(prob.temperature), "gamma": cfg.eos.gamma, "mu": cfg.eos.resolved_mu,
            "kappa": float(to_code(cfg.radiation.opacity.kappa, units, (2, -1, 0))
                           * units.udist ** 2 / units.umass)}


def jump_conditions(rho1, u, T1, gamma, mu) -> dict:
    """The shock reflected from a wall by gas arriving at speed u (Rankine-Hugoniot; e.g.
    Zel'dovich & Raizer ch. I): the speed relative to the upstream gas
    W = (gamma + 1) u / 4 + sqrt(((gamma + 1) u / 4)^2 + c1^2), the front's speed from the
    wall D = W - u, rho2 = rho1 W / D, P2 = P1 + rho1 W u and T2 = P2 mu m_H / (rho2 k_B)."""
    R = constants.k_B / (mu * constants.m_H)
    P1 = rho1 * R * T1
    c1 = math.sqrt(gamma * R * T1)
    q = 0.25 * (gamma + 1.0) * u
    W = q + math.sqrt(q * q + c1 * c1)
    rho2 = rho1 * W / (W - u)
    P2 = P1 + rho1 * W * u
    return {"W": W, "D": W - u, "rho2": rho2, "P2": P2, "T2": P2 / (rho2 * R), "P1": P1}


def precursor_estimate(rho1, u, T1, gamma, mu) -> dict:
    """Zel'dovich & Raizer's (ch. VII) estimate for a subcritical shock: the flux
    2 sigma T2^4 / sqrt(3) the front emits heats the gas that flows in, rho1 W c_v T_-,
    c_v = k_B / ((gamma - 1) mu m_H), so T_- = (gamma - 1) mu m_H 2 sigma T2^4 /
    (sqrt(3) rho1 W k_B); T2 and W from :func:`jump_conditions`.  The shock is supercritical
    where this reaches T2: ``u_critical`` solves T_-(u) = T2(u) (bisection in log u)."""
    def tminus(v):
        j = jump_conditions(rho1, v, T1, gamma, mu)
        R = constants.k_B / (mu * constants.m_H)
        return ((gamma - 1.0) * 2.0 * SIGMA_SB * j["T2"] ** 4
                / (math.sqrt(3.0) * rho1 * j["W"] * R)), j["T2"]
    T_minus, T2 = tminus(u)
    lo, hi = 1e3, 1e8
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        tm, t2 = tminus(mid)
        lo, hi = (mid, hi) if tm < t2 else (lo, mid)
    return {"T_minus": T_minus, "T2": T2, "u_critical": math.sqrt(lo * hi)}


# ---------------------------------------------------------------------------------------------
# measurements on a snapshot

def profiles(snap, cfg) -> dict:
    """Per-particle arrays in cgs against the distance from the wall |x|: d (cm), rho, inflow
    speed (v towards the wall), P, T_gas, T_rad, h."""
    p, units = snap.particles, snap.units
    x = p.xyz[0]
    rho = p.rho * units.udens
    return {"d": np.abs(x) * units.udist, "rho": rho,
            "v_in": -np.sign(x) * p.vxyz[0] * units.uvel,
            "P": (cfg.eos.gamma - 1.0) * rho * p.u * units.uergg,
            "T_gas": np.asarray(p.temperature), "T_rad": np.asarray(p.radiation_temperature),
            "h": p.h * units.udist}


def binned(d, values, edges):
    """Mean of ``values`` in the bins ``edges`` of d (NaN where a bin is empty)."""
    idx = np.digitize(d, edges) - 1
    ok = (idx >= 0) & (idx < edges.size - 1)
    count = np.bincount(idx[ok], minlength=edges.size - 1)
    total = np.bincount(idx[ok], weights=values[ok], minlength=edges.size - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def shock_state(snap, cfg) -> dict:
    """The front and the states either side of it (cgs): x_s, where the binned inflow speed
    first reaches u/2 from the wall (bins of half the lattice's cell side); the downstream
    medians over 0.2 x_s < |x| < 0.7 x_s (away from the wall's own heating and from the
    front); the foot of the front x_foot, where the binned density beyond x_s falls below
    rho1 + 0.05 (rho2 - rho1), and there the pre-shock temperatures T_pre (gas) and T_pre_rad;
    the spike T_max, the largest binned T_gas between the wall side of the front
    (0.7 x_s) and x_foot."""
    q = cgs_parameters(cfg)
    pr = profiles(snap, cfg)
    g = geometry(cfg)
    a = g["a"] * snap.units.udist
    edges = np.arange(0.0, g["half"] * snap.units.udist + a, 0.5 * a)
    mid = 0.5 * (edges[1:] + edges[:-1])
    v = binned(pr["d"], pr["v_in"], edges)
    above = np.flatnonzero(np.nan_to_num(v, nan=0.0) >= 0.5 * q["u"])
    if above.size == 0 or above[0] == 0:
        raise ValueError(f"rad_shock: no shock front found at t = {snap.time:g}")
    k = above[0]
    x_s = float(np.interp(0.5 * q["u"], [v[k - 1], v[k]], [mid[k - 1], mid[k]]))
    down = (pr["d"] > 0.2 * x_s) & (pr["d"] < 0.7 * x_s)
    if not np.any(down):
        raise ValueError(f"rad_shock: the front (x_s = {x_s:.3g} cm) has no downstream "
                         f"particles yet at t = {snap.time:g}")
    rho2 = float(np.median(pr["rho"][down]))
    keep = np.isfinite(binned(pr["d"], pr["rho"], edges))
    mid, rho_b = mid[keep], binned(pr["d"], pr["rho"], edges)[keep]
    T_b = binned(pr["d"], pr["T_gas"], edges)[keep]
    Tr_b = binned(pr["d"], pr["T_rad"], edges)[keep]
    level = q["rho1"] + 0.05 * (rho2 - q["rho1"])
    low = np.flatnonzero((mid > x_s) & (rho_b < level))
    if low.size == 0:
        raise ValueError(f"rad_shock: no upstream gas ahead of the front at t = {snap.time:g}")
    f = low[0]
    w = (rho_b[f - 1] - level) / (rho_b[f - 1] - rho_b[f])
    x_foot = float(mid[f - 1] + w * (mid[f] - mid[f - 1]))
    front = (mid > 0.7 * x_s) & (mid <= x_foot)
    return {"x_s": x_s, "rho2": rho2,
            "P2": float(np.median(pr["P"][down])), "T2": float(np.median(pr["T_gas"][down])),
            "T2_rad": float(np.median(pr["T_rad"][down])),
            "v2": float(np.median(pr["v_in"][down])), "x_foot": x_foot,
            "T_pre": float(T_b[f - 1] + w * (T_b[f] - T_b[f - 1])),
            "T_pre_rad": float(Tr_b[f - 1] + w * (Tr_b[f] - Tr_b[f - 1])),
            "T_max": float(np.max(T_b[front])) if np.any(front) else float("nan"),
            "n_down": int(down.sum())}


# ---------------------------------------------------------------------------------------------
# the figure

def report(run_dir, cfg) -> list:
    """T_gas, T_rad and density against the distance from the wall at each snapshot, with the
    Rankine-Hugoniot T2 and rho2 and Zel'dovich & Raizer's T_-; the middle panel is the last
    snapshot near its front, each particle a dot."""
    from ..io.snapshot import read_snapshot
    plt = pyplot()
    snaps = [read_snapshot(s) for s in run_snapshots(run_dir, cfg)]
    snaps = [s for s in snaps if s.time > 0]
    if not snaps:
        return []
    q = cgs_parameters(cfg)
    jump = jump_conditions(q["rho1"], q["u"], q["T1"], q["gamma"], q["mu"])
    est = precursor_estimate(q["rho1"], q["u"], q["T1"], q["gamma"], q["mu"])
    subcritical = est["T_minus"] < jump["T2"]
    g = geometry(cfg)
    units = snaps[0].units
    length = g["length"] * units.udist
    a = g["a"] * units.udist
    edges = np.arange(0.0, g["half"] * units.udist + a, 0.5 * a)
    mid = 0.5 * (edges[1:] + edges[:-1])
    fig, (ax_t, ax_z, ax_r) = plt.subplots(3, 1, figsize=(7, 9.5), constrained_layout=True)
    for k, snap in enumerate(snaps):
        pr = profiles(snap, cfg)
        colour = f"C{k % 10}"
        ax_t.plot(mid, binned(pr["d"], pr["T_gas"], edges), "-", lw=1, color=colour,
                  label=f"t = {snap.time * units.utime:.3g} s")
        ax_t.plot(mid, binned(pr["d"], pr["T_rad"], edges), "--", lw=1, color=colour)
        ax_r.plot(mid, binned(pr["d"], pr["rho"], edges), "-", lw=1, color=colour)
    for ax in (ax_t, ax_z):
        ax.axhline(jump["T2"], color="k", ls=":", lw=1,
                   label=f"adiabatic RH T2 = {jump['T2']:.0f} K")
        if subcritical:
            ax.axhline(est["T_minus"], color="grey", ls="-.", lw=1,
                       label=f"ZR T_- = {est['T_minus']:.0f} K")
    ax_t.set_ylabel("T [K] (gas solid, radiation dashed)")
    ax_t.set_xlim(0.0, length)
    ax_t.legend(fontsize=7, ncol=2)
    try:
        last = shock_state(snaps[-1], cfg)
    except ValueError:                    # no front yet: the figure without its numbers
        last = None
    pr = profiles(snaps[-1], cfg)
    ax_z.plot(pr["d"], pr["T_gas"], ".", ms=1, color="tab:red", label="T_gas (particles)")
    ax_z.plot(pr["d"], pr["T_rad"], ".", ms=1, color="tab:blue", label="T_rad (particles)")
    if last is not None:
        ax_z.axvline(last["x_s"], color="k", lw=0.5)
        ax_z.axvline(last["x_foot"], color="k", lw=0.5, ls="--")
        ax_z.set_xlim(0.0, 4.0 * last["x_s"])
        inside = pr["d"] < 4.0 * last["x_s"]
        top = max(np.max(pr["T_gas"][inside]), np.max(pr["T_rad"][inside]))
        ax_z.set_ylim(0.0, 1.15 * top)      # the particles, not an off-scale reference line
    ax_z.set_ylabel(f"T [K] at t = {snaps[-1].time * units.utime:.3g} s")
    ax_z.legend(fontsize=7, markerscale=6)
    ax_r.axhline(jump["rho2"], color="k", ls=":", lw=1, label="adiabatic RH rho2")
    ax_r.set_yscale("log")
    ax_r.set_ylabel("rho [g/cm3]")
    ax_r.set_xlim(0.0, length)
    ax_r.legend(fontsize=7)
    for ax in (ax_t, ax_z, ax_r):
        ax.set_xlabel("distance from the wall |x| [cm]")
    kind = "subcritical" if subcritical else "supercritical"
    title = (f"radiating shock, u = {q['u'] / 1e5:g} km/s ({kind} by ZR), "
             f"N = {snaps[-1].particles.n}")
    if last is not None:
        title += (f"\nat the end T_pre/T2 = {last['T_pre'] / last['T2']:.2f}, "
                  f"T2 = {last['T2']:.0f} K, rho2/rho1 = {last['rho2'] / q['rho1']:.2f}")
    ax_t.set_title(title, fontsize=8)
    out = Path(run_dir) / f"{cfg.name}_profiles.png"
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return [out]
