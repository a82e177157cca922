"""The field registry: the single source of truth for every per-particle array.

Each :class:`Field` says how an array is stored in memory (``ParticleSet``), what it is called
in the Phantom-style view (``/particles``) and the GADGET-style view (``/PartType0``) of a
snapshot, its physical dimension (exponents of length, mass, time in code units), its on-disk
dtype, and whether a restart needs it.  Readers, writers, ``starsph info`` and the docs table
are all generated from :data:`PARTICLE_FIELDS` (docs/design.md, Field registry and snapshots).
:data:`SINK_COLUMNS` does the same for the sink arrays (``SinkSet``, ``/sinks``, the sink log).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

L, M, T = 1, 1, 1
TEMPERATURE_DIMS = ("K",)           # kelvin in memory and on disk (no code unit)


@dataclass(frozen=True)
class Field:
    name: str                    # attribute of ParticleSet and dataset name under /particles
    ncomp: int                   # 1 for scalars, 3 for vectors (stored (3, N) in memory, (N, 3) on disk)
    dtype: str                   # in-memory dtype
    dims: tuple                  # (length, mass, time) exponents; ("B",) for magnetic fields
    description: str
    restart: bool                # needed to continue a run bitwise
    gadget: str | None = None    # name in /PartType0 (hard link), if any
    unit: str = ""               # astropy unit string of the cgs value, for humans
    disk_dtype: str | None = None
    feature: str = ""            # "" for every run; "temperature" etc. only for runs with them

    @property
    def stored_dtype(self) -> str:
        return self.disk_dtype or self.dtype


#: The fields of every run and of the physics written out here; the self-declaring physics
#: (:mod:`starsph.physics_registry`: MHD, radiation) add theirs after these.
CORE_FIELDS: tuple[Field, ...] = (
    Field("iorig", 1, "int64", (0, 0, 0), "unique particle identifier", True, "ParticleIDs"),
    Field("itype", 1, "int8", (0, 0, 0), "particle type (1 = gas, Phantom convention)", True),
    Field("xyz", 3, "float64", (1, 0, 0), "position", True, "Coordinates", "cm"),
    Field("vxyz", 3, "float64", (1, 0, -1), "velocity", True, "Velocities", "cm s-1"),
    Field("m", 1, "float64", (0, 1, 0), "particle mass", True, "Masses", "g"),
    Field("h", 1, "float64", (1, 0, 0),
          "smoothing length h (kernel support radkern*h; h = hfact (m/rho)^(1/3))", True, None, "cm"),
    Field("u", 1, "float64", (2, 0, -2), "specific internal energy", True, "InternalEnergy", "erg g-1"),
    Field("alpha", 1, "float64", (0, 0, 0), "artificial viscosity parameter (Cullen & Dehnen 2010)", True),
    Field("axyz", 3, "float64", (1, 0, -2), "acceleration at the last force evaluation", True, None, "cm s-2"),
    Field("dudt", 1, "float64", (2, 0, -3), "du/dt at the last force evaluation", True, None, "erg g-1 s-1"),
    Field("rho", 1, "float64", (-3, 1, 0), "SPH density", False, "Density", "g cm-3"),
    Field("omega", 1, "float64", (0, 0, 0), "grad-h term Omega (Price & Monaghan 2004b); "
          "read by neighbours on their later individual steps", True),
    Field("pressure", 1, "float64", (-1, 1, -2), "gas pressure", False, None, "dyn cm-2"),
    Field("cs", 1, "float64", (1, 0, -1), "sound speed", False, None, "cm s-1", "float32"),
    Field("divv", 1, "float64", (0, 0, -1), "velocity divergence (predicts the next h)", True, None, "s-1"),
    Field("curlvxyz", 3, "float64", (0, 0, -1), "velocity curl", False, None, "s-1", "float32"),
    Field("temperature", 1, "float64", TEMPERATURE_DIMS, "gas temperature mu m_H P/(rho k_B)",
          False, "Temperature", "K", "float32", feature="temperature"),
    # -- individual (block) timesteps: bin, start and end tick of the current step, allowed dt
    Field("ibin", 1, "int8", (0, 0, 0), "timestep bin: dt = dt_block / 2^ibin", True,
          feature="individual"),
    Field("tick0", 1, "int64", (0, 0, 0), "start of the current step, in ticks of "
          "dt_block / 2^30", True, feature="individual"),
    Field("tick1", 1, "int64", (0, 0, 0), "end of the current step (ticks)", True,
          feature="individual"),
    Field("dt", 1, "float64", (0, 0, 1), "timestep the last force evaluation allowed", True,
          None, "s", feature="individual"),
)

CORE_FEATURES = ("temperature", "individual")


def _assemble() -> None:
    """PARTICLE_FIELDS, FEATURES and FIELD_BY_NAME: the core fields and features, then each
    declared physics' fields (at the end, or right after the field its ``fields_after`` names)
    and, if it has any, its name as a feature (the sinks have none; built on first use,
    PEP 562, since the declarations import :class:`Field` from here)."""
    from .physics_registry import declarations
    fields, features = list(CORE_FIELDS), list(CORE_FEATURES)
    for decl in declarations():
        if decl.fields:
            at = (len(fields) if decl.fields_after is None
                  else [f.name for f in fields].index(decl.fields_after) + 1)
            fields[at:at] = decl.fields
            features.append(decl.name)
    globals().update(PARTICLE_FIELDS=tuple(fields), FEATURES=tuple(features),
                     FIELD_BY_NAME={f.name: f for f in fields})


def _get(name: str):
    if name not in globals():
        _assemble()
    return globals()[name]


def __getattr__(name):
    if name in ("PARTICLE_FIELDS", "FEATURES", "FIELD_BY_NAME"):
        return _get(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def fields_for(features=()) -> tuple[Field, ...]:
    """The registry fields a run with these ``features`` (e.g. ``{"mhd"}``) carries."""
    known, registry = _get("FEATURES"), _get("PARTICLE_FIELDS")
    unknown = set(features) - set(known)
    if unknown:
        raise ValueError(f"unknown particle feature(s) {sorted(unknown)}; known: {known}")
    return tuple(f for f in registry if not f.feature or f.feature in features)


def allocate(field: Field, n: int) -> np.ndarray:
    """A zeroed in-memory array for ``field`` with ``n`` particles."""
    shape = (n,) if field.ncomp == 1 else (field.ncomp, n)
    return np.zeros(shape, dtype=field.dtype)


# -- sinks: the one declaration of the sink arrays -----------------------------------------


@dataclass(frozen=True)
class SinkColumn:
    """One sink array: its :class:`~starsph.sinks.SinkSet` attribute and its snapshot column.

    ``field.name`` is the ``/sinks`` dataset and sink-dict key (Phantom's names, as in its
    ``xyzmh_ptmass_label``, src/main/part.F90, where Phantom has the quantity); ``field.dims``,
    ``unit``, ``description`` and ``gadget`` (``/PartType5``) are as for a particle field.  The SinkSet, the snapshot writer and
    readers, :mod:`starsph.io.readers` and the sink log all read this table.
    """
    attr: str                        # SinkSet attribute: (n,) or (3, n), field.dtype
    field: Field
    unit_attributes: bool = True     # False: the dataset carries no unit attributes (layout 1)
    required: bool = False           # every sink dict and /sinks group has it


SINK_COLUMNS: tuple[SinkColumn, ...] = (
    SinkColumn("xyz", Field("xyz", 3, "float64", (1, 0, 0), "sink position", True, "Coordinates",
                            "cm"), required=True),
    SinkColumn("vxyz", Field("vxyz", 3, "float64", (1, 0, -1), "sink velocity", True,
                             "Velocities", "cm s-1"), required=True),
    SinkColumn("m", Field("m", 1, "float64", (0, 1, 0), "sink mass", True, "Masses", "g"),
               required=True),
    SinkColumn("r_acc", Field("h", 1, "float64", (1, 0, 0), "sink accretion radius", True,
                              "SinkRadius", "cm"), required=True),
    SinkColumn("h_soft", Field("hsoft", 1, "float64", (1, 0, 0),
                               "sink gravitational softening length", True, None, "cm")),
    SinkColumn("macc", Field("maccreted", 1, "float64", (0, 1, 0), "mass accreted since formation",
                             True, None, "g")),
    SinkColumn("spin", Field("spinxyz", 3, "float64", (2, 1, -1), "sink spin angular momentum",
                             True, None, "g cm2 s-1")),
    SinkColumn("t_form", Field("tbirth", 1, "float64", (0, 0, 1), "formation time", True, None,
                               "s")),
    SinkColumn("id", Field("id", 1, "int64", (0, 0, 0), "unique sink identifier", True,
                           "ParticleIDs")),
    SinkColumn("mdot", Field("mdot", 1, "float64", (0, 1, -1),
                             "accretion rate over the last output interval", True, None,
                             "g s-1")),
    # accretion-rate bookkeeping (SinkSet.close_mdot_window), plain columns in layout 1
    SinkColumn("dm_window", Field("dm_window", 1, "float64", (0, 1, 0),
                                  "mass accreted since t_window", True, None, "g"),
               unit_attributes=False),
    SinkColumn("t_window", Field("t_window", 1, "float64", (0, 0, 1),
                                 "start of the current accretion-rate window", True, None, "s"),
               unit_attributes=False),
)

SINK_COLUMN_BY_ATTR = {c.attr: c for c in SINK_COLUMNS}
# the sink columns written with unit attributes, by snapshot name
SINK_FIELDS: tuple[Field, ...] = tuple(c.field for c in SINK_COLUMNS if c.unit_attributes)
SINK_FIELD_BY_NAME = {f.name: f for f in SINK_FIELDS}
REQUIRED_SINK_KEYS = tuple(c.field.name for c in SINK_COLUMNS if c.required)
