"""Snapshot (the dual-view layout and restart dumps of docs/design.md) and .ev file I/O."""
from __future__ import annotations

import astropy.units as u
import h5py
import numpy as np
import pytest

from starsph.fields import FEATURES, PARTICLE_FIELDS
from starsph.io import evfile, writer
from starsph.io.evfile import EvFile, read_ev
from starsph.io.snapshot import (
    SnapshotError,
    describe,
    find_snapshots,
    latest_valid_snapshot,
    load_snapshot,
    read_sinks,
    read_snapshot,
    snapshot_path,
    write_snapshot,
)
from starsph.particles import ParticleSet
from starsph.state import Box, SimState
from starsph.units import CodeUnits

N = 64
NSINKS = 3


def random_particles(n: int, rng: np.random.Generator) -> ParticleSet:
    """Every registry field filled with random values of its in-memory dtype."""
    p = ParticleSet(n, FEATURES)
    for field in PARTICLE_FIELDS:
        shape = getattr(p, field.name).shape
        if np.dtype(field.dtype).kind in "iu":
            values = rng.integers(0, 100, size=shape).astype(field.dtype)
        else:
            values = rng.normal(size=shape).astype(field.dtype)
        setattr(p, field.name, values)
    p.iorig[:] = rng.permutation(n)
    p.itype[:] = 1
    p.m[:] = 0.01                      # equal-mass SPH: massoftype[0] is the particle mass
    p.h[:] = rng.uniform(0.05, 0.2, size=n)
    p.rho[:] = rng.uniform(0.5, 2.0, size=n)
    return p


def random_sinks(m: int, rng: np.random.Generator) -> dict:
    return {"xyz": rng.normal(size=(3, m)), "vxyz": rng.normal(size=(3, m)),
            "m": rng.uniform(0.1, 1.0, size=m), "h": np.full(m, 0.01),
            "spinxyz": rng.normal(size=(3, m)), "id": np.arange(100, 100 + m, dtype=np.int64)}


@pytest.fixture
def state() -> SimState:
    rng = np.random.default_rng(20240601)
    return SimState(
        particles=random_particles(N, rng),
        units=CodeUnits.from_quantities("0.1 pc", "1 Msun"),
        time=0.1 + 1e-17 * np.pi,                 # not a round number: exactness matters
        step=1234,
        dt_next=3.0e-4 / 7.0,
        box=Box(lo=[-0.5, -0.5, -1.0], hi=[0.5, 0.5, 1.0], periodic=(True, True, False)),
        config_yaml="run:\n  name: test\n  tmax: 1.0 # Myr\n",
        header={"hfact": 1.2, "gamma": 5.0 / 3.0, "ieos": 8, "polyk": 0.35, "kernel": "cubic",
                "mhd": False, "rhocrit0cgs": 1e-14, "bins": np.arange(4, dtype=np.int8),
                "rng_state": {"bit_generator": "PCG64", "state": {"state": 2**100 + 7}},
                "levels": (1, 2), "missing": None},
    )


def write(tmp_path, state, index=0, sinks=None):
    return write_snapshot(snapshot_path(tmp_path, "run", index), state, sinks=sinks)


# ------------------------------------------------------------------------------ round trip


def test_every_registry_field_round_trips(tmp_path, state):
    path = write(tmp_path, state)
    back = read_snapshot(path)
    assert back.particles.n == N
    for field in PARTICLE_FIELDS:
        original = getattr(state.particles, field.name)
        restored = getattr(back.particles, field.name)
        assert restored.dtype == np.dtype(field.dtype), field.name
        assert restored.shape == original.shape, field.name
        assert restored.flags.c_contiguous, field.name
        expected = original.astype(field.stored_dtype).astype(field.dtype)
        assert restored.tobytes() == expected.tobytes(), field.name
        if field.restart:
            assert field.stored_dtype == field.dtype, field.name
            assert restored.tobytes() == original.tobytes(), f"{field.name} not bitwise"


