"""Bitwise restarts, tested as REBOUND tests its Simulationarchive (one run against a stopped
and restarted one: rebound/tests/test_simulationarchive.py in hannorein/rebound).

A run stopped at an output time and continued from its snapshot must end with exactly the
same restart fields, time and step as the run that never stopped, and the same ``.ev`` time
series without duplicated rows.  The density and force loops are gather-only (every particle
writes only its own outputs), so this holds with any number of Numba threads.
"""
import shutil

import numba
import numpy as np
import pytest

from starsph import driver
from starsph.config import ConfigError, config_from_text, dump_commented_yaml
from starsph.fields import PARTICLE_FIELDS
from starsph.io.evfile import read_ev
from starsph.io.snapshot import find_snapshots, latest_valid_snapshot, read_snapshot

RESTART_FIELDS = [f.name for f in PARTICLE_FIELDS if f.restart]


def test_restart_fields_are_the_documented_ones():
    for name in ("xyz", "vxyz", "u", "h", "alpha", "axyz", "dudt"):
        assert name in RESTART_FIELDS


def assert_bitwise_equal(path, reference):
    """Every restart field, the time, step and next timestep of two snapshots are identical."""
    a, b = read_snapshot(path), read_snapshot(reference)
    assert (a.time, a.step, a.dt_next) == (b.time, b.step, b.dt_next), (path, reference)
    assert a.particles.features == b.particles.features
    differ = []
    for name in [f.name for f in a.particles.fields if f.restart]:
        x, y = getattr(a.particles, name), getattr(b.particles, name)
        if x.dtype != y.dtype or not np.array_equal(x, y):
            diff = np.max(np.abs(x - y)) if x.shape == y.shape else "shape"
            differ.append(f"{name} (max |diff| {diff})")
    assert not differ, f"{path.name} differs from {reference}: {', '.join(differ)}"


def ev_times(path):
    return read_ev(path)["time"]


def assert_same_ev(path, reference):
    times = ev_times(path)
    assert np.all(np.diff(times) > 0), f"{path}: duplicated or unordered times"
    assert path.read_text() == reference.read_text()


def names(paths):
    return [p.name for p in paths]


# ----------------------------------------------------------------------------- Sod


@pytest.fixture(scope="module")
def sod_reference(tmp_path_factory, make_tiny_config):
    """The uninterrupted tiny Sod run on two threads: t_end 0.2, snapshots 0..4 every 0.05."""
    out = tmp_path_factory.mktemp("sod_uninterrupted")
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        result = driver.run(make_tiny_config("sod"), out)
    finally:
        numba.set_num_threads(threads)
    assert names(result.snapshots) == [f"sod_{i:05d}.h5" for i in range(5)]
    assert result.steps > 10
    return out


def test_sod_stopped_and_restarted_is_bitwise_identical(sod_reference, make_tiny_config,
                                                        tmp_path):
    cfg = make_tiny_config("sod")
    assert cfg.time.t_end == 0.2 and cfg.time.dt_output == 0.05
    cfg.time.t_end = 0.1                              # stop at the second output time
    first = driver.run(cfg, tmp_path)
    assert names(first.snapshots) == ["sod_00000.h5", "sod_00001.h5", "sod_00002.h5"]
    for path in first.snapshots:                      # identical up to the stop
        assert_bitwise_equal(path, sod_reference / path.name)
    stopped = read_snapshot(tmp_path / "sod_00002.h5")
    assert config_from_text(stopped.config_yaml).time.t_end == 0.1

    result = driver.restart(tmp_path, overrides=["time.t_end=0.2"])

    assert names(result.snapshots) == ["sod_00003.h5", "sod_00004.h5"]
    assert names(find_snapshots(tmp_path, "sod")) == [f"sod_{i:05d}.h5" for i in range(5)]
    for path in result.snapshots:
        assert_bitwise_equal(path, sod_reference / path.name)
    final = read_snapshot(tmp_path / "sod_00004.h5")
    assert final.time == read_snapshot(sod_reference / "sod_00004.h5").time
    # the override reached the run: it went on to 0.2, and the snapshot records t_end 0.2
    assert config_from_text(final.config_yaml).time.t_end == 0.2
    assert final.config_yaml == read_snapshot(sod_reference / "sod_00004.h5").config_yaml
    assert_same_ev(tmp_path / "sod01.ev", sod_reference / "sod01.ev")
    assert (tmp_path / "sod_profiles.png").is_file()


def test_restart_with_a_bad_override_changes_nothing(sod_reference, tmp_path):
    run_dir = tmp_path / "run"
    shutil.copytree(sod_reference, run_dir)
    (run_dir / "sod_00004.h5").unlink()
    before = {p.name: p.read_bytes() for p in run_dir.iterdir()}
    for bad in ("time.t_end=-1", "time.t_end=3 m", "time.tend=0.3", "time.t_end"):
        with pytest.raises(ConfigError, match="t_end|tend"):
            driver.restart(run_dir, overrides=[bad])
    assert {p.name: p.read_bytes() for p in run_dir.iterdir()} == before


