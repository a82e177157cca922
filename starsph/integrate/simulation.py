"""The simulation: state and physics, the stage list, the evolved pairs, the timestep
constraints and the two steppers, behind the interface the driver and the tests use.

One derivative evaluation runs the ordered stages of :mod:`.stages` (order, density, EOS, B,
switches, gravity, forces, ..., sinks, timestep).  The global leapfrog (:mod:`.global_step`)
and the individual block steps (:mod:`.block_step`) advance the (variable, rate) pairs of
:mod:`.evolved` with the dt of :mod:`.constraints`; :mod:`.diagnostics` gives the .ev
quantities and the health checks.  The physics that declare themselves
(:mod:`starsph.physics_registry`) are attached here: MHD (:mod:`starsph.mhd.stages`,
``sim.mhd``), the sinks (:mod:`starsph.sinks.coupling`, ``sim.sinks``, whose drift substeps
their gravity, :mod:`starsph.sinks.drift`) and radiation.  The state after a step (positions,
velocities, u, h, alpha, B/rho, psi/c_h and the last derivatives) is all that the next step
reads, so a run restarted from a snapshot continues bitwise as if it had never stopped.
"""
from __future__ import annotations

import math

import numpy as np

from ..physics import Physics
from ..physics_registry import declarations
from ..state import SimState
from ..tree.neighbours import ListCache
from . import diagnostics
from .block_step import BlockStepper
from .constraints import Timestep
from .errors import SimulationError
from .evolved import Evolved
from .global_step import global_step
from .stages import Evaluation, build_stages, follow, uniform_steps

__all__ = ["PHASES", "Simulation", "SimulationError"]

PHASES = ("tree", "density", "gravity", "force", "other")


