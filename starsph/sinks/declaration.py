"""Sinks declare themselves (:mod:`starsph.physics_registry`): the ``sinks:`` section and its
code-unit :class:`.config.SinkParams` (``phys.sinks``), the check that the run has self-gravity,
and the runtime :class:`.coupling.SinkCoupling` (``sim.sinks``: the sinks' potential on the
gas and their timestep constraint as a stage just before the timestep, accretion in the drift
it takes over, creation and merging at the start of each step, the energy booking; Bate,
Bonnell & Price 1995, MNRAS 277, 362; Price et al. 2018, PASA 35, e031, s2.8).

Sinks bring no particle field: their arrays are a :class:`.sinkset.SinkSet`, ``state.sinks``,
whose columns are :data:`starsph.fields.SINK_COLUMNS`.  No evolved pair either: the sinks are
advanced inside the drift (:mod:`.drift`).
"""
from __future__ import annotations

from ..physics_registry import PhysicsDeclaration, before


def _params(cfg, units):
    from .config import build_sinks
    return build_sinks(cfg.sinks, units)


def _check_run(run):
    from .config import check_run
    check_run(run)


def _attach(sim):
    from .coupling import SinkCoupling
    return SinkCoupling(sim)


def _check_off(sim):
    if sim.state.sinks is not None and sim.state.sinks.n:
        from ..integrate.errors import SimulationError
        raise SimulationError("the state has sink particles but sinks.enabled is false")


def _stages(sim):
    return [(before("timestep"), sim.sinks)]


def _constraints(phys, n):
    from .coupling import SinkForce
    return [SinkForce(n)]


DECLARATION = PhysicsDeclaration(
    name="sinks", section="starsph.sinks.config:SinksConfig", description="Sink particles",
    params=_params, check_run=_check_run, check_off=_check_off, attach=_attach,
    stages=_stages, constraints=_constraints)
