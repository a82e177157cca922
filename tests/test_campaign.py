"""Campaigns (issue 11): expansion of campaign files, their errors, a real 2-rank mpirun batch,
failure isolation, kill-and-resume, SIGTERM, refusals, status and the sbatch script.

The runs are tiny Sod tubes.  One 2-rank batch (module fixture) is shared by the tests that
read its folder; kill-and-resume reruns the same campaign file, so its final snapshots must be
bitwise those of the shared batch.
"""
import csv
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from starsph.campaign.batch import sbatch_script
from starsph.campaign.runner import member_threads, prepare
from starsph.campaign.spec import CampaignError, campaign_from_text, load_campaign
from starsph.io.snapshot import find_snapshots, read_snapshot

REPO = Path(__file__).resolve().parents[1]
MPIEXEC = Path(sys.executable).parent / "mpiexec"

# tube_0p1 is the long member (20 snapshots after the initial one); tube_0p4 fails at once:
# its minimum timestep, 0.9 of t_end, is larger than any step the tube can take (a collapsed
# timestep).  Its t_end makes it the "longest" member, so the batch hands it out first.
TINY = """\
campaign: tiny
description: three short Sod tubes and one that fails
base: sod
set:
  problem.resolution: 16
  problem.width: 4
  time.dt_output: 0.02
member_name: "tube_{P}"
sweep:
  zip:
    problem.right.P: [0.1, 0.2, 0.3, 0.4]
    time.t_end: [0.4, 0.04, 0.04, 1.0]
    time.dt_min_fraction: [1.0e-9, 1.0e-9, 1.0e-9, 0.9]
"""
GOOD = ["tube_0p1", "tube_0p2", "tube_0p3"]
FAILING = "tube_0p4"
ALL = GOOD + [FAILING]


def env():
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), e.get("PYTHONPATH")]))
    e["NUMBA_NUM_THREADS"] = "1"
    return e


def campaign_cmd(*args, ranks=None):
    base = [sys.executable, "-m", "starsph.cli", "campaign", *map(str, args)]
    return [str(MPIEXEC), "-n", str(ranks), *base] if ranks else base


def status(root, name):
    return json.loads((Path(root) / name / "status.json").read_text())


def last_snapshot(root, name):
    return find_snapshots(Path(root) / name, name)[-1]


def assert_bitwise_equal(path, reference):
    """Every restart field, the time, step and next timestep of two snapshots are identical."""
    a, b = read_snapshot(path), read_snapshot(reference)
    assert (a.time, a.step, a.dt_next) == (b.time, b.step, b.dt_next), (path, reference)
    for field in [f.name for f in a.particles.fields if f.restart]:
        x, y = getattr(a.particles, field), getattr(b.particles, field)
        assert x.dtype == y.dtype and np.array_equal(x, y), f"{path}: {field} differs"


def fingerprint(folder):
    """(size, mtime_ns, sha256) of every file under ``folder``: any rewrite changes it."""
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns,
                                         hashlib.sha256(p.read_bytes()).hexdigest())
            for p in sorted(Path(folder).rglob("*")) if p.is_file()}


def wait_until_gone(pid, lock, timeout=30):
    """Wait until process ``pid`` has ended and nobody holds the flock on ``lock``."""
    import fcntl
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            with open(lock, "a") as f:
                try:
                    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    pass
                else:
                    fcntl.flock(f, fcntl.LOCK_UN)
                    return
        time.sleep(0.05)
    raise AssertionError(f"process {pid} or the holder of {lock} is still alive")


@pytest.fixture(scope="module")
def tiny_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("campaign_file") / "tiny.yaml"
    path.write_text(TINY)
    return path


@pytest.fixture(scope="module")
def batch(tmp_path_factory, tiny_file):
    """One uninterrupted 2-rank batch of the tiny campaign: (folder, CompletedProcess, seconds)."""
    out = tmp_path_factory.mktemp("batch") / "tiny"
    t0 = time.perf_counter()
    res = subprocess.run(campaign_cmd("run", tiny_file, "--out", out, ranks=2), env=env(),
                         capture_output=True, text=True, timeout=300)
    return out, res, time.perf_counter() - t0


