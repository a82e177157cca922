"""The radiation in a run: the operator-split implicit update, its timestep limit and the
fields derived from (rho, u, xi) that snapshots carry.

:class:`RadiationUpdate` is one of ``sim.operator_split``: after each global step (over dt),
or at the end of each block of individual steps when every particle is synchronised (over
dt_block), it takes the CSR neighbour lists of the last evaluation (``sim.neighbour_lists``,
the ones the force stage built when the positions have not moved since), advances u and
xi = E/rho by backward Euler
(:class:`.implicit.ImplicitFLD`: diffusion plus gas-radiation exchange, Whitehouse & Bate 2004,
MNRAS 350, 1078; Whitehouse, Bate & Monaghan 2005, MNRAS 364, 1367), or with ``radiation.mode:
explicit`` by forward-Euler substeps of the same equations (:class:`.explicit.ExplicitFLD`),
writes them back and
re-evaluates the pressure and sound speed of the new u, shortening the next step of gas that
got hotter by c_s(before)/c_s(after) (the step was set with the old sound speed).  Boundary
particles (``radiation.boundary``) have E held at a T_ambient^4 from the start; a cloud's
medium (``medium``) also keeps its warm gas energy, which holds the cloud in pressure
balance, and enters the solve at T_ambient (no exchange there).  A solve PETSc or the
Picard iteration cannot converge is retried once with the fallback Krylov method
(``radiation.solver.fallback_ksp_type``); if that fails too the run stops with a
:class:`SimulationError` naming PETSc's reason, and the driver keeps the last good snapshot.

With ``radiation.radiation_force`` the radiation pressure p_r = lambda E (:mod:`.pressure`)
couples the radiation to the motion of the gas.  :class:`RadiationWork`, a derivative stage
after the forces, adds its force to the accelerations of the evaluated particles and integrates
each one's div v over its steps (theta, by the trapezoidal rule on the density pass's div v);
the update puts the work -p_r div v of that theta into the solve
(:meth:`.implicit.ImplicitFLD.step`), so that compressed optically thick gas has
E ~ rho^(4/3), and starts theta again from zero.

The update also limits the next step for accuracy (backward Euler is stable at any step):
dt <= dt_exchange min_a u_a / |c kappa_P (E_a - a T_a^4)|, the gas energy changing by at most
that fraction per step at the exchange rate of the step's start (``dt_limit``).  With global
steps it caps ``state.dt_next``; with individual steps it caps the block, because the update
acts once per block.
"""
from __future__ import annotations

import logging
import math

import numpy as np

from ..integrate.energy import book
from ..integrate.errors import SimulationError
from ..integrate.constraints import Constraint
from ..integrate.stages import Stage, follow
from .implicit import RadiationStepReport
from .pressure import radiation_force_pass
from .solver import RadiationSolveError

log = logging.getLogger("starsph")

N_CLOUD_KEY = "n_cloud"      # header entry: particles with iorig >= it are a cloud's medium


class RadiationCourant(Constraint):
    """C_cour h / sqrt(c_s^2 + (4/3) p_r / rho), p_r = lambda E (with
    ``radiation.radiation_force``): the step resolves the sound speed of gas and radiation
    pressure together (gas and radiation compressed adiabatically, the radiation as a
    gamma = 4/3 gas where it is optically thick: c_r^2 = (4/9) E / rho), which the force
    loop's signal speed, built on the gas c_s, does not see.  Filled by :class:`RadiationWork`
    at each evaluation, with E predicted to the time evaluated."""

    name = "radiation pressure"


