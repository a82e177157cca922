"""Ideal SPMHD with artificial resistivity and constrained hyperbolic/parabolic divergence
cleaning (Price 2012, JCP 231, 759; Price et al. 2018, PASA 35, e031, s2.10; Tricco, Price &
Bate 2016, JCP 322, 326), which declares itself (:mod:`starsph.physics_registry`):
:mod:`.declaration` (what it declares: section, fields, parameters, stages, evolved pairs,
.ev columns), :mod:`.config` (the ``mhd:`` section), :mod:`.params` (its code-unit parameters,
``phys.mhd``) and :mod:`.stages` (the runtime ``sim.mhd`` and its stages).  The MHD pair terms
are in the fused force loop (:mod:`starsph.forces.force_loop`).

The names below are imported on first use (PEP 562), so that the declaration and the config
section do not load Numba with every configuration or snapshot reader.
"""
import importlib

from ..lazy import lazy_exports

# .config imports the config's base model (starsph.config.base), which loads starsph.config
# first; the schema takes the section from .declaration (starsph.physics_registry).
importlib.import_module("..config", __name__)

_EXPORTS = {
    "MHDConfig": "config", "CleaningConfig": "config", "ResistivityConfig": "config",
    "MHDParams": "params", "TENSILE_MODES": "params", "build_mhd": "params",
    "MHDRun": "stages", "hdivb_over_b": "stages",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
