#!/usr/bin/env python
"""Cost of the implicit radiation update against one hydro evaluation, on the radiation cloud
(issue 10), for each PETSc Krylov method and preconditioner.

The cloud is the one of docs/radiation.md ("The cloud with radiation"; the overrides of
tests/test_radiation_cloud.py): ``problem cloud`` with the ideal gas (gamma 1.4), implicit FLD
with the medium as the boundary, dt_exchange 0.1, Picard rtol 1e-6, no field, no sinks, with
``--n`` cloud particles (the set-up adds the medium).  The state is the initial one after
``--blocks`` blocks of individual steps (each ends with the radiation update), or the one at
``--time`` (Myr).  At that state the tool times

- one hydro evaluation: ``Simulation.derivatives`` with every particle active (tree, density,
  forces, gravity: the derivative pass of a step), the fastest of ``--repeat``;
- one implicit update over dt = min(time.dt_max, the radiation step limit), the block the
  run takes: the CSR neighbour lists, then ``ImplicitFLD.step`` with each solver option, its
  Picard and Krylov iterations, and PETSc's own timers (``PETSc.Log``) of KSPSolve and
  PCSetUp inside it; the rest of the step is the Numba assembly and the Python around it.

Every option's E and u are compared with those of the first option (max relative
difference): they agree to the Picard tolerance when each is converged.  Single thread (Numba
1 thread unless --threads, one PETSc rank, BLAS 1 thread).  Docs: docs/radiation.md ("Cost of the implicit
update").

  NUMBA_NUM_THREADS=1 python tools/rad_solver_cost.py --n 2000 [--blocks 3 | --time 0.1]
      [--options cg/jacobi cg/gamg ...] [--rtol 1e-8] [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numba                                             # noqa: E402
import numpy as np                                       # noqa: E402
from petsc4py import PETSc                               # noqa: E402

from starsph import driver                               # noqa: E402
from starsph.config import TIME, default_config, to_code  # noqa: E402
from starsph.config.schema import RunConfig              # noqa: E402
from starsph.config.yamlio import apply_override         # noqa: E402
from starsph.radiation.implicit import ImplicitFLD       # noqa: E402
from starsph.radiation.solver import (KrylovSettings, KrylovSolver,  # noqa: E402
                                     RadiationSolveError)
from starsph.tree.neighbours import neighbour_lists      # noqa: E402

RADIATION_CLOUD = ("mhd.enabled=false", "problem.mass_to_flux=null", "eos.type=adiabatic",
                   "eos.gamma=1.4", "radiation.enabled=true", "radiation.boundary.type=medium",
                   "radiation.dt_exchange=0.1", "radiation.nonlinear.rtol=1e-6",
                   "output.progress=false", "sinks.enabled=false")

GAMG = ("cg", "gamg")
#: name -> (ksp, pc, PETSc options, reuse the preconditioner over the Picard iterations)
OPTIONS = {
    "cg/jacobi": ("cg", "jacobi", (), False),
    "cg/icc": ("cg", "icc", (), False),
    "cg/icc reuse": ("cg", "icc", (), True),
    "cg/icc(1) reuse": ("cg", "icc", (("pc_factor_levels", "1"),), True),
    "cg/ssor": ("cg", "sor", (), False),
    "cg/bjacobi+icc": ("cg", "bjacobi", (("sub_pc_type", "icc"),), False),
    "cg/gamg": (*GAMG, (), False),
    "cg/gamg reuse-interp": (*GAMG, (("pc_gamg_reuse_interpolation", "true"),), False),
    "cg/gamg reuse": (*GAMG, (), True),
    "cg/gamg agg0 reuse": (*GAMG, (("pc_gamg_aggressive_coarsening", "0"),), True),
    "cg/gamg thr0.02 reuse": (*GAMG, (("pc_gamg_threshold", "0.02"),), True),
    "cg/gamg thr0.05 reuse": (*GAMG, (("pc_gamg_threshold", "0.05"),), True),
    "cg/gamg nsmooth0 reuse": (*GAMG, (("pc_gamg_agg_nsmooths", "0"),), True),
    "cg/gamg sor reuse": (*GAMG, (("mg_levels_pc_type", "sor"),), True),
    "cg/gamg thr0.02": (*GAMG, (("pc_gamg_threshold", "0.02"),), False),
    "cg/gamg thr0.02 ssor reuse": (*GAMG, (("pc_gamg_threshold", "0.02"),
                                          ("mg_levels_ksp_type", "richardson"),
                                          ("mg_levels_pc_type", "sor")), True),
    "cg/hypre": ("cg", "hypre", (), False),
}


def cloud_config(n: int, sets=()) -> RunConfig:
    data = default_config("cloud").model_dump(mode="json")
    for item in RADIATION_CLOUD + (f"problem.n={n}",) + tuple(sets):
        apply_override(data, item)
    return RunConfig.model_validate(data)


def block_length(sim) -> float:
    return min(sim.phys.dt_max, sim.split_limit())


def make_state(cfg, blocks: int, t_myr: float | None):
    """The Simulation at the initial state after ``blocks`` blocks, or at ``t_myr``."""
    sim = driver.new_simulation(cfg)
    sim.initialise()
    units = cfg.units.code_units()
    t_stop = None if t_myr is None else to_code(f"{t_myr} Myr", units, TIME)
    done = 0
    t0 = time.perf_counter()
    while (done < blocks) if t_stop is None else (sim.state.time < t_stop * (1 - 1e-12)):
        block = block_length(sim)
        if t_stop is not None:
            block = min(block, t_stop - sim.state.time)
        if sim.phys.individual:
            sim.advance_block(block)
        else:
            sim.step(min(block, sim.state.dt_next))
        done += 1
    return sim, done, time.perf_counter() - t0


def hydro_time(sim, repeat: int) -> float:
    """Fastest of ``repeat`` full derivative passes (every particle active), seconds."""
    sim.active = None
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        sim.derivatives(0.0)
        best = min(best, time.perf_counter() - t0)
    return best


def update_args(sim):
    """The arguments of ``ImplicitFLD.step`` as ``RadiationUpdate.__call__`` builds them
    (neighbour lists, the boundary's held E, the held medium at T_ambient), and the time of
    the neighbour lists."""
    rad, p, phys = sim.radiation, sim.state.particles, sim.phys
    if sim.tree is None:
        sim.order()
    t0 = time.perf_counter()
    offsets, nbrs = neighbour_lists(sim.tree, p.xyz, p.h, sim.period, phys.kinfo.radkern)
    t_lists = time.perf_counter() - t0
    xi, u_in = p.xi.copy(), p.u.copy()
    fixed = rad.boundary(sim)
    if fixed is not None:
        xi[fixed] = rad.setup.boundary_energy_density / p.rho[fixed]
    held = rad.held_gas(sim)
    if held is not None:
        u_in[held] = rad.setup.gas.u_of_temperature(rad.setup.boundary.temperature)
    dt = block_length(sim)
    args = (float(dt), offsets, nbrs, p.xyz, p.h, p.m, p.rho, p.omega, u_in, xi, sim.period)
    return args, fixed, t_lists, (offsets, nbrs)


RETRIES = [0]                 # solves redone with a fresh preconditioner (reuse_pc)
_close = KrylovSolver.close


def _counting_close(self):
    RETRIES[0] += self.retries
    _close(self)


KrylovSolver.close = _counting_close


def petsc_time(event: str) -> float:
    return PETSc.Log.Event(event).getPerfInfo().get("time", 0.0)


def time_update(sim, settings, args, fixed, repeat=1):
    """ImplicitFLD.step with ``settings``, the fastest of ``repeat``: (u, xi, report,
    seconds, KSPSolve s, PCSetUp s, solves redone with a fresh preconditioner)."""
    fld = sim.phys.radiation.implicit_fld(sim.phys.kinfo, settings)
    best = None
    for _ in range(repeat):
        ksp0, pc0 = petsc_time("KSPSolve"), petsc_time("PCSetUp")
        RETRIES[0] = 0
        t0 = time.perf_counter()
        u, xi, rep = fld.step(*args, fixed=fixed)
        wall = time.perf_counter() - t0
        if best is None or wall < best[3]:
            best = (u, xi, rep, wall, petsc_time("KSPSolve") - ksp0, petsc_time("PCSetUp") - pc0,
                    RETRIES[0])
    return best


def hypre_available() -> bool:
    pc = PETSc.PC().create(comm=PETSc.COMM_SELF)
    try:
        pc.setType("hypre")
        return True
    except PETSc.Error:
        return False
    finally:
        pc.destroy()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, required=True, help="cloud particles (problem.n)")
    ap.add_argument("--blocks", type=int, default=3, help="blocks after the initial state")
    ap.add_argument("--time", type=float, default=None, help="evolve to this time (Myr)")
    ap.add_argument("--options", nargs="+", default=list(OPTIONS), choices=list(OPTIONS))
    ap.add_argument("--rtol", type=float, default=None, help="Krylov rtol of every option "
                    "(default: radiation.solver.rtol)")
    ap.add_argument("--repeat", type=int, default=2, help="hydro evaluations and updates of "
                    "each option (the fastest counts)")
    ap.add_argument("--set", action="append", default=[], help="further config overrides")
    ap.add_argument("--json", default=None, help="append the rows to this JSON-lines file")
    ap.add_argument("--threads", type=int, default=1, help="Numba threads (PETSc: one rank, "
                    "one thread, whatever this is)")
    a = ap.parse_args(argv)
    numba.set_num_threads(a.threads)
    PETSc.Log.begin()
    cfg = cloud_config(a.n, a.set)
    sim, blocks, t_evolve = make_state(cfg, a.blocks, a.time)
    p = sim.state.particles
    units = cfg.units.code_units()
    state = (f"t = {sim.state.time * units.utime / 3.15576e13:.4f} Myr after {blocks} blocks "
             f"({t_evolve:.0f} s), rho_max = {p.rho.max() * units.udens:.2e} g/cm3")
    print(f"# N = {a.n} cloud particles, {p.n} in all; {state}; Picard forcing "
          f"{sim.phys.radiation.nonlinear.forcing:g}", flush=True)
    t_hydro = hydro_time(sim, a.repeat)
    args, fixed, t_lists, lists = update_args(sim)
    nnz = lists[1].shape[0]
    print(f"# hydro evaluation {1e3 * t_hydro:.1f} ms; dt = {args[0] * units.utime / 3.15576e7:.3g}"
          f" yr; neighbour lists {1e3 * t_lists:.1f} ms, {nnz / p.n:.1f} entries per row",
          flush=True)
    s = sim.phys.radiation                # warm-up: every Numba kernel of the step compiled
    try:
        ImplicitFLD(s.opacity, s.gas.c_v, s.a_rad, s.c_light, sim.phys.kinfo,
                    solver=KrylovSettings(pc_type="jacobi"), tol=0.5,
                    max_iterations=1).step(*args, fixed=fixed)
    except RadiationSolveError:
        pass
    print("| N | option | Krylov its per solve | Picard its | ms per update | KSPSolve ms | "
          "PCSetUp ms | ms per hydro evaluation | ratio | max rel. diff E, u |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    ref = None
    rows = []
    for name in a.options:
        ksp, pc, opts, reuse = OPTIONS[name]
        if pc == "hypre" and not hypre_available():
            print(f"| {a.n} | {name} | not in this PETSc build | | | | | | | |", flush=True)
            continue
        rtol = cfg.radiation.solver.rtol if a.rtol is None else a.rtol
        settings = KrylovSettings(ksp, pc, rtol, 1e-50, 2000, opts, reuse)
        try:
            u, xi, rep, wall, t_ksp, t_pc, retries = time_update(sim, settings, args, fixed, a.repeat)
        except RadiationSolveError as exc:
            print(f"| {a.n} | {name} | failed: {exc} | | | | | | | |", flush=True)
            continue
        E = p.rho * xi
        if ref is None:
            ref = (E, u)
            diff = "ref."
        else:
            dE = np.max(np.abs(E - ref[0]) / np.abs(ref[0]))
            du = np.max(np.abs(u - ref[1]) / np.abs(ref[1]))
            diff = f"{dE:.1e}, {du:.1e}"
        kry = rep.krylov_iterations
        t_update = wall + t_lists
        row = dict(n=a.n, n_all=p.n, state=state, option=name, rtol=rtol, threads=a.threads,
                   forcing=sim.phys.radiation.nonlinear.forcing,
                   krylov=kry, picard=rep.picard_iterations, changes=rep.changes,
                   ms_update=1e3 * t_update, ms_step=1e3 * wall, ms_lists=1e3 * t_lists,
                   ms_ksp=1e3 * t_ksp, ms_pcsetup=1e3 * t_pc, ms_hydro=1e3 * t_hydro,
                   ratio=t_update / t_hydro, diff=diff, nnz_per_row=nnz / p.n,
                   retries=retries)
        rows.append(row)
        print(f"| {a.n} | {name} | {np.mean(kry):.1f} (retries {retries}) | "
              f"{rep.picard_iterations} | "
              f"{1e3 * t_update:.0f} | {1e3 * t_ksp:.0f} | {1e3 * t_pc:.0f} | "
              f"{1e3 * t_hydro:.0f} | {t_update / t_hydro:.2f} | {diff} |", flush=True)
    if rows:
        r = rows[0]
        print("# Picard changes (" + r["option"] + "): "
              + ", ".join(f"{c:.2e}" for c in r["changes"]))
    if a.json:
        with open(a.json, "a") as fh:
            for row in rows:
                fh.write(json.dumps(row) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
