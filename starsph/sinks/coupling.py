"""Sink particles in the step: their potential and timestep constraint (a stage), accretion,
creation, merging and the energy they take out of E (Bate, Bonnell & Price 1995; Price et al.
2018, PASA 35, e031, s2.8); the drift with their gravity is the sink substepper of
:mod:`.drift`.

The physics is in the other modules of :mod:`starsph.sinks`; this module calls it at the right
moments of a step and books the energy that leaves the gas (``header['e_accreted']``).  The run's
:class:`SinkCoupling` is the sinks' runtime (``sim.sinks``, :mod:`.declaration`).
"""
from __future__ import annotations

import logging
import math

import numpy as np

from .. import sinks as sinklib
from ..integrate.constraints import Constraint
from ..integrate.energy import book, removed_gas_energy
from ..integrate.stages import Stage, follow
from ..units import Clock

log = logging.getLogger("starsph")


class SinkForce(Constraint):
    """C_force sqrt(h/|a_sink|): gas near a sink steps (and is tested for accretion) often;
    filled by :class:`SinkCoupling`."""

    name = "sink"


class SinkCoupling(Stage):
    """The sinks of ``sim.state`` coupled to its gas.

    ``phi_from_sinks`` and ``epot_sinks`` are the sinks' potential on each gas particle and
    their sink-gas plus sink-sink potential energy at the current positions (for the .ev
    file and creation); ``poten_sinks`` is the sinks' part of each particle's ``poten`` at its
    last evaluation, so that poten - poten_sinks is its gas self-potential."""

    name = "sinks"

    def __init__(self, sim):
        self.sim = sim
        self.par = sim.phys.sinks                 # the code-unit SinkParams
        if sim.state.sinks is None:
            sim.state.sinks = sinklib.SinkSet()
        n = sim.state.particles.n
        self.phi_from_sinks = np.zeros(n)
        self.epot_sinks = 0.0
        self.poten_sinks = np.zeros(n)
        self.rejections = {}                     # last failed creation criterion per iorig
        self.constraint = sim.timestep.by_name["sink"]

    @property
    def sinkset(self):
        """The SinkSet of the state."""
        return self.sim.state.sinks

    def reorder(self, perm, n):
        self.poten_sinks = follow(self.poten_sinks, perm, n)

    def remove(self, keep, n):
        self.phi_from_sinks = follow(self.phi_from_sinks, keep, n)
        self.poten_sinks = follow(self.poten_sinks, keep, n)

    # -- fields and the evaluation stage ---------------------------------------------------
    def fields(self):
        """Sink-gas and sink-sink gravity at the current positions (direct summation)."""
        p, phys = self.sim.state.particles, self.sim.phys
        res = sinklib.sink_accelerations(self.sinkset, p.xyz, p.m, p.h, self.par.h_soft_sinksink,
                                         kernel=phys.kernel)
        self.phi_from_sinks = res["phi_gas"]
        self.epot_sinks = res["epot_sinkgas"] + res["epot_sinksink"]
        return res

    def refresh(self):
        """The sinks' potential on the gas and their potential energy (for .ev and creation)."""
        if self.sinkset is None or self.sinkset.n == 0:
            self.phi_from_sinks = np.zeros(self.sim.state.particles.n)
            self.epot_sinks = 0.0
            return None
        return self.fields()

    def __call__(self, sim, ev):
        """Add the sinks' potential to poten and bound each evaluated particle's step by the
        force criterion on the sinks' pull, dt <= C_force sqrt(h/|a_sink|), so that gas close
        to a sink is on short steps (and is tested for accretion often)."""
        res = self.refresh()
        act = sim.active_mask()
        if res is None:
            self.poten_sinks[act] = 0.0
            self.constraint.dt[act] = math.inf
            return
        p = sim.state.particles
        p.poten[act] += self.phi_from_sinks[act]
        self.poten_sinks[act] = self.phi_from_sinks[act]
        amag = np.sqrt(np.sum(res["acc_gas"][:, act] ** 2, axis=0))
        with np.errstate(divide="ignore"):
            self.constraint.dt[act] = sim.phys.c_force * np.sqrt(p.h[act] / amag)

    def restarted(self, sim) -> None:
        """A restart: the sinks' fields for the .ev file; every particle was evaluated at
        this (output) time, with these sinks."""
        self.refresh()
        self.poten_sinks = self.phi_from_sinks.copy()

    def drift(self, sim, dt) -> bool:
        """With sinks, the drift with their gravity substepped inside (:mod:`.drift`)."""
        if self.sinkset.n == 0:
            return False
        from .drift import drift_with_sinks
        drift_with_sinks(self, dt)
        return True

    def wrap(self) -> None:
        """Map the sinks back into the periodic box, as the gas is at every evaluation."""
        if self.sim.state.box is not None and self.sinkset is not None and self.sinkset.n:
            self.sim.state.box.wrap(self.sinkset.xyz)

    # -- accretion, creation, merging ------------------------------------------------------
    def accrete(self):
        """Accrete gas onto the sinks (Bate et al. 1995).  If any particle went, book the
        energy that left E (:meth:`removed_energy` and the sinks' kinetic and potential
        energy before minus after) and return the sink fields of the new state; otherwise
        None.  The sink fields at entry are those of the current positions (the drift has
        just computed them)."""
        sim, sinks = self.sim, self.sinkset
        p = sim.state.particles
        before = self.kinetic(sinks) + self.epot_sinks
        res = sinklib.accrete(sinks, p.xyz, p.vxyz, p.m, self.par.f_acc, period=sim.period)
        if res.indices.size == 0:
            return None
        gas = self.removed_energy(res.indices)
        self.wrap()
        sim.remove_particles(res.accreted)
        fields = self.fields()
        book(sim.state.header, "e_accreted",
             before + gas - self.kinetic(sinks) - self.epot_sinks)
        return fields

    def housekeeping(self, eligible, v_sync) -> None:
        """Start of a step: merge sinks, then try to create one."""
        self.merge()
        self.create(eligible, v_sync)

    def merge(self) -> None:
        """Merge bound sink pairs closer than sinks.merge_radius (Phantom's ptmass merging)."""
        phys, sinks, st = self.sim.phys, self.sinkset, self.sim.state
        if self.par.merge_radius <= 0.0 or sinks.n < 2:
            return
        before = sinks.copy()
        res = sinklib.merge_sinks(sinks, self.par.merge_radius,
                                  merge_radius_unconditional=self.par.merge_radius_uncond,
                                  h_soft_sinksink=self.par.h_soft_sinksink, kernel=phys.kernel)
        if len(res):               # the pair's kinetic and potential energy that went
            book(st.header, "e_accreted", self.energy(before) - self.energy(sinks))
        for kept, gone, sep, energy in res.records():
            log.info("%s: sink %d merged into sink %d (separation %.3g, E %.3g, code units)",
                     Clock(st.units).time(st.time), gone, kept, sep, energy)

    def create(self, eligible, v_sync) -> None:
        """At most one new sink (Bate et al. 1995), at the start of a step.

        The candidate is the densest ``eligible`` particle (one whose density, div v and
        potential were just computed at the current positions); the criteria use the
        velocities ``v_sync`` at the current time, and the sink takes the members' actual
        (half-kicked) momentum, so the closing kick, computed without them, keeps the total
        momentum exact.
        """
        sim, sinks, phys, st = self.sim, self.sinkset, self.sim.phys, self.sim.state
        p, period = st.particles, sim.period
        icand = sinklib.find_candidate(p.rho, self.par.rho_crit, eligible, p.xyz, sinks,
                                       self.par.r_crit, period=period)
        if icand < 0:
            return
        neigh = sinklib.neighbours_within(icand, p.xyz, self.par.r_acc, period=period)
        ok, failed, diag = sinklib.check_creation(
            icand, neigh, p.xyz, v_sync, p.m, p.h, p.rho, p.divv, p.poten, sinks,
            rho_crit=self.par.rho_crit, r_acc=self.par.r_acc, r_crit=self.par.r_crit,
            pressure=p.pressure, B=p.Bxyz if phys.mhd else None,
            u=(phys.eos.internal_energy(p.rho, p.u, p.pressure)
               if self.par.thermal == "internal" else None),
            thermal=self.par.thermal, magnetic=self.par.magnetic, kernel=phys.kernel,
            period=period)
        iorig = int(p.iorig[icand])
        if ok:
            booked = self.energy(sinks) + self.removed_energy(diag["members"])
            j = sinklib.form_sink(sinks, diag["members"], p.xyz, p.vxyz, p.m, self.par.r_acc,
                                  h_soft=self.par.h_soft_sinkgas, time=st.time, icand=icand,
                                  period=period)
            self.wrap()
            gone = np.zeros(p.n, bool)
            gone[diag["members"]] = True
            sim.remove_particles(gone)
            book(st.header, "e_accreted", booked - self.energy(sinks))
            clock = Clock(st.units)
            log.info("%s: sink %d formed from %d particles (mass %s) at %s",
                     clock.time(st.time), int(sinks.id[j]), diag["n_members"],
                     clock.mass(sinks.m[j]), clock.density(diag["rho"]).replace("rho_max", "rho"))
        elif self.rejections.get(iorig) != failed:
            self.rejections[iorig] = failed
            clock = Clock(st.units)
            log.info("%s: sink candidate iorig %d (%s) rejected: %s "
                     "(alpha_th %.3g, beta_rot %.3g, E_tot %.3g)", clock.time(st.time), iorig,
                     clock.density(diag["rho"]).replace("rho_max", "rho"), failed,
                     diag["alpha_th"], diag["beta_rot"], diag["E_tot"])

    # -- energy booking of gas removed into sinks and of sink mergers ---------------------------
    @staticmethod
    def kinetic(sinks) -> float:
        return 0.5 * float(np.sum(sinks.m * np.sum(sinks.vxyz ** 2, axis=0))) if sinks.n else 0.0

    def energy(self, sinks) -> float:
        """Kinetic energy of ``sinks`` plus their sink-gas and sink-sink potential energy
        with the current gas (direct summation, as the drift uses; no side effects)."""
        if sinks.n == 0:
            return 0.0
        p, phys = self.sim.state.particles, self.sim.phys
        res = sinklib.sink_accelerations(sinks, p.xyz, p.m, p.h, self.par.h_soft_sinksink,
                                         kernel=phys.kernel)
        return self.kinetic(sinks) + res["epot_sinkgas"] + res["epot_sinksink"]

    def removed_energy(self, idx) -> float:
        """The energy the gas particles ``idx`` take out of the gas terms of E (kinetic,
        u(rho) or u, magnetic, cleaning, and their share of the gas self-potential, with the
        potential of their last evaluation; :func:`.energy.removed_gas_energy`)."""
        sim = self.sim
        p, phys = sim.state.particles, sim.phys
        B = psi = None
        if phys.mhd:
            B = p.Bevol * p.rho + sim.mhd.B_ext
            psi = p.psi
        phi_gas = None
        if phys.gravity:
            phi_gas = p.poten - self.poten_sinks if self.poten_sinks.shape[0] == p.n \
                else p.poten
        spec = phys.eos.work_energy(p.rho, p.u)
        if phys.radiation is not None:          # its radiation energy m xi leaves erad too
            spec = spec + p.xi
        return removed_gas_energy(idx, p.xyz, p.vxyz, p.m, p.h, spec,
                                  p.rho, B, psi, phi_gas, kernel=phys.kernel)["total"]