def test_state_round_trips_exactly(tmp_path, state):
    back = read_snapshot(write(tmp_path, state))
    assert back.time == state.time and isinstance(back.time, float)
    assert back.step == state.step and back.dt_next == state.dt_next
    assert back.units == state.units
    assert back.config_yaml == state.config_yaml
    assert np.array_equal(back.box.lo, state.box.lo) and np.array_equal(back.box.hi, state.box.hi)
    assert back.box.periodic == (True, True, False)
    header = dict(back.header)
    assert np.array_equal(header.pop("bins"), state.header["bins"])
    expected = {k: v for k, v in state.header.items() if k != "bins"}
    assert header == expected
    assert type(header["ieos"]) is int and type(header["mhd"]) is bool
    assert type(header["levels"]) is tuple


def test_open_boundaries_and_no_sinks(tmp_path, state):
    state.box = None
    path = write(tmp_path, state)
    assert read_snapshot(path).box is None
    assert read_sinks(path) == {}
    with h5py.File(path) as f:
        assert "xmin" not in f["header"] and "sinks" not in f and "PartType5" not in f
        assert f["header/nptmass"][()] == 0
        assert f["Header"].attrs["BoxSize"] == 0.0


# ------------------------------------------------------------------------------ layout


def test_particle_datasets_layout_and_unit_attributes(tmp_path, state):
    path = write(tmp_path, state)
    with h5py.File(path) as f:
        for field in PARTICLE_FIELDS:
            ds = f[f"particles/{field.name}"]
            assert ds.dtype == np.dtype(field.stored_dtype), field.name
            assert ds.shape == ((N,) if field.ncomp == 1 else (N, field.ncomp)), field.name
            assert ds.attrs["cgs_conversion_factor"] == pytest.approx(
                state.units.cgs_factor(field.dims), rel=1e-15)
            assert (ds.attrs["U_L exponent"], ds.attrs["U_M exponent"],
                    ds.attrs["U_t exponent"]) == cgs_exponents(field.dims), field.name
            assert isinstance(ds.attrs["units"], bytes)
            assert ds.attrs["units"].decode() == field.unit
            assert ds.attrs["Description"].decode() == field.description
            assert isinstance(ds.attrs["checksum_sha256"], bytes)
        assert f["particles/xyz"][:, 2].tolist() == state.particles.xyz[2].tolist()


def test_phantom_header(tmp_path, state):
    path = write(tmp_path, state, sinks=random_sinks(NSINKS, np.random.default_rng(1)))
    with h5py.File(path) as f:
        h = f["header"]
        assert h["fileident"][()].startswith(b"FT:starsph ")
        assert h["nparttot"][()] == N and h["ntypes"][()] == 8 and h["nblocks"][()] == 1
        assert h["npartoftype"][()].tolist() == [N, 0, 0, 0, 0, 0, 0, 0]
        assert h["massoftype"][()].tolist() == [0.01] + [0.0] * 7
        assert h["nptmass"][()] == NSINKS
        assert [h[k][()] for k in ("ndustsmall", "ndustlarge", "idust", "idustbound")] \
            == [0, 0, 7, 8]
        assert h["time"][()] == state.time
        assert h["hfact"][()] == 1.2 and h["ieos"][()] == 8 and h["ieos"].dtype == np.int32
        assert h["gamma"][()] == state.header["gamma"] and h["polyk"][()] == 0.35
        assert h["RK2"][()] == pytest.approx(1.5 * 0.35)
        assert h["kernel"][()] == b"cubic"
        assert h["udist"][()] == state.units.udist and h["umass"][()] == state.units.umass
        assert h["utime"][()] == state.units.utime and h["umagfd"][()] == state.units.umagfd
        assert (h["xmin"][()], h["zmax"][()]) == (-0.5, 1.0)
        assert (h["periodicx"][()], h["periodicz"][()]) == (1, 0)
        assert f.attrs["starsph_layout_version"] == 1
        for key in ("starsph_version", "git_commit", "created_utc", "config_yaml"):
            assert isinstance(f.attrs[key], bytes), key
        assert f.attrs["config_yaml"].decode() == state.config_yaml


def cgs_exponents(dims):
    """Exponents of cm, g, s; a gauss is g^1/2 cm^-1/2 s^-1; kelvin has none of them."""
    if dims[0] == "K":
        return (0, 0, 0)
    if dims[0] == "B":
        a, b, c = dims[1:] or (0, 0, 0)
        return (a - 0.5, b + 0.5, c - 1)
    return tuple(dims)