# ----------------------------------------------------------------------------- expansion
CLOUD_SWEEP = """\
campaign: pb
base: cloud
set:
  problem.n: 2000
  time.t_end: 0.05 Myr
sweep:
  zip:
    problem.mass_to_flux: [null, 10]
    mhd.enabled: [false, true]
  problem.turbulence.seed: [1, 2]
"""


def test_product_of_axes_in_file_order_with_names_from_parameters():
    camp = campaign_from_text(CLOUD_SWEEP)
    # the zip group is one axis (named by its first key), the seeds a second: 2 x 2 members,
    # the last axis varying fastest
    assert [m.name for m in camp.members] == ["mu_inf_seed_1", "mu_inf_seed_2",
                                             "mu_10_seed_1", "mu_10_seed_2"]
    assert camp.swept_keys == ["problem.mass_to_flux", "mhd.enabled", "problem.turbulence.seed"]
    m = camp.member("mu_inf_seed_2")
    assert m.parameters == {"problem.mass_to_flux": None, "mhd.enabled": False,
                            "problem.turbulence.seed": 2}
    assert (m.config.mhd.enabled, m.config.problem.mass_to_flux) == (False, None)
    assert m.config.problem.turbulence.seed == 2 and m.config.problem.n == 2000
    assert m.config.name == "mu_inf_seed_2"                 # the run name is the member name
    mhd = camp.member("mu_10_seed_1").config
    assert mhd.mhd.enabled and mhd.problem.mass_to_flux == 10.0
    # same N and t_end: an MHD update costs more (README benchmark), so MHD members go first
    assert camp.member("mu_10_seed_1").cost > camp.member("mu_inf_seed_1").cost


def test_zip_keys_vary_together_and_a_template_names_members():
    text = CLOUD_SWEEP + 'member_name: "pb08_{mu}_s{problem.turbulence.seed}"\n'
    camp = campaign_from_text(text)
    assert [m.name for m in camp.members] == ["pb08_inf_s1", "pb08_inf_s2", "pb08_10_s1",
                                             "pb08_10_s2"]
    # zip: mu = inf always with mhd off, mu = 10 always with mhd on (no cross terms)
    assert {(m.parameters["problem.mass_to_flux"], m.parameters["mhd.enabled"])
            for m in camp.members} == {(None, False), (10, True)}


def test_values_with_units_reach_the_run_model():
    import astropy.units as u
    camp = campaign_from_text("""\
base: cloud
set: {problem.n: 2000, mhd.enabled: false, problem.mass_to_flux: null}
sweep:
  time.t_end: ["0.05 Myr", "1.5e12 s"]
labels: {time.t_end: T}
""", default_name="units")
    assert [m.name for m in camp.members] == ["T_0p05Myr", "T_1p5e12s"]
    a, b = (m.config.time.t_end for m in camp.members)
    assert u.Quantity(a) == 0.05 * u.Myr and u.Quantity(b) == 1.5e12 * u.s
    assert camp.members[0].t_end_s == pytest.approx(0.05 * 3.15576e13, rel=1e-12)
    # members are handed out longest first: N * t_end, the 0.05 Myr member first
    assert camp.members[0].cost > camp.members[1].cost


def test_a_run_yaml_base_relative_to_the_campaign_file(tmp_path, invoke_cli):
    assert invoke_cli(["new", "sod", tmp_path / "tube.yaml"]).exit_code == 0
    (tmp_path / "c.yaml").write_text("base: tube.yaml\nsweep: {problem.resolution: [16, 20]}\n")
    camp = load_campaign(tmp_path / "c.yaml")
    assert camp.name == "c" and [m.name for m in camp.members] == ["resolution_16",
                                                                   "resolution_20"]
    assert camp.members[1].config.problem.type == "sod"
    assert camp.members[1].cost > camp.members[0].cost      # more particles: longer


