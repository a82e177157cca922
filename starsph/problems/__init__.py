"""The named problems of ``starsph new``: their configuration, initial conditions and the figure
each one reports.

Each problem declares itself in a small config module, ``<module>_config.py``, beside its
set-up module: the pydantic model of its ``problem:`` section, the other sections' defaults of a
good run, what it needs (MHD, gravity, a periodic box), any cross-checks against the
other sections and its named set-ups, as a :class:`ProblemSpec` in that module's ``PROBLEMS``.
:data:`CONFIG_MODULES` lists those modules (one line per module; their order is the order in
which problems are listed), and :mod:`starsph.config.schema` assembles the ``problem:`` union
from them.  The config modules import only :mod:`starsph.config.base`, so that a configuration
loads no Numba.

Each set-up module provides ``initial_conditions(cfg, phys) -> SimState`` (``phys`` is the
:class:`starsph.physics.Physics` of the run) and ``report(run_dir, cfg) -> list[Path]``
(PNG figures comparing the run with its reference solution).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from importlib import import_module
from typing import Callable, Optional

#: The problems' config modules, in the order the problems are listed (one line each).
CONFIG_MODULES = (
    "shock_tube_config",
    "mhd_shock_tube_config",
    "alfven_wave_config",
    "orszag_tang_config",
    "current_loop_config",
    "divb_blob_config",
    "evrard_config",
    "cloud_config",
    "sedov_config",
    "kelvin_helmholtz_config",
    "uniform_box_config",
    "rad_equilibration_config",
    "rad_diffusion_config",
    "rad_shock_config",
)


@dataclass(frozen=True)
class ProblemSpec:
    """One named problem.

    ``model`` is the pydantic model of its ``problem:`` section (its ``type`` field's default is
    the name), ``module`` the module (in this package) of its ``initial_conditions`` and
    ``report``, ``defaults`` the other sections' values of a good default run (merged over the
    section defaults by :func:`starsph.config.default_config`), the flags what the run must
    enable (``periodic``: a periodic box, so no self-gravity), ``check(run)`` cross-checks of
    a validated RunConfig against the other sections (raises ValueError naming the key), and
    ``setups`` the named set-ups: name -> changes to the default run (as Phantom's setups).
    """

    model: type
    module: str
    defaults: dict = field(default_factory=dict)
    periodic: bool = False
    mhd: bool = False
    gravity: bool = False
    check: Optional[Callable] = None
    setups: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.model.model_fields["type"].default


@lru_cache(maxsize=None)
def _specs() -> tuple:
    specs = []
    for module in CONFIG_MODULES:
        specs += import_module(f"{__name__}.{module}").PROBLEMS
    return tuple(specs)


def problem_specs() -> dict:
    """name -> :class:`ProblemSpec` of every registered problem, in :data:`CONFIG_MODULES`
    order."""
    return {spec.name: spec for spec in _specs()}


def problem_module(name: str):
    specs = problem_specs()
    try:
        return import_module(f"{__name__}.{specs[name].module}")
    except KeyError:
        raise ValueError(f"unknown problem {name!r}; choose one of {sorted(specs)}") from None
