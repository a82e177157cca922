"""Open a starsph snapshot in yt, pynbody, plonk or sarracen with its units right.

The snapshot file carries what each reader's format allows (docs/readers.md): ``/Header``
``Time_GYR`` for pynbody, the Phantom ``/header`` for plonk, ``/Units`` with the code units.
What a reader cannot take from the file is set here, once, by one entry point per reader:

* :func:`to_yt`: ``yt.load`` with ``unit_base`` (the code units in cgs) and a
  ``bounding_box`` equal to the snapshot's box (it is centred on the origin; yt's GADGET
  frontend would otherwise assume 0..BoxSize in kpc and 1e10 Msun);
* :func:`to_pynbody`: ``pynbody.load`` with ``smooth`` = h (the file's ``SmoothingLength`` is
  the GADGET support radius 2h, while pynbody's cubic kernel reaches to 2 x ``smooth``), ``B``
  in gauss and the time from the snapshot;
* :func:`to_plonk`: ``plonk.load_snap`` with the per-particle masses and the stored density,
  pressure, sound speed and temperature (plonk derives these itself only for Phantom's
  ``ieos`` 1-3, not for the barotropic EOS);
* :func:`to_sarracen`: a ``SarracenDataFrame`` as ``sarracen.read_phantom`` builds one from a
  Phantom dump (code units, Phantom column names, ``params`` with ``mass``, ``hfact``, the unit
  factors and the time, the kernel set), with the sinks as a second frame.

The readers are the optional dependency group ``starsph[readers]``; each function imports its
reader only when called.
"""
from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np

from .api import load_snapshot
from .layout import GYR_S

__all__ = ["to_yt", "to_pynbody", "to_plonk", "to_sarracen", "yt_unit_base"]


def _import(name: str):
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        raise ImportError(f"starsph.io.to_{name} needs {name}, which does not import ({exc}); "
                          "install the readers with `pip install starsph[readers]`") from exc


def _open(path):
    """The snapshot as :class:`Snapshot` (checks that it is a readable starsph file)."""
    path = Path(path)
    return path, load_snapshot(path)


def _b_factor(snap) -> float:
    """Code-to-gauss factor of the stored magnetic field (its ``cgs_conversion_factor``)."""
    return float(snap.units.cgs_factor(("B",)))


def _bounds(snap) -> np.ndarray:
    """(3, 2) code-unit bounds: the box, or for open boundaries the extent of the gas with
    each particle's kernel support 2h and of the sinks (what yt needs to hold them all)."""
    if snap.box is not None:
        return np.stack([np.asarray(snap.box.lo, float), np.asarray(snap.box.hi, float)], 1)
    xyz = np.asarray(snap["xyz"], dtype=np.float64)
    reach = 2.0 * np.asarray(snap["h"], dtype=np.float64)[:, None]
    sinks = np.asarray(snap.sinks.get("xyz", np.zeros((0, 3))), dtype=np.float64).reshape(-1, 3)
    lo = np.min(np.concatenate([xyz - reach, sinks]), axis=0)
    hi = np.max(np.concatenate([xyz + reach, sinks]), axis=0)
    pad = 1e-6 * np.max(hi - lo)
    return np.stack([lo - pad, hi + pad], 1)


# ------------------------------------------------------------------------------------- yt


def yt_unit_base(path) -> dict:
    """The ``unit_base`` for yt's GADGET frontend: the code units in cgs (``/Units``)."""
    _, snap = _open(path)
    u = snap.units
    return {"UnitLength_in_cm": float(u.udist), "UnitMass_in_g": float(u.umass),
            "UnitVelocity_in_cm_per_s": float(u.uvel),
            "UnitMagneticField_in_gauss": _b_factor(snap)}


def to_yt(path, **kwargs):
    """``yt.load(path)`` with the snapshot's units and box.

    ``unit_base`` holds the code units in cgs and ``bounding_box`` is the snapshot's box
    (code units; for open boundaries, the particles' extent including their 2h support), so
    that ``ds.domain_center`` is the box centre; a periodic box stays periodic.  MHD snapshots
    get ``("gas", "magnetic_field_x")`` ... ``"magnetic_field_magnitude"`` in gauss.  Further
    keyword arguments go to ``yt.load``; the two above may be overridden.
    """
    yt = _import("yt")
    path, snap = _open(path)
    kwargs.setdefault("unit_base", yt_unit_base(path))
    kwargs.setdefault("bounding_box", _bounds(snap).tolist())
    ds = yt.load(str(path), **kwargs)
    if snap.box is not None and all(snap.box.periodic):
        ds.force_periodicity()            # yt turns periodicity off when given a bounding box
    if "Bxyz" in snap:
        _add_yt_magnetic_fields(ds)
    return ds


