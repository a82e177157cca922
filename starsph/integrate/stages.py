"""The derivative evaluation as an ordered list of stages, each owning its scratch arrays.

order -> density -> EOS -> [switches] -> gravity -> forces -> [dissipative heating] -> timestep,
with the declared physics' stages in between: with MHD B from B/rho after the EOS, the
external-field induction and the Borve net force after the forces and the Borve work after the
dissipative heating (:mod:`starsph.mhd.stages`), the sinks just before the timestep.  A stage is
called as ``stage(sim, ev)`` with the :class:`Evaluation` (arrays carried through the Morton
reordering, each particle's step length); ``reorder`` and ``remove`` keep its per-particle
arrays with the particles.  :func:`build_stages` picks the stages a run's physics needs; a
physics that declares itself (:mod:`starsph.physics_registry`) inserts its stages after a named
one, just before one, or in a core stage's slot (self-gravity in ``gravity``), through its
declaration, and the steppers do not change.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from time import perf_counter
from typing import Callable

import numpy as np

from .. import constants
from ..density import density_pass
from ..forces import cullen_dehnen_update, force_pass
from ..forces.force_loop import ForceParams, MHDArrays
from ..physics_registry import BEFORE, INSTEAD, enabled
from ..tree import build_tree, morton_order, update_node_h
from ..tree.morton import take_particles
from ..tree.groups import Gas, KernelArgs
from .errors import SimulationError


def follow(a, index, n: int):
    """``a[..., index]`` for a per-particle array of the ``n`` particles; anything else as is."""
    if a is not None and a.shape[-1] == n:
        return take_particles(a, index)
    return a


def uniform_steps(dt: float) -> Callable:
    """Step lengths of a global step: ``dt`` for every particle."""
    return lambda p: np.full(p.n, float(dt))


@dataclass
class Evaluation:
    """What one evaluation needs from its stepper."""

    step_lengths: Callable                   # p -> each particle's step (viscosity switch)
    carried: list = field(default_factory=list)    # arrays (..., N) that follow the reordering


class Stage:
    """One step of the evaluation; ``phase`` names the timer it is charged to."""

    name = ""
    phase = "other"

    def __call__(self, sim, ev: Evaluation) -> None:
        raise NotImplementedError

    def reorder(self, perm, n: int) -> None:
        """Per-particle state kept between evaluations follows the Morton reordering."""

    def remove(self, keep, n: int) -> None:
        """Per-particle arrays follow the removal of particles (into sinks)."""


class Stages:
    """The ordered stage list; ``stages[name]`` gives one."""

    def __init__(self, stages):
        self.list = list(stages)
        self.by_name = {s.name: s for s in self.list}

    def __getitem__(self, name):
        return self.by_name[name]

    def __contains__(self, name):
        return name in self.by_name

    def run(self, sim, ev: Evaluation, upto: str | None = None) -> None:
        for stage in self.list:
            t0 = perf_counter()
            stage(sim, ev)
            sim.timers[stage.phase] += perf_counter() - t0
            if stage.name == upto:
                return

    def reorder(self, perm, n):
        for s in self.list:
            s.reorder(perm, n)

    def remove(self, keep, n):
        for s in self.list:
            s.remove(keep, n)


class Order(Stage):
    """Wrap into the box (and the declared physics' own positions, ``wrap``), sort along the
    Morton curve, build the tree (Warren & Salmon 1993)."""

    name, phase = "order", "tree"

    def __call__(self, sim, ev):
        st, p = sim.state, sim.state.particles
        if st.box is not None:
            st.box.wrap(p.xyz)
            for runtime in sim.declared:
                if hasattr(runtime, "wrap"):
                    runtime.wrap()
            lo, hi = st.box.lo, st.box.hi
        else:
            lo = hi = None
        perm, keys = morton_order(p.xyz, lo, hi)
        p.reorder(perm)
        ev.carried = [take_particles(a, perm) for a in ev.carried]
        sim.reorder(perm)
        sim.tree = build_tree(keys, p.xyz, p.h, p.m, sim.phys.leaf_size)


class Density(Stage):
    """h and rho iterated together, div v, curl v, d(div v)/dt (Price et al. 2018 eqs. 3-7);
    then the tree's node h."""

    name, phase = "density", "density"

    def __init__(self, n):
        self.ddivvdt = np.zeros(n)
        self.nneigh = np.zeros(n, np.int64)

    def remove(self, keep, n):
        self.ddivvdt, self.nneigh = follow(self.ddivvdt, keep, n), follow(self.nneigh, keep, n)

    def __call__(self, sim, ev):
        p, phys, tr = sim.state.particles, sim.phys, sim.tree
        nfail = density_pass(KernelArgs.of(phys.kinfo), phys.hfact, phys.tol_h,
                             sim.hmax_allowed, tr, Gas.from_particles(p), sim.period,
                             sim.active_mask(), self.ddivvdt, self.nneigh)
        if nfail:
            raise SimulationError(
                f"smoothing-length iteration failed for {nfail} particle(s) at t = "
                f"{sim.state.time:.6g}: h would exceed {sim.hmax_allowed:.4g} (kernel support "
                "must stay below half the periodic box) or did not converge; use more "
                "particles or a larger box")
        update_node_h(tr, p.h)


class Eos(Stage):
    """Pressure and sound speed from the run's EOS (:attr:`starsph.physics.Physics.eos`), and
    the temperature where it is a snapshot field of every run (barotropic gas)."""

    name = "eos"

    def __call__(self, sim, ev):
        p, eos = sim.state.particles, sim.phys.eos
        eos.update(p.rho, p.u, p.pressure, p.cs)
        if eos.temperature_field:
            p.temperature[:] = eos.temperature(p.rho, p.u, p.pressure)


class ViscositySwitch(Stage):
    """The Cullen & Dehnen (2010) alpha, over each particle's own step."""

    name = "switch"

    def __init__(self, density: Density):
        self.density = density

    def __call__(self, sim, ev):
        p, phys = sim.state.particles, sim.phys
        cullen_dehnen_update(p.alpha, phys.alpha_min, phys.alpha_max, phys.decay,
                             ev.step_lengths(p), p.h, p.cs, p.divv, p.curlvxyz,
                             self.density.ddivvdt, sim.active_mask())


class NoGravity(Stage):
    """The ``gravity`` slot of every run: without self-gravity (whose declaration puts its
    tree gravity here, :mod:`starsph.gravity.stages`) the force loop adds to a zero
    acceleration."""

    name = "gravity"

    def __call__(self, sim, ev):
        p = sim.state.particles
        if sim.active is None:
            p.axyz[:] = 0.0
        else:
            p.axyz[:, sim.active] = 0.0


class Forces(Stage):
    """The SPH(MHD) pair forces, du/dt, d(B/rho)/dt, d(psi/c_h)/dt (forces/force_loop.py),
    the Courant and force timesteps, and each particle's largest neighbour bin (limiter).

    du/dt is computed for P(rho) gas too (it changes no other output), without the
    conductivity, which acts on u only; see :class:`DissipativeHeating`."""

    name, phase = "forces", "force"

    def __init__(self, phys, n, courant, field=None):
        self.courant = courant                   # constraints.CourantForce: receives dt
        self.field = field                       # the MHD runtime (its force-loop arrays)
        self.par = ForceParams(phys.beta, phys.alpha_u if phys.evolve_u else 0.0,
                               phys.cond_signal, True, phys.c_cour, phys.c_force)
        self.ibin_neigh = np.zeros(n, np.int8)
        self.no_zeta = np.zeros(0)

    def remove(self, keep, n):
        self.ibin_neigh = follow(self.ibin_neigh, keep, n)

    def __call__(self, sim, ev):
        p, phys = sim.state.particles, sim.phys
        gravity = phys.gravity is not None       # the zeta term (Price & Monaghan 2007)
        ibin = p.ibin if "individual" in p.features else np.zeros(p.n, np.int8)
        field = (MHDArrays.off() if self.field is None
                 else self.field.force_arrays(p, sim.state.sinks, sim.period))
        force_pass(KernelArgs.of(phys.kinfo), self.par, sim.tree, Gas.from_particles(p),
                   field, gravity, p.zeta if gravity else self.no_zeta, sim.period,
                   sim.active_mask(), ibin, self.courant.dt, self.ibin_neigh)


class DissipativeHeating(Stage):
    """For gas whose pressure follows its density, turn du/dt into the rate (per unit
    mass) at which energy leaves E = E_kin + E_mag + E_psi + E_pot + sum m u(rho).

    The force loop's du/dt is -(P/rho) div v (P_a/(Omega_a rho_a^2) sum_b m_b v_ab.grad_a
    W_ab(h_a), which is -(P_a/rho_a) times the density pass's div v of the same pairs) plus
    the viscous and resistive heating (Price et al. 2018, eqs. 35-40 and the resistive
    term of section 2.10).  The first is the exact rate of the work integral u(rho),
    already in E through sum m u(rho); subtracting it leaves the heating that P(rho) gas
    discards (with MHD, the next stage takes out the work of the Borve term,
    :class:`starsph.mhd.stages.BorveWork`).  The velocity kicks book the result into
    ``state.header['e_dissipated']`` with each particle's own step (:mod:`.evolved`); du/dt
    is a restart field, so the booking restarts bitwise."""

    name = "dissipation"

    def __call__(self, sim, ev):
        p, act = sim.state.particles, sim.active_mask()
        p.dudt[act] += p.pressure[act] / p.rho[act] * p.divv[act]


class TimestepStage(Stage):
    """The evaluated particles' dt from all constraints; the next global step."""

    name = "timestep"

    def __init__(self, timestep):
        self.timestep = timestep

    def __call__(self, sim, ev):
        act = sim.active_mask()
        sim.state.dt_next = self.timestep.combine(act)
        self.timestep.check(sim.state, act)


def build_stages(sim) -> Stages:
    """The stages of ``sim.phys``, in evaluation order."""
    phys, n = sim.phys, sim.state.particles.n
    density = Density(n)
    forces = Forces(phys, n, sim.timestep.by_name["Courant/force"], sim.mhd)
    stages = [Order(), density, Eos()]
    if phys.switch:
        stages.append(ViscositySwitch(density))
    stages += [NoGravity(), forces]
    if not phys.evolve_u:
        stages.append(DissipativeHeating())
    stages.append(TimestepStage(sim.timestep))
    for decl in enabled(phys):                  # the declared physics' stages
        for anchor, stage in (decl.stages(sim) if decl.stages is not None else ()):
            names = [s.name for s in stages]
            where, anchor = next(((w, anchor[len(prefix):]) for w, prefix in
                                  (("before", BEFORE), ("instead of", INSTEAD))
                                  if anchor.startswith(prefix)), ("after", anchor))
            if anchor not in names:
                raise ValueError(f"physics {decl.name!r} puts its stage {stage.name!r} {where} "
                                 f"{anchor!r}, which this run does not have; its stages: "
                                 f"{', '.join(names)}")
            if where == "instead of":
                stages[names.index(anchor)] = stage
            else:
                stages.insert(names.index(anchor) + (where == "after"), stage)
    return Stages(stages)