@pytest.mark.parametrize("override, key", [
    ("kernel.name=quintic", "kernel.name"), ("problem.resolution=24", "problem.resolution"),
    ("eos.gamma=1.6", "eos.gamma"), ("viscosity.alpha_max=2", "viscosity.alpha_max"),
    ("name=other", "name"), ("time.individual=true", "time.individual"),
])
def test_restart_refuses_overrides_that_change_the_run(sod_reference, tmp_path, override, key):
    """A restart may change when to stop, what to write, threads and tolerances, nothing else."""
    run_dir = tmp_path / "run"
    shutil.copytree(sod_reference, run_dir)
    (run_dir / "sod_00004.h5").unlink()
    before = {p.name: p.read_bytes() for p in run_dir.iterdir()}
    with pytest.raises(ConfigError) as info:
        driver.restart(run_dir, overrides=[override, "time.t_end=0.3"])
    assert f"--restart cannot change {key}:" in str(info.value)
    assert "time.t_end" in str(info.value)            # the message lists what is allowed
    assert {p.name: p.read_bytes() for p in run_dir.iterdir()} == before


def test_restart_keys_of_a_physics_come_from_its_declaration():
    """Each physics names the keys of its section that a restart may change (its solver
    tolerances, its guards); the rest of its section stays fixed."""
    from starsph.config import default_config, resolved_yaml, restart_config, restart_keys
    assert "mhd.max_mean_hdivb" in restart_keys() and "radiation.solver.rtol" in restart_keys()
    cloud = resolved_yaml(default_config("cloud"))
    assert restart_config(cloud, overrides=["mhd.max_mean_hdivb=0.5"]).mhd.max_mean_hdivb == 0.5
    with pytest.raises(ConfigError, match="--restart cannot change mhd.cleaning.overclean"):
        restart_config(cloud, overrides=["mhd.cleaning.overclean=2"])
    rad = resolved_yaml(default_config("rad_diffusion"))
    assert restart_config(rad, overrides=["radiation.solver.rtol=1e-9"]).radiation.solver.rtol \
        == 1e-9
    with pytest.raises(ConfigError, match="--restart cannot change radiation.opacity.kappa"):
        restart_config(rad, overrides=["radiation.opacity.kappa=1 cm2/g"])


def test_restart_skips_a_truncated_newest_snapshot(sod_reference, tmp_path, caplog):
    """A crash while writing sod_00003 (after the .ev rows up to t = 0.2 were written)."""
    run_dir = tmp_path / "crashed"
    shutil.copytree(sod_reference, run_dir)
    (run_dir / "sod_00004.h5").unlink()
    newest = run_dir / "sod_00003.h5"
    data = newest.read_bytes()
    newest.write_bytes(data[: len(data) // 2])
    (run_dir / ".sod_00004.h5.12345.0badf00d.tmp").write_bytes(data[:1000])   # stray temporary
    assert ev_times(run_dir / "sod01.ev")[-1] == pytest.approx(0.2)

    assert latest_valid_snapshot(run_dir) == run_dir / "sod_00002.h5"
    assert "sod_00003.h5" in caplog.text                 # skipped with a warning naming it

    threads = numba.get_num_threads()
    try:                  # continue on one thread (the reference ran on two)
        result = driver.restart(run_dir, overrides=["numerics.threads=1"])
    finally:
        numba.set_num_threads(threads)

    assert names(result.snapshots) == ["sod_00003.h5", "sod_00004.h5"]
    for path in result.snapshots:
        assert_bitwise_equal(path, sod_reference / path.name)
    # the .ev rows after t = 0.1 from before the crash were dropped, not duplicated
    assert_same_ev(run_dir / "sod01.ev", sod_reference / "sod01.ev")


# ----------------------------------------------------------------------------- Sedov, via the CLI


def test_sedov_restart_via_cli_is_bitwise_identical(make_tiny_config, invoke_cli, tmp_path):
    cfg = make_tiny_config("sedov")
    assert cfg.time.t_end == 0.1 and cfg.time.dt_output == 0.02
    reference = tmp_path / "uninterrupted"
    full = driver.run(cfg, reference)
    assert names(full.snapshots) == [f"sedov_{i:05d}.h5" for i in range(6)]

    config = tmp_path / "sedov.yaml"
    config.write_text(dump_commented_yaml(cfg))
    run_dir = tmp_path / "stopped"
    result = invoke_cli(["run", config, "--out", run_dir, "--set", "time.t_end=0.04"])
    assert result.exit_code == 0, result.output
    assert names(find_snapshots(run_dir, "sedov")) == [f"sedov_{i:05d}.h5" for i in range(3)]

    result = invoke_cli(["run", "--restart", run_dir, "--set", "time.t_end=0.1"])
    assert result.exit_code == 0, result.output
    assert "done: 3 snapshot(s)" in result.stdout
    assert "restarting sedov from sedov_00002.h5" in (run_dir / "restart.log").read_text()

    assert names(find_snapshots(run_dir, "sedov")) == [f"sedov_{i:05d}.h5" for i in range(6)]
    for i in range(6):
        name = f"sedov_{i:05d}.h5"
        assert_bitwise_equal(run_dir / name, reference / name)
    assert read_snapshot(run_dir / "sedov_00005.h5").config_yaml == \
        read_snapshot(reference / "sedov_00005.h5").config_yaml
    assert_same_ev(run_dir / "sedov01.ev", reference / "sedov01.ev")
