"""Run a configured problem: initial conditions, the time loop, outputs, restarts, the report.

Outputs in the run directory (Phantom's conventions; docs/design.md, Field registry and snapshots):
``<name>_NNNNN.h5`` snapshots every ``time.dt_output`` (each a full, restartable dump written
atomically), the ``<name>01.ev`` time series, ``<name>.log`` (written by the CLI) and the
problem's PNG figures.
"""
from __future__ import annotations

import logging
import math
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numba

from .config import TIME, resolved_yaml, restart_config, to_code
from .integrate import Simulation, SimulationError
from .integrate.diagnostics import EV_COLUMNS, ev_columns  # noqa: F401  (the .ev layout)
from .io.evfile import EvFile
from .io.snapshot import find_snapshots, latest_valid_snapshot, read_snapshot, snapshot_path, write_snapshot
from .physics import Physics
from .problems import problem_module
from .units import Clock

log = logging.getLogger("starsph")


@dataclass
class RunResult:
    out_dir: Path
    snapshots: list = field(default_factory=list)
    figures: list = field(default_factory=list)
    steps: int = 0
    wall: float = 0.0
    stopped: bool = False           # ended early by stop_requested (resumable with --restart)


def set_threads(threads):
    if threads:
        numba.set_num_threads(min(int(threads), numba.config.NUMBA_NUM_THREADS))


def new_simulation(cfg) -> Simulation:
    """Initial conditions of ``cfg.problem`` as a ready-to-step Simulation."""
    phys = Physics.from_config(cfg)
    state = problem_module(cfg.problem.type).initial_conditions(cfg, phys)
    state.units = cfg.units.code_units()
    state.config_yaml = resolved_yaml(cfg)
    state.header.update(phys.header())
    return Simulation(state, phys)


def _output_times(t_end, dt_out):
    n = max(1, int(math.floor(t_end / dt_out * (1 + 1e-12))))
    times = [k * dt_out for k in range(1, n + 1)]
    if t_end - times[-1] > 1e-12 * t_end:
        times.append(t_end)
    return times