def _add_yt_magnetic_fields(ds) -> None:
    """``(ptype, "magnetic_field_x|y|z|magnitude")`` in gauss for PartType0 and gas: yt's SPH
    frontends know no unit for the on-disk ``MagneticField`` (it reads as dimensionless)."""
    def component(k):
        def field(field, data):
            return data.ds.arr(data["PartType0", "MagneticField"].d[:, k], "code_magnetic")
        return field

    def magnitude(field, data):
        b = data["PartType0", "MagneticField"].d
        return data.ds.arr(np.sqrt((b * b).sum(axis=1)), "code_magnetic")

    for ptype in ("PartType0", "gas"):
        for k, axis in enumerate("xyz"):
            ds.add_field((ptype, f"magnetic_field_{axis}"), function=component(k),
                         sampling_type="particle", units="G", force_override=True)
        ds.add_field((ptype, "magnetic_field_magnitude"), function=magnitude,
                     sampling_type="particle", units="G", force_override=True)


# ------------------------------------------------------------------------------- pynbody


def to_pynbody(path, **kwargs):
    """``pynbody.load(path)`` with ``smooth`` = h, ``B`` in gauss and the snapshot's time.

    pynbody's cubic spline reaches to 2 x ``smooth`` (``pynbody.sph.kernels``), so ``smooth`` is
    set to the SPH h (``/particles/h``) instead of the file's ``SmoothingLength`` = 2h.
    ``gas['B']`` is the ``MagneticField`` dataset in gauss (MHD runs only).  The time is the
    snapshot's (equal to ``/Header/Time_GYR``, which files written before it lack).
    Keyword arguments go to ``pynbody.load``.
    """
    pynbody = _import("pynbody")
    path, snap = _open(path)
    sim = pynbody.load(str(path), **kwargs)
    gas = sim.gas
    length = pynbody.units.Unit(f"{snap.units.udist!r} cm")
    gas["smooth"] = pynbody.array.SimArray(np.asarray(snap["h"], dtype=np.float64), length)
    if "Bxyz" in snap:
        gas["B"] = pynbody.array.SimArray(np.asarray(snap["Bxyz"], dtype=np.float64)
                                          * _b_factor(snap), "g**1/2 cm**-1/2 s**-1")
    sim.properties["time"] = pynbody.units.Unit(
        f"{snap.time * snap.units.utime / GYR_S!r} Gyr")
    return sim


# --------------------------------------------------------------------------------- plonk


def to_plonk(path, **kwargs):
    """``plonk.load_snap(path)`` with the stored mass, density, pressure, sound speed and
    temperature.

    plonk takes ``mass`` from ``massoftype`` (zero when the particle masses differ) and derives
    ``density`` from h, ``pressure`` and ``sound_speed`` from Phantom's ``ieos`` 1-3 only (the
    barotropic EOS, ieos 8, gives ``KeyError: 'adiabatic_index'``); here each comes from its
    ``/particles`` dataset (``m``, ``rho``, ``pressure``, ``cs``, ``temperature``) with its code
    unit.  Keyword arguments go to ``plonk.load_snap``.
    """
    plonk = _import("plonk")
    path, snap = _open(path)
    psnap = plonk.load_snap(str(path), **kwargs)
    cu = psnap.code_units
    dims = {"m": cu["mass"], "rho": cu["mass"] / cu["length"] ** 3,
            "pressure": cu["mass"] / cu["length"] / cu["time"] ** 2,
            "cs": cu["length"] / cu["time"], "temperature": cu["temperature"]}
    targets = {"m": "mass", "rho": "density", "pressure": "pressure", "cs": "sound_speed",
               "temperature": "temperature"}
    for name, target in targets.items():
        if name not in snap:
            continue
        unit = dims[name]

        def stored(_psnap, _name=name, _unit=unit):
            return np.asarray(snap[_name], dtype=np.float64) * _unit

        stored.__name__ = target
        psnap.add_array()(stored)                     # replaces plonk's derived array
        if target in psnap.loaded_arrays():
            del psnap[target]
        psnap._array_code_units[name] = unit          # the raw dataset too, e.g. psnap['cs']
    return psnap


