"""Sink particles (Bate, Bonnell & Price 1995, MNRAS 277, 362; Price et al. 2018, PASA 35, e031 s2.8).

Plain-array functions for the step driver to call:

* :class:`SinkSet`            structure-of-arrays container, snapshot dict conversion
* :mod:`.gravity`             sink-sink and sink-gas accelerations/potentials (direct, softened)
* :mod:`.dynamics`            symplectic substepping of the sinks, the sink timestep
* :mod:`.accretion`           BBP95 accretion tests and the conservative update
* :mod:`.creation`            creation criteria (with failure names) and ``form_sink``
* :mod:`.merging`             optional merging of bound sink pairs
* :class:`SinkLog`            appendable per-run sink time series

and the sinks in a run, which declare themselves (:mod:`starsph.physics_registry`):
:mod:`.declaration` (what they declare), :mod:`.config` (the ``sinks:`` section and its
code-unit parameters), :mod:`.coupling` (the stage coupling them to the gas: potential,
timestep constraint, accretion, creation, merging, energy booking) and :mod:`.drift` (the
drift with the sink substepper).

The names below are imported on first use (PEP 562), so that the declaration and the config
section do not load Numba with every configuration or snapshot reader.
"""
import importlib

from ..lazy import lazy_exports

# .config imports the config's base model (starsph.config.base), which loads starsph.config
# first; the schema takes the section from .declaration (starsph.physics_registry).
importlib.import_module("..config", __name__)

_EXPORTS = {
    "SinkSet": "sinkset", "SNAPSHOT_NAMES": "sinkset",
    "sink_gas_accel": "gravity", "sink_sink_accel": "gravity", "sink_accelerations": "gravity",
    "advance_sinks": "dynamics", "sink_timestep": "dynamics", "sink_energy": "dynamics",
    "DTFAC_DEFAULT": "dynamics",
    **dict.fromkeys(("AccretionResult", "accrete", "classify_accretion", "add_to_sink",
                     "REASON_NAMES", "NOT_NEAR", "ACCRETED_INNER", "ACCRETED", "REJECT_UNBOUND",
                     "REJECT_ANGMOM", "REJECT_NOT_MOST_BOUND", "NOT_ACCRETABLE"), "accretion"),
    **dict.fromkeys(("CRITERIA", "check_creation", "clump_energies", "clump_members",
                     "find_candidate", "form_sink", "neighbours_within"), "creation"),
    "SinkLog": "log", "read_sink_log": "log", "MergeResult": "merging", "merge_sinks": "merging",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS)