def test_prepare_orders_the_unfinished_members_longest_first(tmp_path, tiny_file):
    camp = load_campaign(tiny_file)
    plan = prepare(camp, tmp_path / "c")
    # longest (N * t_end) first: tube_0p4 (t_end 1), tube_0p1 (0.4), then file order
    assert plan.todo == [FAILING, *GOOD]
    assert (tmp_path / "c" / "tube_0p1" / "tube_0p1.yaml").read_text() == \
        camp.member("tube_0p1").resolved_yaml


BAD = {
    "unknown dotted key": ("base: cloud\nsweep: {problem.mas_to_flux: [3, 5]}\n",
                           ["problem.mas_to_flux", "did you mean mass_to_flux"]),
    "value the run model rejects": ("base: cloud\nsweep: {problem.mass_to_flux: [5, -1]}\n",
                                    ["problem.mass_to_flux", "positive"]),
    "unit of the wrong kind": ("base: sod\nset: {time.t_end: 0.1 pc}\n",
                               ["time.t_end", "expected a time"]),
    "empty axis": ("base: sod\nsweep: {problem.resolution: []}\n",
                   ["sweep.problem.resolution", "empty axis"]),
    "axis that is not a list": ("base: sod\nsweep: {problem.resolution: 16}\n",
                                ["sweep.problem.resolution", "list"]),
    "two members with one name": ("base: sod\nsweep: {problem.right.P: [0.1, 0.10]}\n",
                                  ["P_0p1", "member_name"]),
    "zip of unequal lengths": ("base: sod\nsweep:\n  zip: {problem.right.P: [0.1, 0.2], "
                               "problem.right.rho: [0.1]}\n",
                               ["sweep.zip", "problem.right.P: 2", "problem.right.rho: 1"]),
    "unknown base": ("base: sodd\n", ["base", "'sodd'", "did you mean sod"]),
    "unknown campaign key": ("base: sod\nsweeps: {problem.resolution: [16]}\n",
                             ["sweeps", "did you mean sweep"]),
    "key swept and set": ("base: sod\nset: {problem.resolution: 16}\n"
                          "sweep: {problem.resolution: [16, 20]}\n", ["problem.resolution",
                                                                       "swept"]),
    "key given twice": ("base: sod\nsweep:\n  problem.resolution: [16]\n"
                        "  problem.resolution: [20]\n", ["problem.resolution", "twice"]),
    "unknown template field": ("base: sod\nmember_name: 'x_{mu}'\n"
                               "sweep: {problem.resolution: [16]}\n", ["member_name", "{mu}"]),
    "run name set by hand": ("base: sod\nset: {name: x}\n", ["set.name", "member_name"]),
}


@pytest.mark.parametrize("case", BAD)
def test_a_bad_campaign_file_is_one_message_naming_the_key(case, tmp_path, invoke_cli):
    text, expected = BAD[case]
    (tmp_path / "bad.yaml").write_text(text)
    out = tmp_path / "out"
    for args in (["campaign", "expand", tmp_path / "bad.yaml"],
                 ["campaign", "run", tmp_path / "bad.yaml", "--out", out]):
        res = invoke_cli(args)
        assert res.exit_code == 2, (case, res.output)
        message = res.stderr.strip()
        assert message.startswith("starsph: error:") and "Traceback" not in message
        assert message.count("starsph: error:") == 1
        for word in expected:
            assert word in message, (case, message)
    assert not out.exists()                       # validated before anything is written


def test_set_on_the_command_line_cannot_change_a_swept_key(tiny_file, tmp_path, invoke_cli):
    res = invoke_cli(["campaign", "run", tiny_file, "--out", tmp_path / "o",
                      "--set", "problem.right.P=0.5"])
    assert res.exit_code == 2 and "--set problem.right.P" in res.stderr