def run(cfg, out_dir, restart_from: Path | None = None, progress: bool | None = None,
        stop_requested=None) -> RunResult:
    """Evolve ``cfg`` to ``time.t_end``, writing everything into ``out_dir``.

    ``stop_requested``: an optional callable, called after each snapshot; when it returns
    true the run ends there (``result.stopped``, no report), to be continued with a restart.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    set_threads(cfg.numerics.threads)
    units = cfg.units.code_units()
    t_end = to_code(cfg.time.t_end, units, TIME)
    dt_out = to_code(cfg.time.resolved_dt_output, units, TIME)
    result = RunResult(out_dir)
    existing = find_snapshots(out_dir, cfg.name) if restart_from is None else []
    if existing:        # checked before EvFile(), which would rewrite the old run's .ev file
        raise FileExistsError(
            f"{out_dir} already holds snapshots of run {cfg.name!r} ({existing[-1].name}): "
            f"continue it with 'starsph run --restart {out_dir}', or choose another --out")
    phys = Physics.from_config(cfg)
    ev = EvFile(out_dir / f"{cfg.name}01.ev", ev_columns(phys))
    if restart_from is None:
        sim = new_simulation(cfg)
        index = 0
        log.info("%s: %s, N = %d particles, %s kernel, %d Numba threads", cfg.name,
                 cfg.problem.type, sim.state.particles.n, cfg.kernel.name, numba.get_num_threads())
        log.info("computing initial derivatives (first call compiles the kernels)")
        try:
            sim.initialise()
        except SimulationError as exc:
            raise SimulationError(f"{exc}; this was the initial state, so no snapshot was "
                                  "written") from None
        ev.truncate_after(-math.inf)
        glob = sim.globals()
        ev.append(glob)
        sim.check_health(glob)
        result.snapshots.append(write_snapshot(snapshot_path(out_dir, cfg.name, 0), sim.state))
    else:
        state = read_snapshot(restart_from)
        state.config_yaml = resolved_yaml(cfg)
        sim = Simulation(state, phys)
        sim.initialise()            # derivatives come from the snapshot; this restores the rest
        index = int(restart_from.stem.rsplit("_", 1)[1])
        removed = ev.truncate_after(state.time)
        log.info("restarting %s from %s at %s (step %d; %d later .ev rows dropped)",
                 cfg.name, restart_from.name, Clock(units, cfg.output.time_unit).time(state.time), state.step, removed)
    state = sim.state
    sink_log = None
    if sim.phys.sinks:
        from .sinks import SinkLog
        sink_log = SinkLog(out_dir / f"{cfg.name}_sinks.txt")
        sink_log.truncate_after(state.time)
    outputs = [t for t in _output_times(t_end, dt_out) if t > state.time * (1 + 1e-14)]
    show = sys.stderr.isatty() if progress is None else progress
    clock = Clock(units, cfg.output.time_unit)
    tf = clock.time_factor
    bar = None
    if show and cfg.output.progress:
        from tqdm import tqdm
        bar = tqdm(total=t_end * tf, initial=state.time * tf, unit="t", desc=cfg.name,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| t={n:.4g}/{total:.4g} "
                              + clock.time_unit + " [{elapsed}<{remaining}{postfix}]")
    wall0 = _time.perf_counter()
    steps0 = state.step
    max_steps = cfg.time.max_steps
    try:
        for t_out in outputs:
            while state.time < t_out:
                if max_steps and state.step - steps0 >= max_steps:
                    log.info("stopping after time.max_steps = %d steps", max_steps)
                    return _finish(cfg, sim, result, bar, wall0, steps0, ev)
                t_before = state.time
                if sim.phys.individual:              # one block of individual steps
                    block = min(t_out - state.time, sim.phys.dt_max, sim.split_limit())
                    landing = state.time + block >= t_out * (1 - 1e-12)
                    sim.advance_block(t_out - state.time if landing else block)
                else:
                    dt = state.dt_next
                    landing = state.time + dt >= t_out
                    sim.step(t_out - state.time if landing else dt)
                if landing:
                    state.time = t_out
                if state.step % cfg.output.ev_every == 0 or landing:
                    glob = sim.globals()
                    ev.append(glob)
                    sim.check_health(glob)
                    if sink_log is not None and state.sinks.n:   # with the .ev rows
                        state.sinks.close_mdot_window(state.time)
                        sink_log.append(state.time, state.sinks, sync=landing)
                if bar is not None:
                    bar.update((state.time - t_before) * tf)
                    bar.set_postfix_str(f"step {state.step}, "
                                        f"{clock.density(float(state.particles.rho.max()))}",
                                        refresh=False)
                elif state.step % 50 == 0:
                    log.info("step %d  %s  dt = %.3g  %s", state.step, clock.time(state.time),
                             state.dt_next * tf, clock.density(float(state.particles.rho.max())))
            index += 1
            path = write_snapshot(snapshot_path(out_dir, cfg.name, index), state)
            result.snapshots.append(path)
            sinks = state.sinks.n if state.sinks is not None else 0
            log.info("%s: wrote %s (step %d, %s%s)", clock.time(state.time), path.name,
                     state.step, clock.density(float(state.particles.rho.max())),
                     f", {sinks} sink(s)" if sim.phys.sinks else "")
            if stop_requested is not None and stop_requested() and t_out != outputs[-1]:
                log.info("stop requested: run stopped after %s", path.name)
                result.stopped = True
                return _finish(cfg, sim, result, bar, wall0, steps0, ev, report=False)
    except SimulationError as exc:
        if bar is not None:
            bar.close()
        last = latest_valid_snapshot(out_dir, cfg.name)
        raise SimulationError(f"{exc}; the last good snapshot is {last}") from None
    return _finish(cfg, sim, result, bar, wall0, steps0, ev)


def _finish(cfg, sim, result, bar, wall0, steps0, ev, report=True):
    if bar is not None:
        bar.close()
    ev.close()
    result.steps = sim.state.step - steps0
    result.wall = _time.perf_counter() - wall0
    n = sim.state.particles.n
    if result.steps and result.wall > 0:
        log.info("%d steps in %.1f s: %.3g particle-updates/s", result.steps, result.wall,
                 n * result.steps / result.wall)
    result.figures = problem_module(cfg.problem.type).report(result.out_dir, cfg) if report else []
    for fig in result.figures:
        log.info("figure: %s", fig)
    return result


def remove_run(out_dir, name) -> None:
    """Delete the snapshots, time series, log and figures of run ``name`` in ``out_dir``."""
    out_dir = Path(out_dir)
    for path in find_snapshots(out_dir, name):
        path.unlink()
    for pattern in (f"{name}01.ev", f"{name}.log", f"{name}_*.png", f"{name}_sinks.txt"):
        for path in out_dir.glob(pattern):
            path.unlink()


def restart(out_dir, overrides=()) -> RunResult:
    """Continue the run in ``out_dir`` from its newest valid snapshot."""
    out_dir = Path(out_dir)
    latest = latest_valid_snapshot(out_dir)
    if latest is None:
        raise FileNotFoundError(f"no valid snapshot to restart from in {out_dir}")
    state = read_snapshot(latest)
    cfg = restart_config(state.config_yaml, source=str(latest), overrides=overrides)
    return run(cfg, out_dir, restart_from=latest)
