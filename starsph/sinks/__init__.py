"""Sink particles (Bate, Bonnell & Price 1995, MNRAS 277, 362; Price et al. 2018, PASA 35, e031 s2.8).

Plain-array functions for the step driver to call:

* :class:`SinkSet`            structure-of-arrays container, snapshot dict conversion
* :mod:`.gravity`             sink-sink and sink-gas accelerations/potentials (direct, softened)
* :mod:`.dynamics`            symplectic substepping of the sinks, the sink timestep
* :mod:`.accretion`           BBP95 accretion tests and the conservative update
* :mod:`.creation`            creation criteria (with failure names) and ``form_sink``
* :mod:`.merging`             optional merging of bound sink pairs
* :class:`SinkLog`            appendable per-run sink time series
"""
from .sinkset import SinkSet, SNAPSHOT_NAMES
from .gravity import sink_gas_accel, sink_sink_accel, sink_accelerations
from .dynamics import advance_sinks, sink_timestep, sink_energy, DTFAC_DEFAULT
from .accretion import (AccretionResult, accrete, classify_accretion, add_to_sink, REASON_NAMES,
                        NOT_NEAR, ACCRETED_INNER, ACCRETED, REJECT_UNBOUND, REJECT_ANGMOM,
                        REJECT_NOT_MOST_BOUND, NOT_ACCRETABLE)
from .creation import (CRITERIA, check_creation, clump_energies, clump_members, find_candidate,
                       form_sink, neighbours_within)
from .log import SinkLog, read_sink_log
from .merging import MergeResult, merge_sinks

__all__ = [
    "SinkSet", "SNAPSHOT_NAMES",
    "sink_gas_accel", "sink_sink_accel", "sink_accelerations",
    "advance_sinks", "sink_timestep", "sink_energy", "DTFAC_DEFAULT",
    "AccretionResult", "accrete", "classify_accretion", "add_to_sink", "REASON_NAMES",
    "NOT_NEAR", "ACCRETED_INNER", "ACCRETED", "REJECT_UNBOUND", "REJECT_ANGMOM",
    "REJECT_NOT_MOST_BOUND", "NOT_ACCRETABLE",
    "CRITERIA", "check_creation", "clump_energies", "clump_members", "find_candidate",
    "form_sink", "neighbours_within",
    "SinkLog", "read_sink_log", "MergeResult", "merge_sinks",
]
