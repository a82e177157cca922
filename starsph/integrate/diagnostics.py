"""Diagnostics of a run: the .ev columns and quantities, the energy budget's drift and the
health checks that stop a run which has gone wrong (Phantom's .ev columns; Price et al. 2018,
PASA 35, e031)."""
from __future__ import annotations

import math

import numpy as np

from ..physics_registry import declarations, enabled
from .errors import SimulationError

#: The .ev columns every run writes (Phantom's evwrite layout), the declared physics'
#: ``ev_every_run`` columns (MHD's emag, epsi, hdivbbmax, hdivbbave) among them, written as
#: zeros by runs without that physics.
EV_COLUMNS = ["time", "ekin", "etherm", "emag", "epsi", "epot", "etot", "totmom", "angtot",
              "rhomax", "rhoave", "dt", "rmsmach", "vrms", "xcom", "ycom", "zcom", "alphamax",
              "px", "py", "pz", "Lx", "Ly", "Lz", "hdivbbmax", "hdivbbave", "nsink", "msink",
              "eaccreted", "edissip", "ebudget"]


def ev_columns(phys) -> list[str]:
    """The .ev columns of a run with physics ``phys``: :data:`EV_COLUMNS`, then those of the
    declared physics it has that not every run writes (:mod:`starsph.physics_registry`; so
    the .ev files of other runs, and their restarts, keep their columns)."""
    missing = [c for decl in declarations() if decl.ev_every_run for c in decl.ev_columns
               if c not in EV_COLUMNS]
    if missing:
        raise ValueError(f".ev columns {missing} are declared ev_every_run but are not in "
                         "EV_COLUMNS: add them there, or drop ev_every_run")
    return EV_COLUMNS + [c for decl in enabled(phys) if not decl.ev_every_run
                         for c in decl.ev_columns]


def _declared_energies(phys) -> list[str]:
    """The declared physics' energy columns of a run, in .ev column order."""
    energy = {c for decl in enabled(phys) for c in decl.energy_columns}
    return [c for c in ev_columns(phys) if c in energy]


def globals_of(sim) -> dict:
    """Conserved quantities and extremes (Phantom .ev columns, code units).

    ``etherm`` is sum m u, with u the work integral u(rho) = int P/rho^2 drho for P(rho)
    gas (:mod:`starsph.integrate.energy`), so that ``etot`` (kinetic, thermal, magnetic,
    cleaning and potential energy of gas and sinks) is what the equations conserve up to
    the booked ``eaccreted`` (energy taken by sink creation, accretion and merging) and
    ``edissip`` (viscous and resistive heating that P(rho) gas discards, less the work of
    the Borve term; zero when u is evolved, which keeps that heat); their sum is
    ``ebudget``.  A declared physics (:mod:`starsph.physics_registry`) adds its columns, of
    which its ``energy_columns`` are part of ``etot`` and its ``budget_columns`` booked into
    ``ebudget``, summed in .ev column order: with MHD, ``emag`` and ``epsi`` (and the div B
    measures ``hdivbbmax``, ``hdivbbave``; zeros without MHD); with radiation, ``erad`` =
    sum m xi (the radiation energy) is part of ``etot``, ``eboundary`` (booked) is the energy
    that boundary particles held at a T_amb^4 have taken from the rest, and the last implicit
    update's Picard iterations, total Krylov iterations and final Krylov residual are
    ``radpicard``, ``radkrylov``, ``radresid``."""
    p = sim.state.particles
    m = p.m
    ekin = 0.5 * float(np.sum(m * np.sum(p.vxyz**2, axis=0)))
    sinks = sim.state.sinks if sim.phys.sinks else None
    etherm = float(np.sum(m * sim.phys.eos.work_energy(p.rho, p.u))) if p.n else 0.0
    mom = np.sum(m * p.vxyz, axis=1)
    ang = np.sum(m * np.cross(p.xyz.T, p.vxyz.T).T, axis=1)
    mtot = float(np.sum(m))
    com = np.sum(m * p.xyz, axis=1)
    nsink, msink = 0, 0.0
    if sinks is not None and sinks.n:
        nsink, msink = sinks.n, float(np.sum(sinks.m))
        ekin_sinks = 0.5 * float(np.sum(sinks.m * np.sum(sinks.vxyz**2, axis=0)))
        mom = mom + sinks.momentum()
        ang = ang + sinks.angular_momentum(include_spin=True)
        com = com + np.sum(sinks.m * sinks.xyz, axis=1)
        ekin_gas = ekin
        ekin = ekin + ekin_sinks
    com = com / (mtot + msink)
    vrms = math.sqrt(2.0 * (ekin_gas if nsink else ekin) / mtot)
    cs_mean = float(np.sum(m * p.cs)) / mtot
    epot = 0.5 * float(np.dot(m, p.poten)) if sim.phys.gravity else 0.0
    if sinks is not None:            # poten holds the sinks' potential once, not halved
        epot += -0.5 * float(np.dot(m, sim.sinks.phi_from_sinks)) + sim.sinks.epot_sinks
    declared = {c: 0.0 for decl in declarations() if decl.ev_every_run
                for c in decl.ev_columns}       # the declared physics' columns
    booked = []
    for decl in enabled(sim.phys):
        runtime = getattr(sim, decl.name, None)
        if decl.ev_columns and runtime is not None:
            declared.update(runtime.ev_row(sim))
            booked += decl.budget_columns
    energies = {"ekin": ekin, "etherm": etherm, "epot": epot,
                **{c: declared[c] for c in _declared_energies(sim.phys)}}
    etot = 0.0
    for col in ev_columns(sim.phys):            # in .ev column order
        if col in energies:
            etot += energies[col]
    hdr = sim.state.header
    eacc, ediss = float(hdr.get("e_accreted", 0.0)), float(hdr.get("e_dissipated", 0.0))
    ebudget = etot + eacc + ediss
    for col in booked:
        ebudget += declared[col]
    return {"time": sim.state.time, "ekin": ekin, "etherm": etherm, "epot": epot, "etot": etot,
            "eaccreted": eacc, "edissip": ediss, "ebudget": ebudget,
            "totmom": float(np.linalg.norm(mom)),
            "angtot": float(np.linalg.norm(ang)), "rhomax": float(p.rho.max()),
            "rhoave": float(np.mean(p.rho)), "dt": sim.state.dt_next,
            "rmsmach": vrms / cs_mean if cs_mean > 0 else 0.0, "vrms": vrms,
            "xcom": com[0], "ycom": com[1], "zcom": com[2], "alphamax": float(p.alpha.max()),
            "px": mom[0], "py": mom[1], "pz": mom[2], "Lx": ang[0], "Ly": ang[1], "Lz": ang[2],
            "nsink": nsink, "msink": msink, **declared}

