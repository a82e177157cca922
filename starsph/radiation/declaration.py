"""Radiation declares itself (:mod:`starsph.physics_registry`): the ``radiation:`` section
(:mod:`.config`, named here and imported on first use, since it loads PETSc), the fields
xi = E/rho and those derived from (rho, u, xi), the code-unit :class:`.config.RadiationSetup`
(``phys.radiation``), the operator-split implicit update with its exchange step limit
(:class:`.stage.RadiationUpdate`) and the .ev columns.

Radiation has no explicitly evolved pair and no per-particle constraint: xi changes only in the
implicit update after each step or block (Whitehouse & Bate 2004, MNRAS 350, 1078), which also
caps the next step or block (``dt_limit``, :meth:`.stage.RadiationUpdate.limit_step`).  Its one
derivative stage, after the forces (:class:`.stage.RadiationWork`, with
``radiation.radiation_force``), adds the force of the radiation pressure and integrates the
div v whose work the update applies.
"""
from __future__ import annotations

from ..fields import TEMPERATURE_DIMS, Field
from ..physics_registry import PhysicsDeclaration

#: xi = E/rho is evolved (by the implicit update); the rest is derived from (rho, u, xi) after
#: each update, for the snapshot.
FIELDS = (
    Field("xi", 1, "float64", (2, 0, -2), "radiation energy per unit mass xi = E/rho", True,
          None, "erg g-1", feature="radiation"),
    Field("radiation_temperature", 1, "float64", TEMPERATURE_DIMS,
          "radiation temperature (E/a)^(1/4)", False, None, "K", "float32", feature="radiation"),
    Field("kappa", 1, "float64", (2, -1, 0), "Rosseland mean opacity per unit mass", False,
          None, "cm2 g-1", "float32", feature="radiation"),
    Field("lambda", 1, "float64", (0, 0, 0), "flux limiter lambda(R) (Levermore & Pomraning "
          "1981; 1/3 optically thick)", False, None, "", "float32", feature="radiation"),
)

#: The radiation energy sum m xi (in etot), what boundary particles held at a T_amb^4 took
#: (booked into ebudget), and the last implicit update's Picard iterations, total Krylov
#: iterations and last Krylov residual.  Only runs with radiation have them, so the .ev files
#: of other runs, and their restarts, keep their columns.
EV_COLUMNS = ("erad", "eboundary", "radpicard", "radkrylov", "radresid")


def _params(cfg, units):
    from .config import build_radiation
    return build_radiation(cfg.radiation, units, cfg.eos)


def _migrate(data):
    from .config import migrate_run
    migrate_run(data)


def _check_run(run):
    from .config import check_run
    check_run(run)


def _stages(sim):
    if not sim.phys.radiation.radiation_force:
        return []
    from .stage import RadiationWork
    return [("forces", RadiationWork(sim))]


def _constraints(phys, n):
    if not phys.radiation.radiation_force:
        return []
    from .stage import RadiationCourant
    return [RadiationCourant(n)]


def _attach(sim):
    from .stage import RadiationUpdate

    class RadiationRun(RadiationUpdate):
        """The radiation of one run: the fields (xi from ``radiation.initial`` unless the
        initial conditions set it), the update after each step and the .ev values."""

        def __init__(self, sim):
            p = sim.state.particles
            self.fresh_xi = "radiation" not in p.features
            if self.fresh_xi:
                p.add_feature("radiation")
            if "temperature" not in p.features:
                p.add_feature("temperature")
            super().__init__(sim)

        def start(self, sim):
            if self.fresh_xi:
                p = sim.state.particles
                sim.densities()
                p.xi[:] = self.initial_xi(sim)

        def started(self, sim):
            self.derived_fields(sim)
            self.limit_step(sim)

        def restarted(self, sim):
            if self.fresh_xi:
                from ..integrate.errors import SimulationError
                raise SimulationError("radiation.enabled is true but the snapshot has no "
                                      "radiation field (xi): radiation cannot be switched on at "
                                      "a restart; start a new run")
            self.dt_limit = self.exchange_limit(sim.state.particles)

        def ev_row(self, sim):
            import numpy as np
            p = sim.state.particles
            return {"erad": float(np.sum(p.m * p.xi)),
                    "eboundary": float(sim.state.header.get("e_boundary", 0.0)),
                    **self.ev_values()}

    return RadiationRun(sim)


DECLARATION = PhysicsDeclaration(
    name="radiation", section="starsph.radiation.config:RadiationConfig",
    description="Radiation: flux-limited diffusion",
    fields=FIELDS, params=_params, check_run=_check_run, attach=_attach, split=True,
    stages=_stages, constraints=_constraints,
    ev_columns=EV_COLUMNS, energy_columns=("erad",), budget_columns=("eboundary",),
    migrate=_migrate, restart_keys=("solver.rtol", "solver.atol", "solver.max_it", "nonlinear.rtol",
                  "nonlinear.max_iterations", "nonlinear.forcing"))
