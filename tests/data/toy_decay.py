"""A toy physics for tests/test_declarations.py, declared as a physics package would be: a
passive tracer c carried by each particle that decays as dc/dt = -c / tau (exact solution
c0 exp(-t/tau)), with its own config section, particle fields, code-unit parameter, stage,
evolved pair, timestep constraint (dt <= C tau) and .ev column.  Nothing in starsph names it;
the test adds its module to starsph.physics_registry.DECLARATION_MODULES."""
import numpy as np
from pydantic import Field

from starsph.config.base import _Model
from starsph.fields import Field as ParticleField
from starsph.physics_registry import PhysicsDeclaration


class ToyConfig(_Model):
    enabled: bool = Field(False, description="Decaying tracer (a test physics)")
    tau: float = Field(1.0, gt=0, description="Decay time (code units)")
    C: float = Field(0.1, gt=0, le=1, description="Step limit dt <= C tau")


FIELDS = (ParticleField("tracer", 1, "float64", (0, 0, 0), "decaying tracer c", True,
                        feature="toy"),
          ParticleField("dtracerdt", 1, "float64", (0, 0, -1), "dc/dt at the last evaluation",
                        True, feature="toy"))


def _stages(sim):
    from starsph.integrate.stages import Stage

    class Decay(Stage):
        name = "toy_decay"

        def __call__(self, sim, ev):
            p, act = sim.state.particles, sim.active_mask()
            p.dtracerdt[act] = -p.tracer[act] / sim.phys.toy["tau"]

    return [("forces", Decay())]


def _constraints(phys, n):
    from starsph.integrate.constraints import DtMax

    class DecayTime(DtMax):
        name = "toy decay"

    return [DecayTime(n, phys.toy["C"] * phys.toy["tau"])]


def _evolved(phys):
    from starsph.integrate.evolved import Pair
    return (Pair("tracer", "dtracerdt"),)


class ToyRun:
    def __init__(self, sim):
        sim.state.particles.add_feature("toy")

    def start(self, sim):
        sim.state.particles.tracer[:] = 1.0

    def ev_row(self, sim):
        p = sim.state.particles
        return {"tracermass": float(np.sum(p.m * p.tracer))}


DECLARATION = PhysicsDeclaration(
    name="toy", section=ToyConfig, description="A decaying tracer (tests)", fields=FIELDS,
    params=lambda cfg, units: {"tau": cfg.toy.tau, "C": cfg.toy.C},
    attach=ToyRun, stages=_stages, evolved=_evolved, constraints=_constraints,
    ev_columns=("tracermass",))