def test_magnetic_fields_convert_to_gauss(tmp_path, state):
    """B is stored in code units with umagfd = sqrt(4 pi umass/udist)/utime gauss."""
    snap = load_snapshot(write(tmp_path, state))
    units = state.units
    umagfd = np.sqrt(4 * np.pi * units.umass / units.udist) / units.utime
    B = snap.quantity("Bxyz")
    assert B.unit == u.G
    assert np.allclose(B.value, state.particles.Bxyz.T.astype(np.float32) * umagfd, rtol=1e-6)
    Bevol = snap.quantity("Bevol")
    assert Bevol.unit.is_equivalent(u.G * u.cm**3 / u.g)
    assert np.allclose(Bevol.to_value(u.G * u.cm**3 / u.g),
                       state.particles.Bevol.T * umagfd * units.udist**3 / units.umass, rtol=1e-14)


def test_hydro_snapshot_has_no_magnetic_datasets(tmp_path, state):
    p = state.particles
    hydro = ParticleSet(p.n)
    for field in hydro.fields:
        setattr(hydro, field.name, getattr(p, field.name))
    state.particles = hydro
    path = write(tmp_path, state)
    with h5py.File(path) as f:
        assert "Bevol" not in f["particles"] and "MagneticField" not in f["PartType0"]
    back = read_snapshot(path)
    assert back.particles.features == frozenset() and not hasattr(back.particles, "Bevol")
    assert read_snapshot(write(tmp_path, SimState(particles=p), index=1)).particles.features \
        == set(FEATURES)


def test_unequal_masses_give_zero_massoftype(tmp_path, state):
    state.particles.m[0] *= 2
    with h5py.File(write(tmp_path, state)) as f:
        assert f["header/massoftype"][0] == 0.0


def test_gadget_view_hard_links(tmp_path, state):
    path = write(tmp_path, state, sinks=random_sinks(NSINKS, np.random.default_rng(2)))
    with h5py.File(path) as f:
        linked = [fd for fd in PARTICLE_FIELDS if fd.gadget]
        assert {fd.gadget for fd in linked} >= {"Coordinates", "Velocities", "ParticleIDs",
                                                "Masses", "Density", "InternalEnergy"}
        for field in linked:
            phantom, gadget = f[f"particles/{field.name}"], f[f"PartType0/{field.gadget}"]
            assert gadget.id == phantom.id, field.name
            assert h5py.h5o.get_info(gadget.id).addr == h5py.h5o.get_info(phantom.id).addr
            assert h5py.h5o.get_info(phantom.id).rc == 2          # two hard links, one object
        assert np.array_equal(f["PartType0/Coordinates"][()], f["particles/xyz"][()])
        assert np.array_equal(f["PartType0/SmoothingLength"][()], 2.0 * state.particles.h)
        assert f["PartType0/SmoothingLength"].id != f["particles/h"].id
        for gadget, name in (("Coordinates", "xyz"), ("Velocities", "vxyz"), ("Masses", "m"),
                             ("ParticleIDs", "id"), ("SinkRadius", "h")):
            assert f[f"PartType5/{gadget}"].id == f[f"sinks/{name}"].id


def test_gadget_header_and_units_attributes(tmp_path, state):
    path = write(tmp_path, state, sinks=random_sinks(NSINKS, np.random.default_rng(3)))
    with h5py.File(path) as f:
        a = f["Header"].attrs
        assert isinstance(a["Code"], np.bytes_) and a["Code"] == b"starsph"
        assert a["NumPart_Total"].dtype == np.uint32
        assert a["NumPart_Total"].tolist() == [N, 0, 0, 0, 0, NSINKS]
        assert a["NumPart_ThisFile"].tolist() == [N, 0, 0, 0, 0, NSINKS]
        assert a["NumPart_Total_HighWord"].tolist() == [0] * 6
        assert a["MassTable"].tolist() == [0.0] * 6
        assert a["Time"] == state.time and a["Redshift"] == 0.0
        assert a["BoxSize"].tolist() == [1.0, 1.0, 2.0]      # not cubic: one length per axis
        assert (a["NumFilesPerSnapshot"], a["Dimension"], a["Flag_Entropy_ICs"]) == (1, 3, 0)
        for cosmological in ("OmegaLambda", "Omega0", "HubbleParam"):
            assert cosmological not in a
        units = f["Units"].attrs
        assert units["UnitLength_in_cm"] == state.units.udist
        assert units["UnitMass_in_g"] == state.units.umass
        assert units["UnitTime_in_s"] == state.units.utime
        assert units["UnitVelocity_in_cm_per_s"] == pytest.approx(state.units.uvel)