class RadiationWork(Stage):
    """After the forces (with ``radiation.radiation_force``): theta += dt (div v_start +
    div v_end)/2 for each evaluated particle over the step it closes (the trapezoidal rule on
    the density pass's div v at this and at the particle's previous evaluation, second order
    like the leapfrog's kicks), and the acceleration of the radiation pressure lambda E
    (:func:`.pressure.radiation_force_pass`; lambda of the current E and T, on CSR lists of
    the current tree).  The two use the same pairs, so the force's power is minus the rate of
    the work term at each evaluation (:mod:`.pressure`).  div v is a restart field, so the
    previous one is the snapshot's after a restart.  It also fills the timestep constraint
    :class:`RadiationCourant` of the evaluated particles."""

    name, phase = "radiation", "force"

    def __init__(self, sim):
        p = sim.state.particles
        self.theta = np.zeros(p.n)
        self.divv_last = p.divv.copy()
        self.constraint = sim.timestep.by_name[RadiationCourant.name]

    def reorder(self, perm, n):
        self.theta = follow(self.theta, perm, n)
        self.divv_last = follow(self.divv_last, perm, n)

    def remove(self, keep, n):
        self.theta = follow(self.theta, keep, n)
        self.divv_last = follow(self.divv_last, keep, n)

    def __call__(self, sim, ev):
        p, act = sim.state.particles, sim.active_mask()
        self.theta[act] += 0.5 * (self.divv_last[act] + p.divv[act]) * ev.step_lengths(p)[act]
        self.divv_last[act] = p.divv[act]
        k, rad = sim.phys.kinfo, sim.radiation
        lists = sim.neighbour_lists()
        u, xi = rad.solve_state(sim)
        E = p.rho * xi
        geometry = rad.fld.geometry(*lists, p.xyz, p.h, p.m, p.rho, p.omega, sim.period,
                                    coupling=False)
        lam, _ = rad.fld.limiter(geometry, p.rho, E, rad.setup.gas.temperature_of_u(u))
        prad = lam * self.predicted(sim, E, lam)
        radiation_force_pass(k.kid, k.radkern, k.cnorm, *lists, p.xyz, p.h, p.m, p.rho,
                             p.omega, prad, sim.period, act, p.axyz)
        c_eff = np.sqrt(p.cs[act] ** 2 + (4.0 / 3.0) * prad[act] / p.rho[act])
        self.constraint.dt[act] = sim.phys.c_cour * p.h[act] / c_eff

    def predicted(self, sim, E, lam):
        """E with the work of the steps since the last update, E exp(-lambda theta) (as the
        update will apply it; boundary rows are held; under individual steps the particles
        not evaluated now carry their theta on to now): the pressure of the time evaluated,
        where E = rho xi would lag it by the steps since the update (a lag that, in a
        compression wave, pumps energy into the wave: 8 % per period at 40 steps per period
        in tests/test_radiation_work.py)."""
        theta = self.theta
        if sim.active is not None:
            # individual steps: a particle not evaluated now was last evaluated at the start
            # of its running step; its theta is carried on from there at that div v
            p, idle = sim.state.particles, ~sim.active
            now = p.tick1[sim.active].min()
            theta = theta.copy()
            theta[idle] += self.divv_last[idle] * ((now - p.tick0[idle]).astype(np.float64)
                                                   * sim.block.tick_dt)
        fixed = sim.radiation.boundary(sim)
        if fixed is not None:
            theta = np.where(fixed, 0.0, theta)
        return E * np.exp(-lam * theta)


