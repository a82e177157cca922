"""The sink arrays are declared once (``fields.SINK_COLUMNS``); the SinkSet, the snapshot
columns and the sink log read that declaration.  The snapshot's ``/sinks`` and ``/PartType5``
groups and the sink-log text are compared with what starsph wrote before the declaration moved
there (commit 5d257d8, layout 1, sink log v1): ``tests/data/sinks_layout1.json``."""
from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from starsph.fields import REQUIRED_SINK_KEYS, SINK_COLUMNS, SINK_FIELDS
from starsph.io.snapshot import read_sinks, write_snapshot
from starsph.particles import ParticleSet
from starsph.sinks import SinkLog, SinkSet, read_sink_log
from starsph.state import SimState
from starsph.units import CodeUnits

GOLDEN = Path(__file__).parent / "data" / "sinks_layout1.json"


def example_sinks() -> SinkSet:
    """Three sinks with distinct, exactly representable values in every array."""
    k = np.arange(3, dtype=np.float64)
    s = SinkSet.from_arrays(np.stack([k + 0.5, -k, 2.0 * k]), np.stack([0.25 * k, k, -k - 1.0]),
                            1.0 + k, 0.125, h_soft=0.0625, spin=np.stack([k, 2 * k, 3 * k]) / 8,
                            macc=2.0 + k, t_form=0.75, ids=[4, 7, 9])
    s.mdot[:] = 0.5 * k
    s.dm_window[:] = 0.25 + k
    s.t_window[:] = 1.5
    return s


def _jsonable(value):
    if isinstance(value, (bytes, np.bytes_)):
        return bytes(value).decode()
    return np.asarray(value).tolist()


def manifest(path) -> dict:
    """{group/name: {dtype, shape, attrs}} of the ``/sinks`` and ``/PartType5`` groups (the
    checksum attribute stands for the data)."""
    out = {}
    with h5py.File(path, "r") as f:
        for group in ("sinks", "PartType5"):
            for name, ds in f[group].items():
                out[f"{group}/{name}"] = {
                    "dtype": ds.dtype.str, "shape": list(ds.shape),
                    "attrs": {k: _jsonable(v) for k, v in sorted(ds.attrs.items())}}
    return out


def write_example(tmp_path):
    """The snapshot and the sink log (two output times) of :func:`example_sinks`."""
    sinks = example_sinks()
    state = SimState(particles=ParticleSet(4), units=CodeUnits(udist=3.0e18, umass=2.0e33))
    state.sinks = sinks
    path = write_snapshot(tmp_path / "snap.h5", state)
    log = SinkLog(tmp_path / "sinks.txt", fsync=False)
    log.append(0.5, sinks)
    log.append(1.0 / 3.0, sinks)
    return path, log.path


def test_sink_columns_and_log_are_those_of_layout_1(tmp_path):
    path, log_path = write_example(tmp_path)
    golden = json.loads(GOLDEN.read_text())
    assert manifest(path) == golden["snapshot"]
    assert log_path.read_text() == golden["sink_log"]


def test_one_declaration_drives_sinkset_snapshot_and_log(tmp_path):
    sinks = example_sinks()
    attrs = [c.attr for c in SINK_COLUMNS]
    assert sorted(vars(sinks)) == sorted(attrs + ["next_id"])
    for c in SINK_COLUMNS:
        a = getattr(sinks, c.attr)
        assert a.dtype == c.field.dtype and a.shape == ((3,) if c.field.ncomp == 1 else (3, 3))
    d = sinks.to_snapshot_dict()
    assert list(d) == [c.field.name for c in SINK_COLUMNS]
    path, log_path = write_example(tmp_path)
    with h5py.File(path, "r") as f:
        assert sorted(f["sinks"]) == sorted(d)
        with_units = sorted(name for name in f["sinks"] if "units" in f["sinks"][name].attrs)
        assert with_units == sorted(fd.name for fd in SINK_FIELDS)
        assert sorted(f["PartType5"]) == sorted(fd.gadget for fd in SINK_FIELDS if fd.gadget)
    back = SinkSet.from_snapshot_dict(read_sinks(path))
    for c in SINK_COLUMNS:
        assert np.array_equal(getattr(back, c.attr), getattr(sinks, c.attr)), c.attr
    logged = read_sink_log(log_path, sink_id=7)
    assert logged["id"].dtype == np.int64 and list(logged["id"]) == [7, 7]
    assert np.array_equal(logged["spinz"], [3 / 8, 3 / 8])
    assert np.array_equal(logged["macc"], [3.0, 3.0])


@pytest.mark.parametrize("drop", REQUIRED_SINK_KEYS)
def test_a_sink_dict_without_a_required_column_is_refused(tmp_path, drop):
    d = example_sinks().to_snapshot_dict()
    del d[drop]
    with pytest.raises(ValueError, match=f"'{drop}'"):
        SinkSet.from_snapshot_dict(d)
    with pytest.raises(ValueError, match=f"sinks lack the keys \\['{drop}'\\]"):
        write_snapshot(tmp_path / "x.h5", SimState(particles=ParticleSet(2)), sinks=d)