def test_expand_prints_members_and_parameters(tiny_file, invoke_cli):
    res = invoke_cli(["campaign", "expand", tiny_file])
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert lines[0].startswith("campaign tiny (base sod): 4 members, sweep over "
                               "problem.right.P, time.t_end, time.dt_min_fraction")
    rows = {ln.split()[0]: ln.split() for ln in lines if ln.startswith("tube_")}
    assert rows["tube_0p1"][1:4] == ["0.1", "0.4", "1e-09"]
    assert rows["tube_0p4"][1:4] == ["0.4", "1.0", "0.9"]
    assert rows["tube_0p4"][-1] == "1" and rows["tube_0p1"][-1] == "2"   # longest first


def test_threads_per_member(monkeypatch):
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(8)))
    monkeypatch.setattr(os, "cpu_count", lambda: 8)
    assert member_threads(None, None, ranks_on_node=2) == 4    # the node's cores shared
    assert member_threads(None, 2, ranks_on_node=2) == 2       # the campaign file
    monkeypatch.setenv("NUMBA_NUM_THREADS", "3")
    assert member_threads(None, 2, ranks_on_node=2) == 3       # the environment wins
    assert member_threads(1, 2, ranks_on_node=2) == 1          # --threads wins over all


# ----------------------------------------------------------------------------- the batch
@pytest.mark.mpi
def test_two_rank_mpirun_batch_runs_every_member_in_its_layout(batch, tiny_file):
    out, res, _ = batch
    assert res.returncode == 1, res.stderr                  # one member fails on purpose
    assert (out / "campaign.yaml").is_file()
    record = yaml.safe_load((out / "campaign.yaml").read_text())
    assert record["campaign"] == "tiny" and record["source"] == str(tiny_file.resolve())
    with open(out / "members.csv") as f:
        assert list(csv.reader(f)) == [
            ["name", "problem.right.P", "time.t_end", "time.dt_min_fraction"],
            ["tube_0p1", "0.1", "0.4", "1e-09"], ["tube_0p2", "0.2", "0.04", "1e-09"],
            ["tube_0p3", "0.3", "0.04", "1e-09"], ["tube_0p4", "0.4", "1.0", "0.9"]]
    ranks = set()
    for name in GOOD:
        d = out / name
        assert status(out, name)["state"] == "done"
        for f in (f"{name}_00000.h5", f"{name}01.ev", f"{name}.log", f"{name}.yaml",
                  "provenance.json", "status.json"):
            assert (d / f).is_file(), f
        cfg = yaml.safe_load((d / f"{name}.yaml").read_text())
        assert cfg["name"] == name                          # DIR/NAME/NAME_*.h5
        t_end = {"tube_0p1": 0.4}.get(name, 0.04)
        assert read_snapshot(last_snapshot(out, name)).time == pytest.approx(t_end, rel=1e-12)
        prov = json.loads((d / "provenance.json").read_text())
        (attempt,) = prov["attempts"]
        assert attempt["ranks"] == 2 and attempt["threads"] == 1
        assert "MPICH" in attempt["mpi_library"] and attempt["mpi4py"] and attempt["numba"]
        assert attempt["git"]["commit"] and attempt["petsc"] and attempt["python"]
        assert attempt["outcome"] == "done" and attempt["started"] and attempt["ended"]
        assert "campaign run" in attempt["command"] and attempt["host"]
        ranks.add(attempt["rank"])
    assert ranks == {0, 1}                 # both ranks ran members: rank 0 is not a manager
    # a rank with nothing left waits without spinning on a core (MPICH's blocking waits poll)
    waits = [tuple(map(float, m.groups())) for m in re.finditer(
        r"waited ([\d.]+) s for the other ranks \(([\d.]+) s of CPU\)",
        (out / "campaign.log").read_text())]
    assert len(waits) == 2
    wall, cpu = max(waits)
    assert wall > 0.5 and cpu < 0.2 * wall, waits
    assert len(find_snapshots(out / "tube_0p1", "tube_0p1")) == 21


