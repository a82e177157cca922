"""The ``gravity:`` section of a run: self-gravity by a tree walk with kernel-softened forces and
the grad-softening term (Price & Monaghan 2007), isolated.

The schema takes the section from the gravity declaration (:mod:`.declaration`); this module
imports only the config's base models, so that a configuration loads no Numba.
"""
from __future__ import annotations

from pydantic import Field

from ..config.base import _Model


class GravityConfig(_Model):
    enabled: bool = Field(False, description=(
        "Self-gravity: tree walk with kernel-softened forces and the grad-softening term "
        "(Price & Monaghan 2007); isolated (a cloud's periodic medium box included)"))
    theta: float = Field(0.5, gt=0, le=1, description="Tree opening angle")


def check_run(run) -> None:
    """The checks of ``gravity:`` against the problem: a self-gravitating problem needs it, a
    periodic box refuses it (no periodic gravity yet)."""
    from ..problems import problem_specs
    spec = problem_specs()[run.problem.type]
    if spec.gravity and not run.gravity.enabled:
        raise ValueError(f"problem {run.problem.type!r} is self-gravitating: set "
                         "gravity.enabled: true")
    if run.gravity.enabled and spec.periodic:
        raise ValueError(f"gravity.enabled: problem {run.problem.type!r} is a periodic box, "
                         "and self-gravity has open boundaries only (no periodic gravity yet)")