class RadiationUpdate:
    """The operator-split implicit radiation update ``(sim, dt)`` (module docstring).

    ``report`` is the last update's :class:`.implicit.RadiationStepReport` (zero before the
    first), for the .ev columns ``radpicard``, ``radkrylov``, ``radresid``."""

    def __init__(self, sim):
        setup = sim.phys.radiation
        kinfo = sim.phys.kinfo
        self.setup = setup
        self.fld = setup.update(kinfo)
        self.fallback = (None if setup.fallback_solver is None or setup.mode == "explicit"
                         else setup.implicit_fld(kinfo, setup.fallback_solver))
        self.report = RadiationStepReport()
        self.dt_limit = math.inf
        log.info("radiation: %s diffusion and gas-radiation exchange after each step; "
                 "the radiation pressure lambda E (its force and its work) %s",
                 "explicit (substepped)" if setup.mode == "explicit" else "implicit",
                 "on" if setup.radiation_force else "off (radiation.radiation_force: the "
                 "radiation moves with the gas as xi = E/rho)")
        b = setup.boundary
        if b.type == "medium" and N_CLOUD_KEY not in sim.state.header:
            raise SimulationError("radiation.boundary.type medium: these initial conditions do "
                                  "not mark a medium (only problem cloud with problem.medium "
                                  "does); use radius or none")
        # particles with iorig >= this are a medium whose gas the update holds (held_gas)
        self._held_from = (int(sim.state.header[N_CLOUD_KEY]) if b.type == "medium"
                           else None)

    def exchange_limit(self, p) -> float:
        """dt_exchange min u / |c kappa_P (E - a T^4)| over the particles whose gas the
        update changes (all but a held medium, :meth:`held_gas`; inf: no limit)."""
        s = self.setup
        if s.dt_exchange is None or p.n == 0:
            return math.inf
        T = s.gas.temperature_of_u(p.u)
        rate = np.abs(s.c_light * s.opacity.planck(p.rho, T) * (p.rho * p.xi - s.a_rad * T ** 4))
        ok = rate > 0.0
        if self._held_from is not None:
            ok &= p.iorig < self._held_from
        if not np.any(ok):
            return math.inf
        return float(s.dt_exchange * np.min(p.u[ok] / rate[ok]))

    def limit_step(self, sim) -> None:
        """Set ``dt_limit`` from the current state and cap ``state.dt_next`` with it."""
        st = sim.state
        self.dt_limit = self.exchange_limit(st.particles)
        if self.dt_limit < sim.phys.dt_min:
            raise SimulationError(
                f"the radiation exchange limits the timestep to {self.dt_limit:.4g} at t = "
                f"{st.time:.6g}, below time.dt_min = {sim.phys.dt_min:.3g} (time."
                "dt_min_fraction of t_end): raise radiation.dt_exchange, set it to null, or "
                "lower time.dt_min_fraction")
        st.dt_next = min(st.dt_next, self.dt_limit)

    def boundary(self, sim):
        """Boolean mask of the boundary particles, or None."""
        b, p = self.setup.boundary, sim.state.particles
        if b.type == "none":
            return None
        if b.type == "radius":
            return np.sum(p.xyz ** 2, axis=0) > b.radius ** 2
        return p.iorig >= int(sim.state.header[N_CLOUD_KEY])

    def held_gas(self, sim):
        """Mask of the particles whose gas energy the update leaves as it is (None: none):
        a cloud's medium (boundary ``medium``), which the problem makes hotter than the cloud
        by the density contrast for pressure equilibrium (Price & Bate 2007) and which would
        otherwise cool to the ambient temperature and stop holding the cloud."""
        return self.boundary(sim) if self.setup.boundary.type == "medium" else None

    def initial_xi(self, sim):
        """xi at the start (:meth:`.config.RadiationSetup.initial_xi`), with the boundary
        particles already at a T_ambient^4, the value every update holds them at (so that
        the first update books no jump of a hot medium's radiation into ``eboundary``)."""
        p = sim.state.particles
        bad = ~(p.u > 0.0) | ~np.isfinite(p.u)
        if np.any(bad):
            raise SimulationError(
                f"radiation: {np.count_nonzero(bad)} particle(s) start with u <= 0 (T = 0 K, "
                f"e.g. iorig {int(p.iorig[np.flatnonzero(bad)[0]])}): the initial conditions "
                "give the gas no temperature, and a T^4 and the opacity need one (problem cloud: "
                "problem.temperature)")
        xi = self.setup.initial_xi(p.rho, p.u)
        fixed = self.boundary(sim)
        if fixed is not None:
            xi[fixed] = self.setup.boundary_energy_density / p.rho[fixed]
        return xi

    def solve_state(self, sim):
        """``(u, xi)`` as the solve sees them: xi with the boundary particles at a
        T_ambient^4 (:meth:`boundary`), u with a held medium at the ambient temperature
        (:meth:`held_gas`); the particles' own arrays where neither applies."""
        p = sim.state.particles
        xi, u = p.xi, p.u
        fixed = self.boundary(sim)
        if fixed is not None:
            xi = xi.copy()
            xi[fixed] = self.setup.boundary_energy_density / p.rho[fixed]
        held = self.held_gas(sim)
        if held is not None:
            # the held medium enters the solve at the ambient temperature, in equilibrium with
            # its held E: no exchange there, so its fictitious warm gas neither sets the
            # Picard iteration's convergence nor the opacity of the boundary particles
            u = u.copy()
            u[held] = self.setup.gas.u_of_temperature(self.setup.boundary.temperature)
        return u, xi

    def __call__(self, sim, dt: float) -> None:
        p, phys = sim.state.particles, sim.phys
        offsets, nbrs = sim.neighbour_lists()   # those of the last evaluation, if unchanged
        fixed = self.boundary(sim)
        if fixed is not None:
            before = float(np.sum(p.m * (p.u + p.xi)))
        held = self.held_gas(sim)
        u_in, xi = self.solve_state(sim)
        work = sim.stages["radiation"] if "radiation" in sim.stages else None
        theta = None if work is None else work.theta
        args = (float(dt), offsets, nbrs, p.xyz, p.h, p.m, p.rho, p.omega, u_in, xi, sim.period)
        try:
            u, xi, report = self.fld.step(*args, fixed=fixed, theta=theta)
        except RadiationSolveError as exc:
            where = f"at t = {sim.state.time:.6g} (step {sim.state.step}, dt = {dt:.4g})"
            if self.fallback is None:
                raise SimulationError(f"radiation solve failed {where}: {exc}") from None
            log.warning("radiation solve failed %s: %s; retrying with %s", where, exc,
                        self.fallback.solver.ksp_type)
            try:
                u, xi, report = self.fallback.step(*args, fixed=fixed, theta=theta)
            except RadiationSolveError as exc2:
                raise SimulationError(
                    f"radiation solve failed {where}: {exc}; the retry with "
                    f"{self.fallback.solver.ksp_type} failed too: {exc2}") from None
            log.info("radiation: the %s retry converged", self.fallback.solver.ksp_type)
        if held is not None:                    # the medium's gas keeps its u (held_gas)
            u[held] = p.u[held]
        p.u[:] = u
        p.xi[:] = xi
        if work is not None:
            work.theta[:] = 0.0
        if fixed is not None:
            # the update conserves sum m (u + xi) but for the rows held at a T_amb^4 and the
            # work of the radiation pressure (report.work, which the force gave the kinetic
            # energy; on the held rows the boundary supplied it): book the rest of the change
            # as what the boundary gave or took, so that the energy budget (and the run's
            # drift check) still closes
            book(sim.state.header, "e_boundary",
                 before - float(np.sum(p.m * (p.u + p.xi))) - report.work)
        self.report = report
        cs_before = p.cs.copy()
        phys.eos.update(p.rho, p.u, p.pressure, p.cs)
        self.courant_after_update(sim, cs_before)
        self.derived_fields(sim, (offsets, nbrs))
        self.limit_step(sim)

    def derived_fields(self, sim, lists=None) -> None:
        """Gas and radiation temperature, Rosseland opacity and flux limiter of the current
        (rho, u, xi), written into the snapshot fields (lambda needs |grad E|: the CSR
        ``lists`` (offsets, neighbours) of the current tree, built here when None)."""
        p, setup = sim.state.particles, self.setup
        T = setup.gas.temperature_of_u(p.u)
        p.temperature[:] = T
        E = p.rho * p.xi
        p.radiation_temperature[:] = (np.maximum(E, 0.0) / setup.a_rad) ** 0.25
        if lists is None:
            lists = sim.neighbour_lists()
        geometry = self.fld.geometry(*lists, p.xyz, p.h, p.m, p.rho, p.omega, sim.period,
                                     coupling=False)
        lam, kr_rho = self.fld.limiter(geometry, p.rho, E, T)
        getattr(p, "lambda")[:] = lam
        p.kappa[:] = kr_rho / p.rho

    def courant_after_update(self, sim, cs_before) -> None:
        """Shorten the next step of gas the update made hotter: the steps were set by the
        evaluation before it, with the old sound speed, and the Courant step is
        C_cour h / v_sig with v_sig ~ c_s, so each particle's dt is scaled by
        c_s(before) / c_s(after) where that is below 1 (exact when its neighbours heat alike,
        as in uniform gas); ``state.dt_next`` and, with individual steps, the particle steps
        that bin the next block follow."""
        p, st = sim.state.particles, sim.state
        ratio = np.ones(p.n)
        hotter = p.cs > cs_before
        if not np.any(hotter):
            return
        ratio[hotter] = cs_before[hotter] / p.cs[hotter]
        if "individual" in p.features and np.any(p.dt):
            p.dt[:] = p.dt * ratio
            st.dt_next = min(st.dt_next, float(p.dt.min()))
            return
        dt = getattr(sim.timestep, "dt", None)
        if dt is not None and dt.shape[0] == p.n:
            dt[:] = dt * ratio
            st.dt_next = min(st.dt_next, float(dt.min()))
        else:
            st.dt_next = min(st.dt_next, st.dt_next * float(ratio.min()))

    def ev_values(self) -> dict:
        r = self.report
        return {"radpicard": float(r.picard_iterations),
                "radkrylov": float(sum(r.krylov_iterations)), "radresid": float(r.residual)}
