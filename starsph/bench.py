"""Throughput benchmark: particle-updates per second, split by phase (tree, density, force, rest).

Global timesteps, so updates = N x steps (``cloud``: the default self-gravitating MHD collapse,
mass-to-flux ratio 5, cloud and medium, from its initial state); the wall time excludes compilation and the initial
derivative evaluation, as Phantom's own per-dump timers do (``print_timinginfo`` in Phantom's
``src/main/evolve.F90``: the "Since last dump" wall time); docs/benchmarks.md describes both.
"""
from __future__ import annotations

import time as _time

import numba

from .config import default_config
from .driver import new_simulation, set_threads
from .ics.lattice import lattice_spacing_factor


def benchmark(problem: str = "sedov", n: int = 100_000, steps: int = 10, threads=None,
              kernel: str = "cubic") -> dict:
    cfg = default_config(problem)
    if hasattr(cfg.problem, "n"):                        # particle-number problems (cloud)
        update = {"n": int(n)}
    else:
        update = {"resolution": int(round(_resolution(cfg.problem, n)))}
    cfg = cfg.model_copy(update={"problem": cfg.problem.model_copy(update=update)})
    cfg.kernel.name = kernel
    set_threads(threads)
    sim = new_simulation(cfg)
    sim.initialise()
    sim.step(sim.state.dt_next)                    # warm-up: everything compiled
    for k in sim.timers:
        sim.timers[k] = 0.0
    t0 = _time.perf_counter()
    for _ in range(steps):
        sim.step(sim.state.dt_next)
    wall = _time.perf_counter() - t0
    npart = sim.state.particles.n
    nthreads = numba.get_num_threads()
    return {"problem": problem, "kernel": kernel, "n": npart, "steps": steps,
            "threads": nthreads, "wall": wall, "updates_per_s": npart * steps / wall,
            "updates_per_s_per_core": npart * steps / wall / nthreads,
            "phases": {k: v / wall for k, v in sim.timers.items()}}


def _resolution(prob, n: int) -> float:
    """The problem's ``resolution`` that gives about ``n`` particles."""
    lattice = getattr(prob, "lattice", "close_packed" if prob.type == "orszag_tang" else "cubic")
    per_cell = lattice_spacing_factor(lattice) ** 3
    if prob.type == "orszag_tang":                       # a slab of `layers` cells in z
        ncell = max(2, round((n / (per_cell * prob.layers)) ** 0.5))
    else:
        ncell = max(2, round((n / per_cell) ** (1.0 / 3.0)))
    return ncell * lattice_spacing_factor(lattice)


def format_result(r: dict) -> str:
    phases = "  ".join(f"{k} {100 * v:4.1f}%" for k, v in r["phases"].items())
    return (f"problem {r['problem']} ({r['kernel']} kernel), N = {r['n']}, {r['steps']} steps, "
            f"{r['threads']} thread(s), wall {r['wall']:.2f} s\n"
            f"phases: {phases}\n"
            f"particle-updates/s per core: {r['updates_per_s_per_core']:.4g}\n"
            f"particle-updates/s: {r['updates_per_s']:.4g}")
