"""Radiation: implicit two-temperature flux-limited diffusion (FLD).

The gas specific energy u and the radiation energy per unit mass xi = E/rho evolve as
(Whitehouse & Bate 2004, MNRAS 350, 1078; Whitehouse, Bate & Monaghan 2005, MNRAS 364, 1367):

    rho D xi/Dt = -div F - grad v : P + c kappa_P rho (a T_g^4 - E),
    rho D u/Dt  = -p div v + (dissipation) - c kappa_P rho (a T_g^4 - E),

with F = -(c lambda / (kappa_R rho)) grad E, the Levermore & Pomraning (1981) flux limiter and
Eddington tensor (:mod:`.limiter`); the gas feels the force of the radiation.  The work term
and the force are those of the isotropic radiation pressure lambda E (:mod:`.pressure`).  The
diffusion, the gas-radiation exchange and the work are integrated implicitly over a step,
operator-split from the hydrodynamics (:mod:`.implicit`, run by :mod:`.stage`; the force is a
derivative stage): u is eliminated particle by particle, and the symmetric positive-definite
system for E, laid out row by row in tree order on the CSR neighbour lists of
:mod:`starsph.tree.neighbours`, is solved with a PETSc Krylov method (:mod:`.solver`).
Opacities: :mod:`.opacity`; a and c in code units: :mod:`.constants`; the ``radiation:``
config section and its code-unit objects: :mod:`.config`.  The gas, u = c_v T, is the run's
EOS (:mod:`starsph.eos.ideal_gas`).

The names below are imported on first use (PEP 562), so that the config section does not load
Numba and PETSc with every configuration.
"""
import importlib

from ..lazy import lazy_exports

# .config imports the config's base model (starsph.config.base), which loads starsph.config
# first; the schema takes the section from .declaration (starsph.physics_registry).
importlib.import_module("..config", __name__)

_EXPORTS = {
    "flux_limiter": "limiter", "eddington_factor": "limiter",
    "ConstantOpacity": "opacity", "PowerLawOpacity": "opacity", "BellLinOpacity": "opacity",
    "TableOpacity": "opacity", "OpacityRangeError": "opacity",
    "KrylovSettings": "solver", "RadiationSolveError": "solver", "solve_csr": "solver",
    "ImplicitFLD": "implicit", "RadiationStepReport": "implicit",
    "radiation_constants": "constants",
    "RadiationConfig": "config", "RadiationSetup": "config", "build_radiation": "config",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