@pytest.mark.mpi
def test_a_failing_member_is_marked_and_the_others_go_on(batch):
    out, res, _ = batch
    st = status(out, FAILING)
    assert st["state"] == "failed" and "timestep" in st["message"].lower()
    assert all(status(out, n)["state"] == "done" for n in GOOD)
    assert f"failed: {FAILING}" in res.stderr                # named at the end
    assert "1 member failed: tube_0p4" in res.stderr
    log = (out / FAILING / f"{FAILING}.log").read_text()
    assert "Traceback" in log                                 # the details are in its log
    with open(out / "summary.csv") as f:
        rows = {r["name"]: r for r in csv.DictReader(f)}
    assert list(rows) == ALL
    assert rows[FAILING]["state"] == "failed" and rows["tube_0p1"]["state"] == "done"
    assert float(rows["tube_0p1"]["t"]) == pytest.approx(0.4)
    assert rows["tube_0p1"]["n_sinks"] == "0" and float(rows["tube_0p1"]["wall_s"]) > 0
    assert rows["tube_0p1"]["problem.right.P"] == "0.1"


@pytest.mark.mpi
def test_status_prints_state_time_sinks_and_wall_time(batch, invoke_cli):
    out, _, _ = batch
    res = invoke_cli(["campaign", "status", out])
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert lines[0] == f"campaign tiny: 4 members in {out}"
    assert lines[1].split() == ["member", "state", "t", "/", "t_end", "done", "sinks",
                                "M_sinks", "[Msun]", "wall"]
    rows = {ln.split()[0]: ln.split() for ln in lines[2:] if ln.startswith("tube_")}
    assert rows["tube_0p1"][:7] == ["tube_0p1", "done", "0.4", "/", "0.4", "100%", "0"]
    assert rows["tube_0p1"][-1].count(":") == 1              # wall time m:ss
    assert rows[FAILING][1] == "failed"
    assert any("timestep" in ln.lower() for ln in lines if ln.startswith("  "))
    assert lines[-1] == "3 done, 1 failed"


@pytest.mark.mpi
def test_kill_and_resume_is_bitwise_and_leaves_finished_members_alone(batch, tiny_file,
                                                                     tmp_path, invoke_cli):
    reference = batch[0]
    out = tmp_path / "tiny"
    cmd = campaign_cmd("run", tiny_file, "--out", out, ranks=2)
    proc = subprocess.Popen(cmd, env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    long = out / "tube_0p1"
    def done():
        return [n for n in GOOD[1:] if (out / n / "status.json").is_file()
                and status(out, n)["state"] == "done"]
    try:                     # kill once a short member is done and the long one is midway
        deadline = time.time() + 200
        while time.time() < deadline and proc.poll() is None:
            if done() and (long / "tube_0p1_00004.h5").exists():
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the batch ended before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)                 # mpirun and every rank, at once
    finally:
        proc.wait(timeout=60)
    # hydra's proxy kills the ranks when mpiexec dies; wait for them (and the folder's lock)
    wait_until_gone(status(out, "tube_0p1")["pid"], out / ".campaign.lock")
    assert status(out, "tube_0p1")["state"] == "running"     # it had no chance to say more
    assert len(find_snapshots(long, "tube_0p1")) < 21
    res = invoke_cli(["campaign", "status", out])
    assert "tube_0p1  interrupted" in res.stdout             # the dead process is seen
    finished = done()
    before = {n: fingerprint(out / n) for n in finished}

    res = subprocess.run(cmd, env=env(), capture_output=True, text=True, timeout=300)
    assert res.returncode == 1 and f"failed: {FAILING}" in res.stderr, res.stderr
    assert {n: fingerprint(out / n) for n in finished} == before    # not rewritten
    assert status(out, "tube_0p1")["state"] == "done"
    assert re.search(r"resumes from tube_0p1_000\d\d\.h5", (long / "tube_0p1.log").read_text())
    prov = json.loads((long / "provenance.json").read_text())
    assert [a["outcome"] for a in prov["attempts"]] == ["running", "done"]
    assert re.fullmatch(r"tube_0p1_000\d\d\.h5", prov["attempts"][1]["resumed_from"])
    for name in GOOD:
        snaps = find_snapshots(out / name, name)
        assert [p.name for p in snaps] == [p.name for p in
                                           find_snapshots(reference / name, name)]
        assert_bitwise_equal(snaps[-1], reference / name / snaps[-1].name)
    assert not list(out.rglob("*.tmp"))


