"""Self-gravity declares itself (:mod:`starsph.physics_registry`): the ``gravity:`` section
(:mod:`.config`), placed after ``mhd:`` (both follow ``output:``); the fields of the
``gravity`` feature (the potential and the grad-softening zeta, Price & Monaghan 2007), kept
where they were in the registry, after the core curl v; the code-unit
:class:`.params.GravityParams` (``phys.gravity``, None without gravity); and the tree-gravity
stage (:class:`.stages.Gravity`), in place of the ``gravity`` slot every run has, where a run
without gravity zeroes the accelerations.

What stays outside this package, since other parts read it in every run: the zeta term of
the fused force loop (:class:`starsph.integrate.stages.Forces` passes the flag and p.zeta),
``epot`` in every run's .ev columns and the energy scale (:mod:`starsph.integrate.
diagnostics`, with the sinks' potential), and the header entry ``gravity``
(:meth:`starsph.physics.Physics.header`, like ``mhd``).
"""
from __future__ import annotations

from ..fields import Field
from ..physics_registry import PhysicsDeclaration, instead

#: The order is that of the snapshots' datasets (after the core field ``curlvxyz``).
FIELDS = (
    Field("poten", 1, "float64", (2, 0, -2), "gravitational potential per unit mass (G = 1)",
          False, "Potential", "erg g-1", feature="gravity"),
    Field("zeta", 1, "float64", (5, -1, -2), "grad-softening term zeta (Price & Monaghan "
          "2007 eq. 27, G x length^2), read by neighbours on their later steps", True,
          None, "cm5 g-1 s-2", feature="gravity"),
)


def _params(cfg, units):
    from .params import build_gravity
    return build_gravity(cfg.gravity, units)


def _check_run(run):
    from .config import check_run
    check_run(run)


def _attach(sim):
    """The particles get the gravity fields they lack (a state made without them)."""
    p = sim.state.particles
    if "gravity" not in p.features:
        p.add_feature("gravity")
    return None


def _stages(sim):
    from .stages import Gravity
    return [(instead("gravity"), Gravity(sim.phys))]


DECLARATION = PhysicsDeclaration(
    name="gravity", section="starsph.gravity.config:GravityConfig", description="Self-gravity",
    section_after="output", fields=FIELDS, fields_after="curlvxyz", params=_params,
    check_run=_check_run, attach=_attach, stages=_stages)