# ------------------------------------------------------------------------------ sarracen


_SARRACEN_KERNELS = {"cubic": "CubicSplineKernel", "quintic": "QuinticSplineKernel"}


def _columns(arrays: dict) -> dict:
    """Phantom column names: vectors ``<p>xyz`` become ``<p>x``, ``<p>y``, ``<p>z``."""
    out = {}
    for name, values in arrays.items():
        a = np.asarray(values)
        if a.ndim == 2 and a.shape[1] == 3:
            stem = name[:-3] if name.endswith("xyz") else name
            for k, axis in enumerate("xyz"):
                out[f"{stem}{axis}"] = a[:, k]
        elif a.ndim == 1:
            out[name] = a
    return out


def to_sarracen(path):
    """The snapshot as ``sarracen.read_phantom`` would give a Phantom dump: a
    ``SarracenDataFrame`` of the gas, and ``[gas, sinks]`` when the snapshot has sinks.

    Values are in code units, with the Phantom column names (``x``, ``y``, ``z``, ``h``, ``vx``
    ..., ``Bx``, ``rho``, ``m``).  ``params`` holds the scalar ``/header`` entries (``udist``,
    ``umass``, ``utime``, ``umagfd``, ``hfact``, ``time`` ...) and ``mass`` =
    ``massoftype`` for equal-mass gas; when the masses differ the frame has an ``m`` column,
    which sarracen then uses.  The kernel is the run's (cubic or quintic); ``sdf.units`` gives
    each column's cgs factor.
    """
    sarracen = _import("sarracen")
    path, snap = _open(path)
    kernel_name = str(snap.header.get("kernel", "cubic"))
    if kernel_name not in _SARRACEN_KERNELS:
        raise ValueError(f"{path}: kernel {kernel_name!r} has no sarracen counterpart "
                         f"(sarracen has {sorted(_SARRACEN_KERNELS)}); render it with "
                         "starsph.render.maps instead")
    kernel = getattr(importlib.import_module("sarracen.kernels"),
                     _SARRACEN_KERNELS[kernel_name])()

    params = {k: v for k, v in snap.header.items() if np.ndim(v) == 0}
    params["time"] = float(snap.time)
    params["file_identifier"] = str(snap.header.get("fileident", ""))
    m = np.asarray(snap["m"], dtype=np.float64)
    gas_arrays = {name: snap[name] for name in snap.keys()}
    if m.size and np.all(m == m[0]):
        params["mass"] = float(m[0])
        gas_arrays.pop("m")
    gas = sarracen.SarracenDataFrame(_columns(gas_arrays), params=dict(params))
    gas.kernel = kernel
    gas.units = _sarracen_units(gas.columns, snap)
    if not snap.sinks:
        return gas
    sink_params = {k: v for k, v in params.items() if k != "mass"}
    sinks = sarracen.SarracenDataFrame(_columns(snap.sinks), params=sink_params)
    sinks.kernel = kernel
    sinks.units = _sarracen_units(sinks.columns, snap, sink=True)
    return [gas, sinks]


def _sarracen_units(columns, snap, sink: bool = False):
    """A pandas Series of code-to-cgs factors per column (1 for kelvin, NaN where unknown)."""
    import pandas as pd

    from ..fields import FIELD_BY_NAME, SINK_FIELD_BY_NAME

    registry = SINK_FIELD_BY_NAME if sink else FIELD_BY_NAME
    factors = []
    for column in columns:
        if column in ("x", "y", "z"):
            name = "xyz"
        elif column[-1:] in ("x", "y", "z") and column[:-1] + "xyz" in registry:
            name = column[:-1] + "xyz"                   # vx -> vxyz, spinx -> spinxyz
        elif column[-1:] in ("x", "y", "z") and column[:-1] in registry:
            name = column[:-1]                           # Bevolx -> Bevol
        else:
            name = column
        field = registry.get(name)
        if field is None:
            factors.append(np.nan)
        elif field.dims[0] == "K":
            factors.append(1.0)
        else:
            factors.append(float(snap.units.cgs_factor(tuple(field.dims))))
    return pd.Series(factors, index=list(columns), dtype=np.float64)