@pytest.mark.mpi                     # uses the 2-rank mpirun batch (module fixture)
def test_sigterm_lets_the_running_member_finish_its_snapshot(batch, tiny_file, tmp_path,
                                                              invoke_cli):
    """Without mpirun the members run one after another in this one process; the resumed
    member's final snapshot is compared with the 2-rank batch's."""
    reference = batch[0]
    out = tmp_path / "tiny"
    proc = subprocess.Popen(campaign_cmd("run", tiny_file, "--out", out, "--only", "tube_0p1"),
                            env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    long = out / "tube_0p1"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None \
            and not (long / "tube_0p1_00002.h5").exists():
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be signalled"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "SIGTERM" in err and "run the same command again to resume" in err
    st = status(out, "tube_0p1")
    assert st["state"] == "interrupted" and "stopped by SIGTERM after" in st["message"]
    snaps = find_snapshots(long, "tube_0p1")
    assert 3 <= len(snaps) < 21 and st["message"].split("after ")[1].startswith(snaps[-1].name)
    read_snapshot(snaps[-1])                                  # complete, readable
    assert not list(out.rglob("*.tmp"))
    assert status(out, "tube_0p2")["state"] == "pending"      # not in --only
    prov = json.loads((long / "provenance.json").read_text())
    assert prov["attempts"][0]["ranks"] == 1 and prov["attempts"][0]["outcome"] == "interrupted"

    res = invoke_cli(["campaign", "run", tiny_file, "--out", out, "--only", "tube_0p1"])
    assert res.exit_code == 0, res.output
    assert_bitwise_equal(last_snapshot(out, "tube_0p1"),
                         reference / "tube_0p1" / "tube_0p1_00020.h5")


# ----------------------------------------------------------------------------- refusals
@pytest.fixture
def batch_copy(batch, tmp_path):
    copy = tmp_path / "tiny"
    shutil.copytree(batch[0], copy)
    return copy


@pytest.mark.mpi                     # uses the 2-rank mpirun batch (module fixture)
def test_a_folder_of_another_campaign_is_refused(batch_copy, tmp_path, invoke_cli):
    other = tmp_path / "other.yaml"
    other.write_text(TINY.replace("campaign: tiny", "campaign: other"))
    before = fingerprint(batch_copy)
    res = invoke_cli(["campaign", "run", other, "--out", batch_copy])
    assert res.exit_code == 2
    assert "holds campaign 'tiny'" in res.stderr and "choose another --out" in res.stderr
    assert fingerprint(batch_copy) == before


@pytest.mark.mpi                     # uses the 2-rank mpirun batch (module fixture)
def test_a_changed_member_config_is_refused_until_reset(batch, batch_copy, tiny_file, invoke_cli):
    before = fingerprint(batch_copy)
    res = invoke_cli(["campaign", "run", tiny_file, "--out", batch_copy,
                      "--set", "problem.resolution=18"])
    assert res.exit_code == 2
    assert "tube_0p1 (problem.resolution)" in res.stderr and "--reset tube_0p1" in res.stderr
    assert fingerprint(batch_copy) == before

    # --reset starts one member afresh; the others (and the failed one) are left alone
    kept = {n: fingerprint(batch_copy / n) for n in ("tube_0p1", "tube_0p3")}
    old = (batch_copy / "tube_0p2" / "tube_0p2_00002.h5").stat().st_mtime_ns
    res = invoke_cli(["campaign", "run", tiny_file, "--out", batch_copy, "--only", "tube_0p2",
                      "--reset", "tube_0p2"])
    assert res.exit_code == 0, res.output
    assert (batch_copy / "tube_0p2" / "tube_0p2_00002.h5").stat().st_mtime_ns != old
    assert {n: fingerprint(batch_copy / n) for n in kept} == kept
    prov = json.loads((batch_copy / "tube_0p2" / "provenance.json").read_text())
    assert len(prov["attempts"]) == 1 and prov["attempts"][0]["resumed_from"] is None
    assert_bitwise_equal(last_snapshot(batch_copy, "tube_0p2"),
                         last_snapshot(batch[0], "tube_0p2"))


def test_a_non_campaign_folder_is_refused(tiny_file, tmp_path, invoke_cli):
    (tmp_path / "stuff.txt").write_text("not a campaign")
    res = invoke_cli(["campaign", "run", tiny_file, "--out", tmp_path])
    assert res.exit_code == 2 and "holds no campaign.yaml" in res.stderr
    res = invoke_cli(["campaign", "status", tmp_path])
    assert res.exit_code == 2 and "no campaign here" in res.stderr


def test_unknown_member_names_are_refused(tiny_file, tmp_path, invoke_cli):
    res = invoke_cli(["campaign", "run", tiny_file, "--out", tmp_path / "o", "--only", "tube_9"])
    assert res.exit_code == 2 and "no member 'tube_9'" in res.stderr and "tube_0p1" in res.stderr


# ----------------------------------------------------------------------------- sbatch
def test_sbatch_script_runs_the_same_command_on_a_cluster(tiny_file, tmp_path, invoke_cli):
    script = tmp_path / "tiny.sbatch"
    out = tmp_path / "runs" / "tiny"
    res = invoke_cli(["campaign", "batch", tiny_file, "--scheduler", "slurm", "--nodes", "2",
                      "--ranks-per-node", "8", "--threads", "4", "--time", "12:00:00",
                      "--partition", "compute", "--account", "astro", "--grace", "900",
                      "--out", out, "--script", script])
    assert res.exit_code == 0, res.output
    assert out.is_dir()                   # Slurm needs the folder of --output before the job
    text = script.read_text()
    lines = text.splitlines()
    assert lines[0] == "#!/bin/bash"
    for directive in ("--job-name=tiny", "--nodes=2", "--ntasks-per-node=8",
                      "--cpus-per-task=4", "--time=12:00:00", f"--output={out}/slurm-%j.out",
                      "--signal=B:TERM@900", "--partition=compute", "--account=astro"):
        assert f"#SBATCH {directive}" in lines, directive
    starsph = Path(sys.executable).parent / "starsph"
    run = (f"{starsph.parent / 'mpiexec'} -n 16 -ppn 8 {starsph} campaign run "
           f"{tiny_file.resolve()} --out {out} &")
    assert run in lines
    assert "export NUMBA_NUM_THREADS=${SLURM_CPUS_PER_TASK:-4}" in lines
    assert "trap 'kill -TERM $launcher 2>/dev/null' TERM" in lines     # SIGTERM reaches it
    assert lines[-1] == "exit $status"
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0  # valid shell
    # the srun launcher variant
    camp = load_campaign(tiny_file)
    srun = sbatch_script(camp, tiny_file, out, nodes=1, ranks_per_node=2, launcher="srun")
    assert f"srun --kill-on-bad-exit=0 --cpu-bind=cores {starsph} campaign run" in srun
    assert "#SBATCH --cpus-per-task=1" in srun
    with pytest.raises(CampaignError, match="--time"):
        sbatch_script(camp, tiny_file, out, nodes=1, ranks_per_node=2, walltime="soon")