def test_sinks_round_trip(tmp_path, state):
    sinks = random_sinks(NSINKS, np.random.default_rng(4))
    sinks["maccreted"] = np.array([0.1, 0.2, 0.3])        # a further Phantom column
    path = write(tmp_path, state, sinks=sinks)
    back = read_sinks(path)
    assert set(back) == set(sinks)
    for key, value in sinks.items():
        assert back[key].shape == value.shape and back[key].tobytes() == value.tobytes(), key
    with h5py.File(path) as f:
        assert f["sinks/xyz"].shape == (NSINKS, 3)
        assert f["sinks/m"].attrs["units"] == b"g"


# ------------------------------------------------------------------------------ load_snapshot


def test_load_snapshot_arrays_and_quantities(tmp_path, state):
    path = write(tmp_path, state, sinks=random_sinks(NSINKS, np.random.default_rng(5)))
    snap = load_snapshot(path)
    assert snap.n == N and snap.time == state.time and snap.units == state.units
    assert snap.config_yaml == state.config_yaml and snap.header["hfact"] == 1.2
    assert snap.box.periodic == (True, True, False)
    assert snap.keys() == [f.name for f in PARTICLE_FIELDS] and "rho" in snap
    assert np.array_equal(snap["rho"], state.particles.rho)
    assert snap["xyz"].shape == (N, 3) and np.array_equal(snap["xyz"], state.particles.xyz.T)
    rho = snap.quantity("rho")
    assert rho.unit.is_equivalent(u.g / u.cm**3) and rho.unit == u.g / u.cm**3
    assert np.allclose(rho.value, state.particles.rho * state.units.udens, rtol=1e-14)
    xyz = snap.quantity("xyz")
    assert xyz.unit == u.cm and xyz.shape == (N, 3)
    assert np.allclose(xyz.to_value(u.pc), 0.1 * state.particles.xyz.T, rtol=1e-12)
    assert snap.quantity("u").unit == u.erg / u.g
    assert snap.quantity("alpha").unit == u.dimensionless_unscaled
    assert snap.sinks["xyz"].shape == (NSINKS, 3) and snap.sinks["id"].tolist() == [100, 101, 102]
    with pytest.raises(KeyError, match="nope"):
        snap["nope"]


def test_describe(tmp_path, state):
    text = describe(write(tmp_path, state, sinks=random_sinks(NSINKS, np.random.default_rng(6))))
    for word in ("time", "yr", f"particles  {N}", f"sinks {NSINKS}", "udist", "mass", "momentum",
                 "ang. mom.", "kinetic", "thermal", "density", "g / cm3", "h  "):
        assert word in text, word


# ------------------------------------------------------------------------------ robustness