class Simulation:
    """``state`` evolved under ``phys``: ``initialise``, then ``step`` (global) or
    ``advance_block`` (individual steps); ``globals`` and ``check_health`` after each."""

    def __init__(self, state: SimState, phys: Physics):
        self.state = state
        self.phys = phys
        box = state.box
        self.period = np.zeros(3)
        if box is not None:
            self.period[:] = [box.size[k] if box.periodic[k] else 0.0 for k in range(3)]
        periodic = self.period[self.period > 0]
        self.hmax_allowed = ((0.4999 * periodic.min() / phys.kinfo.radkern) if periodic.size
                             else math.inf)
        self.timers = dict.fromkeys(PHASES, 0.0)
        self.tree = None
        self._lists = ListCache()
        self.active = None      # None: every particle active (global steps)
        self.updates = 0        # particle force evaluations so far (cost measure)
        for key, value in phys.header().items():      # kept where the state has them
            state.header.setdefault(key, value)
        p = state.particles
        if phys.eos.temperature_field and "temperature" not in p.features:
            p.add_feature("temperature")
        if state.step == 0 and state.time == 0.0 and not np.any(p.alpha):
            p.alpha[:] = phys.alpha_init
        self.evolved = Evolved(state, phys)
        self.timestep = Timestep(phys, p.n)
        self.operator_split = []        # callables (sim, dt) after each step or block
        self.declared = []              # runtimes of the declared physics this run has
        for decl in declarations():     # before the stages, which may be their runtimes
            runtime = None
            if getattr(phys, decl.name) is not None:
                runtime = decl.attach(self) if decl.attach is not None else None
            elif decl.fields and decl.name in p.features:
                raise SimulationError(f"the particles carry {decl.name} fields "
                                      f"({decl.fields[0].name}) but {decl.name}.enabled is "
                                      f"false: set {decl.name}.enabled: true")
            elif decl.check_off is not None:
                decl.check_off(self)
            setattr(self, decl.name, runtime)
            if runtime is not None:
                self.declared.append(runtime)
                if decl.split:
                    self.operator_split.append(runtime)
        self.stages = build_stages(self)
        self.block = BlockStepper(self)

    # -- the evaluation --------------------------------------------------------------------
    def active_mask(self):
        p = self.state.particles
        if self.active is None or self.active.shape[0] != p.n:
            return np.ones(p.n, np.bool_)
        return self.active

    def derivatives(self, dt_switch: float = 0.0, extras=(), step_lengths=None):
        """All derivatives at the current positions: the stage list, in order.

        ``extras`` are arrays (..., N) that must follow the particles' reordering; returns
        them reordered.  ``step_lengths(p)`` gives each particle's step for the viscosity
        switch (by default ``dt_switch`` for all).  Sets ``state.dt_next``.
        """
        ev = Evaluation(step_lengths or uniform_steps(dt_switch), list(extras))
        self.stages.run(self, ev)
        return ev.carried

    def neighbour_lists(self):
        """The CSR neighbour lists (:mod:`starsph.tree.neighbours`) of the current tree,
        positions and smoothing lengths, built once for each such state (the tree is built
        first if there is none)."""
        if self.tree is None:
            self.order()
        p = self.state.particles
        return self._lists.lists(self.tree, p.xyz, p.h, self.period, self.phys.kinfo.radkern)

    def order(self, extras=()):
        """Only the first stage: wrap, Morton order, tree."""
        ev = Evaluation(None, list(extras))
        self.stages.run(self, ev, upto="order")
        return ev.carried

    def densities(self) -> None:
        """Tree and density only (the first two stages)."""
        self.stages.run(self, Evaluation(None), upto="density")

    def reorder(self, perm) -> None:
        """Per-particle state kept between evaluations follows a reordering ``perm``."""
        n = self.state.particles.n
        self.active = follow(self.active, perm, n)
        self.stages.reorder(perm, n)

    def remove_particles(self, gone: np.ndarray) -> None:
        """Remove the gas particles ``gone`` (a boolean mask) and their scratch entries."""
        keep = np.flatnonzero(~gone)
        n = gone.shape[0]
        self.tree = None                               # stale: the next evaluation rebuilds it
        self.state.particles.reorder(keep)
        self.active = follow(self.active, keep, n)
        self.timestep.remove(keep)
        self.stages.remove(keep, n)

    def drift(self, dt: float) -> None:
        """x += dt v, unless a declared physics' runtime takes the drift over (``drift``: the
        sinks substep their gravity inside it, :mod:`starsph.sinks.drift`)."""
        for runtime in self.declared:
            if hasattr(runtime, "drift") and runtime.drift(self, dt):
                return
        p = self.state.particles
        p.xyz += dt * p.vxyz

    def initialise(self):
        """Derivatives at the initial time (skipped for a restart: they are in the snapshot)."""
        if self.state.dt_next == 0.0:
            self._each_declared("start")
            self.derivatives(0.0)
            self._each_declared("started")
        else:                                   # a restart: dt_next is the snapshot's
            self._each_declared("restarted")

    def _each_declared(self, hook: str) -> None:
        """Call ``runtime.<hook>(self)`` of each declared physics that defines it."""
        for runtime in self.declared:
            if hasattr(runtime, hook):
                getattr(runtime, hook)(self)

    def split_limit(self) -> float:
        """The longest step (or block) the operator-split updates allow (``dt_limit``)."""
        return min((getattr(f, "dt_limit", math.inf) for f in self.operator_split),
                   default=math.inf)

    # -- the steppers ----------------------------------------------------------------------
    def step(self, dt: float) -> None:
        """One global leapfrog step of ``dt`` (:func:`.global_step.global_step`)."""
        global_step(self, dt)

    def advance_block(self, dt_block: float) -> int:
        """Advance by ``dt_block`` with individual power-of-two timesteps; returns substeps
        (:class:`.block_step.BlockStepper`)."""
        return self.block.advance(dt_block)

    # -- diagnostics -----------------------------------------------------------------------
    def globals(self) -> dict:
        """The .ev quantities (:func:`.diagnostics.globals_of`)."""
        return diagnostics.globals_of(self)

    def energy_error(self, glob: dict) -> float:
        return diagnostics.energy_error(self, glob)

    def check_particles(self) -> None:
        diagnostics.check_particles(self.state)

    def check_health(self, glob: dict) -> None:
        diagnostics.check_health(self, glob)
