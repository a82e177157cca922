"""Per-stage and per-pass wall time of global steps, as `starsph bench` sets them up.

    python tools/profile_passes.py sedov 40000 5        # problem, particles (approx.), steps
    python tools/profile_passes.py sedov 40000 5 2      # ... and Numba threads (default 1)

Prints one JSON object: N, steps, updates/s (N x steps / wall, after one untimed step) and the
seconds spent in each stage of the evaluation (``stage:<name>``), in the jitted passes inside
them (``density:density_pass``, ``gravity:zeta``, ``gravity:walk``, ``forces:force_pass``, the
Morton sort and tree build) and outside the stages (the steppers' own Python).  One thread
unless a fourth argument gives the thread count.
docs/benchmarks.md lists what it gave.
"""
from __future__ import annotations

import json
import sys
import time
from collections import defaultdict

from starsph.bench import _resolution
from starsph.config import default_config
from starsph.driver import new_simulation, set_threads
from starsph.integrate import stages as S


def main(problem: str, n: int, steps: int, threads: int = 1) -> dict:
    cfg = default_config(problem)
    upd = ({"n": n} if hasattr(cfg.problem, "n")
           else {"resolution": int(round(_resolution(cfg.problem, n)))})
    cfg = cfg.model_copy(update={"problem": cfg.problem.model_copy(update=upd)})
    set_threads(threads)
    sim = new_simulation(cfg)
    sim.initialise()
    times = defaultdict(float)

    def timed(name, f):
        def g(*a, **k):
            t0 = time.perf_counter()
            r = f(*a, **k)
            times[name] += time.perf_counter() - t0
            return r
        return g

    for attr, name in (("morton_order", "order:morton_order"), ("build_tree", "order:build_tree"),
                       ("density_pass", "density:density_pass"),
                       ("update_node_h", "density:update_node_h"), ("zeta_pass", "gravity:zeta"),
                       ("node_quadrupoles_pass", "gravity:quadrupoles"),
                       ("gravity_pass", "gravity:walk"), ("force_pass", "forces:force_pass")):
        setattr(S, attr, timed(name, getattr(S, attr)))

    def run(simm, ev, upto=None):
        for stage in sim.stages.list:
            t0 = time.perf_counter()
            stage(simm, ev)
            dt = time.perf_counter() - t0
            times["stage:" + stage.name] += dt
            simm.timers[stage.phase] += dt
            if stage.name == upto:
                return

    sim.stages.run = run
    sim.step(sim.state.dt_next)                  # untimed: everything compiled
    times.clear()
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step(sim.state.dt_next)
    wall = time.perf_counter() - t0
    times["wall"] = wall
    times["outside stages"] = wall - sum(v for k, v in times.items() if k.startswith("stage:"))
    npart = sim.state.particles.n
    return {"problem": problem, "N": npart, "steps": steps, "threads": threads,
            "updates_per_s": npart * steps / wall,
            "times": {k: round(v, 4) for k, v in sorted(times.items())}}


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]),
                     int(sys.argv[4]) if len(sys.argv) > 4 else 1), indent=1))