def test_failed_write_leaves_nothing(tmp_path, state, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("disk full (simulated)")

    monkeypatch.setattr(writer, "_write_gadget_view", broken)
    with pytest.raises(RuntimeError, match="simulated"):
        write(tmp_path, state)
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_previous_file(tmp_path, state, monkeypatch):
    path = write(tmp_path, state)
    before = path.read_bytes()
    monkeypatch.setattr(writer, "_write_state_group",
                        lambda *a, **k: (_ for _ in ()).throw(OSError("simulated")))
    state.step += 1
    with pytest.raises(OSError, match="simulated"):
        write(tmp_path, state)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


def test_header_collision_is_refused(tmp_path, state):
    state.header["time"] = 1.0
    with pytest.raises(ValueError, match="time"):
        write(tmp_path, state)
    assert list(tmp_path.iterdir()) == []


def test_truncated_file_is_reported_and_skipped(tmp_path, state):
    good = write(tmp_path, state, index=0)
    bad = write(tmp_path, state, index=1)
    data = bad.read_bytes()
    bad.write_bytes(data[: len(data) // 2])
    (tmp_path / f".{snapshot_path(tmp_path, 'run', 2).name}.123.tmp").write_bytes(b"partial")
    with pytest.raises(SnapshotError, match=bad.name):
        read_snapshot(bad)
    with pytest.raises(SnapshotError, match=bad.name):
        load_snapshot(bad)
    assert latest_valid_snapshot(tmp_path, "run") == good
    assert latest_valid_snapshot(tmp_path) == good


def test_checksum_detects_corruption(tmp_path, state):
    path = write(tmp_path, state)
    with h5py.File(path) as f:
        offset = f["particles/vxyz"].id.get_offset()
    raw = bytearray(path.read_bytes())
    raw[offset + 5] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.raises(SnapshotError, match=r"checksum mismatch in /particles/vxyz"):
        read_snapshot(path)
    assert latest_valid_snapshot(tmp_path, "run") is None


def test_missing_and_foreign_files(tmp_path):
    with pytest.raises(SnapshotError, match="no such snapshot file"):
        read_snapshot(tmp_path / "absent_00000.h5")
    text = tmp_path / "notes_00000.h5"
    text.write_text("not hdf5 at all\n")
    with pytest.raises(SnapshotError, match="not an HDF5 file"):
        read_snapshot(text)
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(SnapshotError, match="not a starsph snapshot"):
        read_snapshot(tmp_path / "other.h5")
    assert issubclass(SnapshotError, ValueError)


def test_wrong_layout_version(tmp_path, state):
    path = write(tmp_path, state)
    with h5py.File(path, "r+") as f:
        f.attrs["starsph_layout_version"] = np.int32(99)
    with pytest.raises(SnapshotError, match="layout version 99"):
        read_snapshot(path)


def test_missing_restart_field_is_an_error(tmp_path, state):
    path = write(tmp_path, state)
    with h5py.File(path, "r+") as f:
        del f["particles/u"], f["PartType0/InternalEnergy"]
    with pytest.raises(SnapshotError, match=r"/particles/u.*restart"):
        read_snapshot(path)


def test_missing_optional_fields_default_to_zero(tmp_path, state):
    """An older file without the diagnostics (and without newer state keys) still loads."""
    path = write(tmp_path, state)
    optional = [f for f in PARTICLE_FIELDS if not f.restart]
    assert optional
    with h5py.File(path, "r+") as f:
        for field in optional:
            del f[f"particles/{field.name}"]
            if field.gadget:
                del f[f"PartType0/{field.gadget}"]
        del f["starsph_state/dt_next"], f["starsph_state/extra"]
    back = read_snapshot(path)
    for field in optional:
        if field.feature and not any(f.restart for f in PARTICLE_FIELDS if f.feature == field.feature):
            assert field.feature not in back.particles.features     # nothing left to detect it by
            continue
        assert not np.any(getattr(back.particles, field.name)), field.name
        assert getattr(back.particles, field.name).shape == \
            getattr(state.particles, field.name).shape
    assert back.dt_next == 0.0
    assert back.particles.xyz.tobytes() == state.particles.xyz.tobytes()


def test_find_snapshots_sorted_by_number(tmp_path, state):
    for index in (10, 2, 1, 100000):
        write(tmp_path, state, index=index)
    (tmp_path / "run_00003.h5.tmp").write_bytes(b"")
    (tmp_path / "other_00004.h5").write_bytes(b"")
    assert [p.name for p in find_snapshots(tmp_path, "run")] == [
        "run_00001.h5", "run_00002.h5", "run_00010.h5", "run_100000.h5"]
    assert snapshot_path(tmp_path, "run", 7) == tmp_path / "run_00007.h5"
    assert latest_valid_snapshot(tmp_path, "run").name == "run_100000.h5"
    assert latest_valid_snapshot(tmp_path / "nothing_here") is None


def test_hidden_temporary_name(tmp_path, state, monkeypatch):
    seen = []
    from starsph.io import atomic
    real_replace = atomic.os.replace

    def spy(src, dst):
        seen.append((str(src), str(dst)))
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "replace", spy)
    path = write(tmp_path, state)
    (src, dst), = seen
    assert dst == str(path)
    name = src.rsplit("/", 1)[-1]
    assert name.startswith(".") and name.endswith(".tmp") and src.startswith(str(tmp_path))


# ------------------------------------------------------------------------------ .ev files

COLUMNS = ["time", "ekin", "etherm", "rho max", "accretedmas"]


def sarracen_labels(header_line: str) -> list[str]:
    """sarracen.read_phantom_ev's label parsing (exactly three spaces between ] and [)."""
    line = header_line.strip()[3:-1]
    return [x[2:].strip() for x in line.split("]   [")]


def test_ev_header_is_phantom_format(tmp_path):
    path = tmp_path / "run01.ev"
    EvFile(path, COLUMNS).close()
    header = path.read_text().splitlines()[0]
    assert header.startswith("# [01        time]   [02        ekin]   [03      etherm]")
    assert "[04     rho max]   [05 accretedmas]" in header
    assert sarracen_labels(header) == COLUMNS
    assert evfile.format_header(["time"]) == "# [01        time]  \n"
    with pytest.raises(ValueError):
        EvFile(tmp_path / "bad.ev", ["a_label_too_long"])


def test_ev_round_trip_and_reopen(tmp_path):
    path = tmp_path / "run01.ev"
    rows = [{c: (i + 1) * 10.0 ** k + 1 / 3 for k, c in enumerate(COLUMNS)} for i in range(3)]
    with EvFile(path, COLUMNS) as ev:
        ev.append(rows[0])
        ev.append(rows[1])
        with pytest.raises(KeyError):
            ev.append({"time": 1.0})
    with EvFile(path, COLUMNS) as ev:                # same columns: appends
        ev.append(rows[2])
    lines = path.read_text().splitlines()
    assert len(lines) == 4 and sum(ln.startswith("#") for ln in lines) == 1
    assert lines[1] == "".join(f"{rows[0][c]:18.10E} " for c in COLUMNS)
    table = read_ev(path)
    assert list(table) == COLUMNS
    for c in COLUMNS:
        assert np.allclose(table[c], [r[c] for r in rows], rtol=1e-10, atol=0)
    with pytest.raises(ValueError, match="columns"):
        EvFile(path, ["time", "etot"])


def test_ev_truncate_after_and_partial_row(tmp_path):
    path = tmp_path / "run01.ev"
    ev = EvFile(path, ["time", "etot"])
    for t in (0.0, 0.1, 0.2, 0.3, 0.4):
        ev.append({"time": t, "etot": -t})
    assert ev.truncate_after(0.2) == 2
    ev.append({"time": 0.25, "etot": 1.0})              # the restarted run carries on
    ev.close()
    assert read_ev(path)["time"].tolist() == [0.0, 0.1, 0.2, 0.25]
    with open(path, "a") as f:
        f.write("  3.0000000000E-01  -3.00")         # a crash in the middle of a row
    assert read_ev(path)["time"].tolist() == [0.0, 0.1, 0.2, 0.25]
    with EvFile(path, ["time", "etot"]) as ev:
        ev.append({"time": 0.3, "etot": 2.0})
    assert read_ev(path)["etot"].tolist() == [-0.0, -0.1, -0.2, 1.0, 2.0]


def test_ev_empty_file_reads_as_empty_columns(tmp_path):
    path = tmp_path / "run01.ev"
    EvFile(path, ["time", "ekin"]).close()
    table = read_ev(path)
    assert list(table) == ["time", "ekin"] and table["time"].shape == (0,)


def test_ev_truncate_keeps_the_row_of_the_restart_time_rounded_up(tmp_path):
    """A row written at t = 0.0060363786682999 reads back as 6.0363786683E-03 (11 digits,
    rounded up): a restart from the snapshot at that t keeps the row and drops the next."""
    path = tmp_path / "run01.ev"
    t = 0.0060363786682999
    with EvFile(path, ["time", "etot"]) as ev:
        for time in (0.5 * t, t, t * (1 + 1e-7)):
            ev.append({"time": time, "etot": 1.0})
    assert read_ev(path)["time"][1] > t                        # as written, above t
    with EvFile(path, ["time", "etot"]) as ev:
        assert ev.truncate_after(t) == 1
    assert len(read_ev(path)["time"]) == 2
