"""The physics that declare themselves: each fills in one :class:`PhysicsDeclaration` in its own
package, and :data:`DECLARATION_MODULES` registers it (one line).

From the declarations the rest of the code takes, with no branch of its own for that physics:

- the config section ``<name>:`` of :class:`starsph.config.schema.RunConfig` (its pydantic
  model ``section``, which has an ``enabled`` flag, and ``description``), placed after the
  sections every run has or right after the one named by ``section_after``, and the checks
  against the other sections (``check_run``);
- the particle fields (``fields``: :class:`starsph.fields.Field` records whose ``feature`` is
  the name) in :data:`starsph.fields.PARTICLE_FIELDS` (at the end, or right after the field
  named by ``fields_after``), hence in snapshots and restarts;
- the code-unit parameters (``params(cfg, units)``, when the section is enabled), which the
  run's :class:`starsph.physics.Physics` holds as ``phys.<name>`` (None when disabled), and
  the snapshot header entries made from them (``header``);
- what one run of the physics does (``attach(sim)``, its runtime object, ``sim.<name>``):
  derivative stages inserted after a named stage, just before one (:func:`before`), or in
  place of a core stage's slot (:func:`instead`; ``stages``), an operator-split update after each step or block (``split``: the runtime is
  called ``(sim, dt)`` and may hold a ``dt_limit`` on the next step or block), the evolved
  (variable, rate) pairs (``evolved``) and the per-particle timestep constraints
  (``constraints``);
- what a run without the physics refuses (``check_off(sim)``, raising SimulationError when the
  state carries the physics' data; the declared particle fields are checked without it);
- its ``.ev`` columns (``ev_columns``, filled by the runtime's ``ev_row(sim)``), of which
  ``energy_columns`` are part of ``etot`` and ``budget_columns`` booked into ``ebudget``;
  they are written only by runs that have the physics, after every run's columns, unless
  ``ev_every_run``: then they are in every run's layout
  (:data:`starsph.integrate.diagnostics.EV_COLUMNS`), zeros without the physics.

The runtime may also define ``start(sim)`` (a new run, before the first evaluation),
``started(sim)`` (after it), ``restarted(sim)`` (a run continued from a snapshot),
``check_health(sim, glob)`` (at each .ev row, raising SimulationError), ``wrap()``
(map its own positions into the periodic box, with the gas at every evaluation) and
``drift(sim, dt)``, which may take over the drift x += dt v of the steppers (returning True
when it has drifted the gas: the sinks, whose gravity is substepped inside it).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import import_module
from typing import Callable, Optional

#: One line per self-declaring physics: the module holding its ``DECLARATION``.  The order is
#: that of the particle fields, the .ev columns and the config sections (of those in the same
#: place).
DECLARATION_MODULES = (
    "starsph.mhd.declaration",
    "starsph.gravity.declaration",
    "starsph.sinks.declaration",
    "starsph.radiation.declaration",
)

#: The prefix of a stage anchor that inserts the declared stage just before the named stage.
BEFORE = "before:"
#: The prefix of a stage anchor that puts the declared stage in place of the named core stage
#: (a slot every run has: ``gravity``, which zeroes the accelerations without self-gravity).
INSTEAD = "instead:"


def before(stage: str) -> str:
    """The anchor (of a ``stages`` entry) that puts a declared stage just before ``stage``."""
    return BEFORE + stage


def instead(stage: str) -> str:
    """The anchor (of a ``stages`` entry) that puts a declared stage in place of ``stage``."""
    return INSTEAD + stage


@dataclass(frozen=True)
class PhysicsDeclaration:
    """What a physics brings (module docstring); every hook is optional but ``section``."""

    name: str                                   # config section, phys.<name>, particle feature
    section: object                             # pydantic model of the section (``enabled``),
                                                # or "module:name" of it, imported on first use
    description: str                            # the section's comment in the YAML
    section_after: Optional[str] = None         # the section it follows (None: after all
                                                # the sections every run has)
    fields: tuple = ()                          # starsph.fields.Field, feature == name
    fields_after: Optional[str] = None          # the field they follow (None: at the end)
    params: Optional[Callable] = None           # (cfg, units) -> code-unit parameters
    check_run: Optional[Callable] = None        # (run config) -> None, raises ValueError
    header: Optional[Callable] = None           # params -> {snapshot header entry: value}
    attach: Optional[Callable] = None           # sim -> runtime object (sim.<name>)
    split: bool = False                         # the runtime is an operator-split update
    check_off: Optional[Callable] = None        # sim -> None when off, raises SimulationError
    stages: Optional[Callable] = None           # sim -> [(after stage name | before(name)
                                                #         | instead(name), Stage)]
    evolved: Optional[Callable] = None          # phys -> (integrate.evolved.Pair, ...)
    constraints: Optional[Callable] = None      # (phys, n) -> [integrate.constraints.Constraint]
    ev_columns: tuple = ()                      # filled by runtime.ev_row(sim)
    energy_columns: tuple = ()                  # of ev_columns: part of etot
    budget_columns: tuple = ()                  # of ev_columns: booked into ebudget
    ev_every_run: bool = False                  # ev_columns are in every run's .ev layout
    restart_keys: tuple = ()                    # keys of its section a restart may change
    migrate: Optional[Callable] = None          # (raw run dict) -> None: moves keys of older
                                                # versions (configs stored in snapshots)

    def section_model(self) -> type:
        """The section's model (imported here when ``section`` names it, so that reading the
        fields of a snapshot loads no solver library)."""
        if isinstance(self.section, str):
            module, _, name = self.section.partition(":")
            return getattr(import_module(module), name)
        return self.section


@lru_cache(maxsize=None)
def declarations() -> tuple:
    """Every registered :class:`PhysicsDeclaration`, in :data:`DECLARATION_MODULES` order."""
    return tuple(import_module(module).DECLARATION for module in DECLARATION_MODULES)


def enabled(phys) -> tuple:
    """The declarations whose physics the run of ``phys`` (a Physics) has."""
    return tuple(d for d in declarations() if getattr(phys, d.name, None) is not None)