def energy_error(sim, glob: dict) -> float:
    """|E_budget - E_budget(0)| / scale for the values of :func:`globals_of`.

    E_budget = ``ebudget``; the scale is the largest max(|E_pot|, E_kin + E_mag + E_psi
    (the declared physics' energies, with radiation's E_rad) + E_int) of any row so far (a
    collapse's |E_pot| grows), with E_int = sum m u the internal energy of the current state
    (:meth:`starsph.eos.base.EquationOfState.internal_energy`: the evolved u, or (3/2) P/rho
    and its like for P(rho) gas, whose work energy u(rho) in E has an arbitrary zero and so is
    no scale; without E_int a static box of P(rho) gas would have a zero scale).  The reference and the scale are
    header entries (``ebudget0``, ``escale``), so a restart goes on checking against the
    run's start."""
    hdr = sim.state.header
    kinetic = glob["ekin"]
    for col in _declared_energies(sim.phys):    # emag, epsi, erad
        kinetic += glob[col]
    if sim.phys.evolve_u:
        internal = glob["etherm"]
    else:
        p = sim.state.particles
        internal = float(np.sum(p.m * sim.phys.eos.internal_energy(p.rho, p.u, p.pressure)))
    scale = max(abs(glob["epot"]), kinetic + internal)
    if "ebudget0" not in hdr:
        hdr["ebudget0"] = glob["ebudget"]
    hdr["escale"] = max(float(hdr.get("escale", 0.0)), scale)
    return abs(glob["ebudget"] - hdr["ebudget0"]) / hdr["escale"] if hdr["escale"] > 0 \
        else 0.0

def check_particles(state) -> None:
    """Stop on a particle state no physics allows, whatever the EOS: a non-finite
    position, velocity, density, h, pressure or u, or a negative density, pressure, u or
    h.  The message names the worst particles (by iorig) and what is wrong with them."""
    p = state.particles
    bad = {}
    for name in ("xyz", "vxyz"):
        a = getattr(p, name)
        rows = ~np.all(np.isfinite(a), axis=0)
        if np.any(rows):
            bad[f"non-finite {name}"] = np.flatnonzero(rows)
    for name, label in (("rho", "density"), ("h", "smoothing length"),
                        ("pressure", "pressure"), ("u", "specific energy u")):
        a = getattr(p, name)
        if not np.all(np.isfinite(a)):
            bad[f"non-finite {label}"] = np.flatnonzero(~np.isfinite(a))
        negative = a < 0.0
        if np.any(negative):
            bad[f"negative {label}"] = np.flatnonzero(negative)
    if not bad:
        return
    parts = []
    for what, idx in bad.items():
        shown = ", ".join(str(int(i)) for i in p.iorig[idx[:5]])
        parts.append(f"{what} for {idx.size} particle(s) (iorig {shown}"
                     f"{', ...' if idx.size > 5 else ''})")
    raise SimulationError(f"unphysical gas state at t = {state.time:.6g}: "
                          + "; ".join(parts) + ".  The run has blown up: lower "
                          "time.C_cour / time.C_force or check the initial conditions")

def check_health(sim, glob: dict) -> None:
    """Stop a run whose particles or energy have gone wrong, or that a declared physics'
    ``check_health`` stops (MHD: its div B error; values from :func:`globals_of`)."""
    check_particles(sim.state)
    if not all(math.isfinite(v) for v in glob.values()):
        bad = [k for k, v in glob.items() if not math.isfinite(v)]
        raise SimulationError(f"non-finite {', '.join(bad)} at t = {sim.state.time:.6g}")
    err = energy_error(sim, glob)
    if err > sim.phys.max_energy_error:
        raise SimulationError(
            f"the energy budget (E_kin + E_th + E_mag + E_psi + E_pot of gas and sinks, "
            f"plus the booked accreted and dissipated energy) has drifted by {err:.3g} of "
            f"its scale max(|E_pot|, E_kin + E_mag + E_psi + E_int) at t = "
            f"{sim.state.time:.6g}, beyond numerics.max_energy_error = "
            f"{sim.phys.max_energy_error:g}: the integration has gone wrong (lower "
            "time.C_cour / time.C_force) or the limit is tighter than the timestepping "
            "achieves")
    for runtime in sim.declared:                # the declared physics' own checks (div B)
        if hasattr(runtime, "check_health"):
            runtime.check_health(sim, glob)
