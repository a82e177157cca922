"""The drift with sinks, and the sink substepper inside it.

Without sinks the drift is x += dt v (:meth:`starsph.integrate.simulation.Simulation.drift`).
With sinks the sink-gas and sink-sink gravity are integrated inside it, an operator split of
the fast external forces as Phantom's step_extern (Price et al. 2018, PASA 35, e031, section
2.3.3, after Tuckerman, Berne & Martyna 1992); the sinks' runtime takes over the drift through
its ``drift`` hook (:meth:`.coupling.SinkCoupling.drift`, :mod:`starsph.physics_registry`).
"""
from __future__ import annotations

import math

import numpy as np

from ..integrate.errors import SimulationError
from .dynamics import advance_sinks

MAX_SUBSTEPS = 100000


def drift_with_sinks(coupling, dt: float) -> None:
    """Drift by ``dt`` in substeps tau, each a kick-drift-kick of gas and sinks under their
    mutual gravity, with the sink-sink part advanced by the 4th-order substepper of
    :mod:`starsph.sinks.dynamics`.

    tau is bounded by C_force sqrt(h/|a_sink|) over all gas, so every particle's encounter
    with a sink is resolved whatever its own (hydrodynamic) step.  The kicks are equal and
    opposite pair by pair, so linear and angular momentum are conserved to round-off.  Gas
    is accreted after each substep (as in Phantom), i.e. between the opening and closing half
    kicks of the hydrodynamic step: the accreted particle has taken its share of the opening
    kick and the closing kick is computed without it, so accretion leaves the total momentum
    exact.  ``coupling`` is the run's :class:`.coupling.SinkCoupling`."""
    st, phys, sinks = coupling.sim.state, coupling.sim.phys, coupling.sinkset
    p = st.particles
    res = coupling.fields()
    done, nsub = 0.0, 0
    while done < dt:
        tau_max = math.inf
        if p.n:
            with np.errstate(divide="ignore"):
                h_over_a = p.h / np.sqrt(np.sum(res["acc_gas"] ** 2, axis=0))
            tau_max = phys.c_force * math.sqrt(float(h_over_a.min()))
        remaining = dt - done
        # equal pieces of what is left, so the last one is not a sliver
        tau = remaining / max(1, math.ceil(remaining / tau_max * (1.0 - 1e-12)))
        half = 0.5 * tau
        p.vxyz += half * res["acc_gas"]
        sinks.vxyz += half * res["acc_sink_gas"]
        p.xyz += tau * p.vxyz
        advance_sinks(sinks.xyz, sinks.vxyz, sinks.m, tau, coupling.par.h_soft_sinksink,
                      order=4, kernel=phys.kernel)
        res = coupling.fields()
        p.vxyz += half * res["acc_gas"]
        sinks.vxyz += half * res["acc_sink_gas"]
        done = dt if tau >= remaining else done + tau
        after = coupling.accrete()
        if after is not None:
            p = st.particles
            res = after
        nsub += 1
        if nsub > MAX_SUBSTEPS:
            raise SimulationError(
                f"sink-gas gravity needed more than {MAX_SUBSTEPS} substeps in one drift at "
                f"t = {st.time:.6g}: gas is deep inside an unsoftened sink; set "
                "sinks.h_soft_sinkgas > 0 or raise sinks.f_acc")
