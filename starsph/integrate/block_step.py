"""Individual power-of-two timesteps within a block (the block stepper).

Kick-drift-kick per particle (e.g. Springel 2005, MNRAS 364, 1105, section 4) on the evolved
pairs of :mod:`.evolved`: a particle opens its step with a half kick, every particle drifts on
every substep, and the particles whose step ends get new derivatives (neighbours' variables
predicted to that time, densities of inactive particles from their predicted h) and the
closing half kick.  The Saitoh & Makino (2009, ApJ 697, L99) limiter keeps every step within a
factor 2^MAX_BIN_GAP of its neighbours', waking particles on long steps.  All particles are
synchronised at the block's end, where the operator-split updates (``sim.operator_split``)
act on the whole block.
"""
from __future__ import annotations

from time import perf_counter

import numpy as np

from .evolved import predict_h
from .limiter import MAX_BIN_GAP, required_bins


class BlockStepper:
    NBIN = 30                                    # ticks per block: 2^NBIN (Phantom's maxbins)

    def __init__(self, sim):
        self.sim = sim
        self.dt_block = 0.0
        self.tick_dt = 0.0

    def step_lengths(self, p):
        """Each particle's current step (the viscosity switch integrates over it)."""
        return (p.tick1 - p.tick0).astype(np.float64) * self.tick_dt

    def required_bins(self, source):
        """The smallest bin each particle may have given the bins of ``source`` particles."""
        sim = self.sim
        p, tr = sim.state.particles, sim.tree
        req = np.zeros(p.n, np.int64)
        required_bins(source, p.ibin.astype(np.int64), MAX_BIN_GAP, sim.phys.kinfo.radkern,
                      tr, p.xyz, p.h, sim.period, req)
        return req

    def start_steps(self, mask, tick, floor=None):
        """Open a step for ``mask`` at ``tick``: the largest power-of-two fraction of the block
        below each particle's allowed dt, no longer than ``floor`` (the limiter) allows,
        ending on a multiple of its length; half kick."""
        p, nb = self.sim.state.particles, self.NBIN
        with np.errstate(divide="ignore"):
            b = np.ceil(np.log2(self.dt_block / np.maximum(p.dt[mask], 1e-300)))
        b = np.clip(b, 0, nb).astype(np.int64)
        if floor is not None:
            b = np.maximum(b, floor)
        length = np.int64(1) << (nb - b)
        misaligned = (tick % length) != 0
        while np.any(misaligned):                 # a longer step must start on its own grid
            b[misaligned] += 1
            length = np.int64(1) << (nb - b)
            misaligned = (tick % length) != 0
        p.ibin[mask] = b
        p.tick0[mask] = tick
        p.tick1[mask] = tick + length
        self.sim.evolved.kick(mask, 0.5 * length.astype(np.float64) * self.tick_dt)

    def wake(self, source, tick):
        """Saitoh & Makino (2009): shorten the running steps of neighbours of ``source`` whose
        bins are more than MAX_BIN_GAP below; their opening half kick is corrected."""
        p, nb = self.sim.state.particles, self.NBIN
        req = self.required_bins(source)
        lazy = req > p.ibin
        if not np.any(lazy):
            return
        new_len = np.int64(1) << (nb - np.minimum(req[lazy], nb))
        new_end = (tick // new_len + 1) * new_len              # first grid point after tick
        idx = np.flatnonzero(lazy)
        shorter = new_end < p.tick1[idx]
        idx, new_end = idx[shorter], new_end[shorter]
        if idx.size == 0:
            return
        old_len = (p.tick1[idx] - p.tick0[idx]).astype(np.float64)
        new_len = (new_end - p.tick0[idx]).astype(np.float64)
        # the half kick taken at the start of the step becomes half of the shorter step
        self.sim.evolved.kick(idx, -0.5 * (old_len - new_len) * self.tick_dt)
        p.tick1[idx] = new_end
        p.ibin[idx] = np.minimum(req[idx], nb)

    def lead(self, tick):
        """Time from each step's middle to ``tick``: a rate times it predicts a variable that
        took its opening half kick, e.g. v(t) = v_stored + a (t - t_mid)."""
        p = self.sim.state.particles
        return (tick - 0.5 * (p.tick0 + p.tick1)).astype(np.float64) * self.tick_dt

    def synchronised_velocities(self, tick):
        """Velocities at ``tick`` (any particle, whether its step starts there or runs on)."""
        p = self.sim.state.particles
        return p.vxyz + p.axyz * self.lead(tick)

    def advance(self, dt_block: float) -> int:
        """Advance by ``dt_block``; returns the number of substeps."""
        sim = self.sim
        st, phys, ev, timestep = sim.state, sim.phys, sim.evolved, sim.timestep
        p = st.particles
        if "individual" not in p.features:
            p.add_feature("individual")
        if not np.any(p.dt):
            p.dt[:] = timestep.dt
        self.dt_block = float(dt_block)
        nt = np.int64(1) << self.NBIN
        self.tick_dt = self.dt_block / float(nt)
        t_start = st.time
        everyone = np.ones(p.n, bool)
        sim.order()                                   # tree for the limiter
        self.start_steps(everyone, np.int64(0))
        req = self.required_bins(everyone)            # block start: limit against neighbours
        slow = req > p.ibin
        if np.any(slow):
            ev.kick(slow, -0.5 * (p.tick1[slow] - p.tick0[slow]).astype(np.float64)
                    * self.tick_dt)
            p.dt[slow] = np.minimum(p.dt[slow], self.dt_block / 2.0 ** req[slow])
            self.start_steps(slow, np.int64(0))
        tick = np.int64(0)
        nsub = 0
        fresh = everyone                     # particles whose derivatives are of this time
        while tick < nt:
            t0 = perf_counter()
            if sim.sinks is not None:
                sim.sinks.housekeeping(fresh, self.synchronised_velocities(tick))
            tnext = p.tick1.min()
            dt_sub = float(tnext - tick) * self.tick_dt
            sim.drift(dt_sub)                                      # drift everyone
            predict_h(p, dt_sub)
            active = p.tick1 == tnext
            tick = tnext
            st.time = t_start + float(tnext) * self.tick_dt
            if not np.any(active):              # all of them were accreted during the drift
                fresh = active
                continue
            saved = ev.save()
            ev.predict(self.lead(tnext))                           # predicted to t(tnext)
            sim.active = active
            sim.updates += int(np.count_nonzero(active))
            inactive = ~active
            p.rho[inactive] = p.m[inactive] * (phys.hfact / p.h[inactive]) ** 3
            sim.timers["other"] += perf_counter() - t0
            saved = sim.derivatives(extras=saved, step_lengths=self.step_lengths)
            t1 = perf_counter()
            active = sim.active
            ev.restore(saved)
            ev.kick(active, 0.5 * (p.tick1[active] - p.tick0[active]).astype(np.float64)
                    * self.tick_dt)                               # closing half kick
            p.dt[active] = timestep.dt[active]
            if tick < nt:
                floor = sim.stages["forces"].ibin_neigh[active].astype(np.int64) - MAX_BIN_GAP
                self.start_steps(active, tick, np.minimum(floor, self.NBIN))
                self.wake(active, tick)
            fresh = active
            st.step += 1
            nsub += 1
            sim.timers["other"] += perf_counter() - t1
        sim.active = None
        st.time = t_start + self.dt_block
        st.dt_next = float(p.dt.min())
        for update in sim.operator_split:
            update(sim, self.dt_block)
        return nsub
