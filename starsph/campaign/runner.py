"""Running a campaign: preparing its folder, scheduling members over MPI ranks, resuming.

Scheduling is rank-based with no master: every rank walks the same list of unfinished members,
longest first (estimated N * t_end), and runs each one it manages to claim.  A claim is a file
created with ``O_CREAT | O_EXCL`` in ``DIR/.claims/<batch>/``, so exactly one rank gets each
member, a rank takes the next member as soon as it is free, and no rank serves the others.
MPI (mpi4py) carries the plan from rank 0 and the outcomes back; a rank with nothing left
waits in a non-blocking barrier that it polls with sleeps, so it does not spin on a core that
a running member needs.  Without an MPI launcher the members run one after another.

Resume: finished members are never touched; an unfinished one continues from its newest valid
snapshot through the driver's restart path (bitwise identical to an uninterrupted run).  A
folder made from another campaign, or a member whose resolved configuration changed, is
refused before anything runs.  SIGTERM (or a first Ctrl-C) lets each running member finish
its current snapshot, then the batch stops; running the same command again resumes it.
"""
from __future__ import annotations

import contextlib
import fcntl
import fnmatch
import logging
import os
import secrets
import shutil
import signal
import socket
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .layout import (atomic_write, config_path, member_dir, member_progress, now_iso,
                     read_campaign_record, read_status, update_status, write_campaign_yaml,
                     write_members_csv, write_summary_csv)
from .provenance import attempt_record, end_attempt, start_attempt
from .spec import Campaign, CampaignError, Member

log = logging.getLogger("starsph.campaign")
LAUNCHER_ENV = ("PMI_RANK", "PMI_SIZE", "PMIX_RANK", "OMPI_COMM_WORLD_SIZE",
                "MV2_COMM_WORLD_SIZE", "MPI_LOCALNRANKS")
POLL_S = 0.2
EXIT_FAILED, EXIT_INTERRUPTED = 1, 143


# ----------------------------------------------------------------------------- MPI
def world():
    """MPI.COMM_WORLD when started by an MPI launcher (or STARSPH_CAMPAIGN_MPI=1), else None.

    A plain ``starsph campaign run`` never initialises MPI (STARSPH_CAMPAIGN_MPI=0 forces it).
    """
    forced = os.environ.get("STARSPH_CAMPAIGN_MPI")
    if forced == "0" or (forced != "1" and not any(k in os.environ for k in LAUNCHER_ENV)):
        return None
    try:
        from mpi4py import MPI
    except ImportError as exc:
        raise CampaignError(f"started under an MPI launcher but mpi4py cannot be imported "
                            f"({exc}); install mpi4py or run without mpirun") from None
    return MPI.COMM_WORLD


def _quiet_wait(request):
    """Wait for a non-blocking MPI request without holding a core (MPICH's blocking waits spin)."""
    while not request.Test():
        time.sleep(POLL_S)


def _ranks_on_node(comm) -> int:
    if comm is None:
        return 1
    from mpi4py import MPI
    local = comm.Split_type(MPI.COMM_TYPE_SHARED)
    try:
        return local.Get_size()
    finally:
        local.Free()


def member_threads(cli_threads, campaign_threads, ranks_on_node) -> int:
    """Numba threads per member: --threads, else NUMBA_NUM_THREADS, else the campaign file's
    ``threads``, else this node's cores shared among its ranks."""
    if cli_threads:
        return int(cli_threads)
    env = os.environ.get("NUMBA_NUM_THREADS", "").strip()
    if env.isdigit() and int(env) > 0:
        return int(env)
    if campaign_threads:
        return int(campaign_threads)
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    if cores < (os.cpu_count() or cores):            # the launcher bound this rank already
        return max(1, cores)
    return max(1, cores // max(1, ranks_on_node))


# ----------------------------------------------------------------------------- signals
class StopFlag:
    """Set by SIGTERM (or a first SIGINT); members stop after their current snapshot."""

    def __init__(self):
        self.signal = None
        self._old = {}

    @property
    def requested(self) -> bool:
        return self.signal is not None

    def _handle(self, signum, frame):
        if signum == signal.SIGINT and self.signal is not None:
            raise KeyboardInterrupt              # a second Ctrl-C stops at once
        if self.signal is None:
            self.signal = signal.Signals(signum).name
            log.warning("%s received: running members stop after their current snapshot; run "
                        "the same command again to resume", self.signal)

    def __enter__(self):
        for sig in (signal.SIGTERM, signal.SIGINT):
            with contextlib.suppress(ValueError):         # not the main thread
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)


# ----------------------------------------------------------------------------- preparation
@dataclass
class Plan:
    batch: str
    todo: list                       # member names, longest first
    warnings: list = field(default_factory=list)


def _changed_keys(old_text: str, new_text: str) -> list[str]:
    import yaml

    def flat(d, prefix=""):
        out = {}
        for k, v in (d or {}).items():
            key = f"{prefix}{k}"
            if isinstance(v, dict):
                out.update(flat(v, key + "."))
            else:
                out[key] = v
        return out
    try:
        a, b = flat(yaml.safe_load(old_text)), flat(yaml.safe_load(new_text))
    except yaml.YAMLError:
        return ["(unreadable)"]
    return [k for k in dict.fromkeys([*a, *b]) if a.get(k, "<absent>") != b.get(k, "<absent>")]


class CampaignLock:
    """An exclusive lock on ``DIR/.campaign.lock`` held by rank 0 for the whole batch (released
    by the kernel even when the batch is killed)."""

    def __init__(self, root: Path):
        self.path = root / ".campaign.lock"
        self.fd = None

    def acquire(self):
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip()
            os.close(fd)
            raise CampaignError(f"{self.path.parent}: another batch is running in this folder "
                                f"({holder or 'holder unknown'}); wait for it to end or "
                                "choose another --out") from None
        self.fd = fd

    def stamp(self):
        """Say in the lock file who holds it (after the checks: a refusal writes nothing)."""
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, f"host {socket.gethostname()} pid {os.getpid()} since {now_iso()}\n"
                  .encode(), 0)

    def release(self):
        if self.fd is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self.fd, fcntl.LOCK_UN)
                os.close(self.fd)
            self.fd = None


def prepare(campaign: Campaign, root: Path, only=(), resets=(), lock: CampaignLock | None = None
            ) -> Plan:
    """Check that ``root`` may hold ``campaign``, apply ``--reset``, write the campaign records
    and each new member's resolved config; return the members to run, longest first."""
    names = [m.name for m in campaign.members]
    for what, chosen in (("--only", only), ("--reset", resets)):
        for name in chosen:
            if name not in names:
                campaign.member(name)                    # raises, listing the members
    root.mkdir(parents=True, exist_ok=True)
    if lock is not None:
        lock.acquire()
    record = read_campaign_record(root)
    warnings = []
    if record is None:
        foreign = [p.name for p in root.iterdir() if not p.name.startswith(".")
                   and not fnmatch.fnmatch(p.name, "slurm-*.out")]   # the batch job's own log
        if foreign:
            raise CampaignError(f"{root} is not empty and holds no campaign.yaml (it has "
                                f"{', '.join(sorted(foreign)[:5])}): choose another --out")
    elif record.get("campaign") != campaign.name:
        raise CampaignError(f"{root} holds campaign {record.get('campaign')!r} (from "
                            f"{record.get('source')}), not {campaign.name!r} (from "
                            f"{campaign.source}): choose another --out")
    else:
        old = [m.get("name") for m in record.get("members", []) if isinstance(m, dict)]
        gone = [n for n in old if n not in names]
        if gone:
            warnings.append(f"members {', '.join(gone)} are in {root} but no longer in the "
                            "campaign: left untouched, not in members.csv or summary.csv")
    changed = []
    for m in campaign.members:
        if m.name in resets:
            continue
        path = config_path(root, m.name)
        if path.is_file():
            old_text = path.read_text(encoding="utf-8")
            if old_text != m.resolved_yaml:
                keys = _changed_keys(old_text, m.resolved_yaml)
                changed.append(f"{m.name} ({', '.join(keys[:4]) or 'formatting'})")
        elif member_dir(root, m.name).is_dir() and any(
                p.name not in ("status.json", "provenance.json")
                for p in member_dir(root, m.name).iterdir()):
            changed.append(f"{m.name} (its folder has files but no {m.name}.yaml)")
    if changed:
        fix = " ".join(f"--reset {c.split(' ', 1)[0]}" for c in changed)
        raise CampaignError(
            f"{root}: the resolved configuration of {len(changed)} member"
            f"{'s' if len(changed) > 1 else ''} differs from the one it was run with: "
            f"{'; '.join(changed)}. Restore the campaign file (and --set options) it was run "
            f"with, or start those members afresh with {fix}, or choose another --out")
    if lock is not None:
        lock.stamp()
    _remove_stale_temporaries(root)
    for name in resets:
        folder = member_dir(root, name)
        if folder.exists():
            shutil.rmtree(folder)
            warnings.append(f"--reset {name}: removed its earlier files; it starts afresh")
    write_campaign_yaml(root, campaign)
    write_members_csv(root, campaign)
    for m in campaign.members:
        member_dir(root, m.name).mkdir(exist_ok=True)
        _remove_stale_temporaries(member_dir(root, m.name))      # of a killed batch's writes
        if not config_path(root, m.name).is_file():
            atomic_write(config_path(root, m.name), m.resolved_yaml)
        if read_status(root, m.name).get("updated") is None:
            update_status(root, m.name, state="pending", campaign=campaign.name, member=m.name)
    chosen = [m for m in campaign.members if not only or m.name in only]
    todo = [m for m in chosen if read_status(root, m.name)["state"] != "done"]

    def remaining(m):                 # N * t_end, times the fraction of t_end still to run
        prog = member_progress(root, m.name)
        done = prog["t"] / prog["t_end"] if prog["t"] is not None and prog["t_end"] else 0.0
        return m.cost * max(0.0, 1.0 - done)
    todo.sort(key=lambda m: -remaining(m))              # stable: file order among equals
    claims = root / ".claims"
    if claims.exists():
        shutil.rmtree(claims, ignore_errors=True)        # a killed batch's stale claims
    batch = f"{time.strftime('%Y%m%dT%H%M%S')}-{secrets.token_hex(3)}"
    (claims / batch).mkdir(parents=True)
    return Plan(batch=batch, todo=[m.name for m in todo], warnings=warnings)


def _claim(root: Path, plan: Plan, name: str, rank: int) -> bool:
    try:
        fd = os.open(root / ".claims" / plan.batch / name, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return False
    os.write(fd, f"rank {rank} host {socket.gethostname()} pid {os.getpid()}\n".encode())
    os.close(fd)
    return True


# ----------------------------------------------------------------------------- one member
@dataclass
class Outcome:
    name: str
    state: str                       # done | failed | interrupted
    message: str = ""
    wall_s: float = 0.0
    rank: int = 0


def _remove_stale_temporaries(folder: Path) -> list[str]:
    """Delete the hidden ``.*.tmp`` files of atomic writes cut short by a killed batch (the
    folder's lock says that no live process is writing them)."""
    removed = []
    for path in folder.glob(".*.tmp"):
        with contextlib.suppress(OSError):
            path.unlink()
            removed.append(path.name)
    return removed


def _clear_partial_run(folder: Path, name: str) -> None:
    """Remove what a member left without any valid snapshot (its log is kept)."""
    from ..io.snapshot import find_snapshots
    for path in find_snapshots(folder, name):
        path.unlink()
    for pattern in (f"{name}01.ev", f"{name}_sinks.txt", f"{name}_*.png"):
        for path in folder.glob(pattern):
            path.unlink()


def run_member(campaign: Campaign, member: Member, root: Path, rank: int, size: int,
               threads: int, stop: StopFlag) -> Outcome:
    """Run (or resume) one member in this process; any exception marks it failed."""
    import numba

    from .. import driver
    from ..io.snapshot import find_snapshots, latest_valid_snapshot, read_snapshot

    name, folder = member.name, member_dir(root, member.name)
    threads_before = numba.get_num_threads()
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    previous = read_status(root, name)
    wall_before = float(previous.get("wall_s", 0.0) or 0.0)
    t0 = time.time()
    stale = _remove_stale_temporaries(folder)
    latest = latest_valid_snapshot(folder, name)
    update_status(root, name, state="running", campaign=campaign.name, member=name, rank=rank,
                  host=socket.gethostname(), pid=os.getpid(), threads=threads,
                  attempts=int(previous.get("attempts", 0) or 0) + 1,
                  started=previous.get("started") or now_iso(), attempt_started=now_iso(),
                  attempt_started_unix=t0, wall_before_attempt_s=wall_before, ended=None,
                  message="",
                  resumed_from=latest.name if latest else None)
    start_attempt(root, campaign.name, name,
                  attempt_record(rank, size, threads, latest.name if latest else None))
    handler = logging.FileHandler(folder / f"{name}.log", mode="a")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    run_log = logging.getLogger("starsph")
    run_log.addHandler(handler)
    if stale:
        run_log.info("removed %d temporary file(s) of an interrupted write: %s", len(stale),
                     ", ".join(stale))

    def heartbeat():
        prog = member_progress(root, name)
        update_status(root, name, t=prog["t"], snapshot=prog["snapshot"],
                      n_sinks=prog["n_sinks"], wall_s=wall_before + time.time() - t0)
        return stop.requested

    state, message = "done", ""
    try:
        if latest is None:
            _clear_partial_run(folder, name)
            run_log.info("campaign %s: member %s starts (rank %d of %d, %d threads)",
                         campaign.name, name, rank, size, threads)
            result = driver.run(member.config, folder, progress=False, stop_requested=heartbeat)
        else:
            stored = read_snapshot(latest).config_yaml
            if stored != member.resolved_yaml:
                raise CampaignError(f"{latest} was written with another configuration than "
                                    f"{name}.yaml: start the member afresh with --reset {name}")
            run_log.info("campaign %s: member %s resumes from %s (rank %d of %d, %d threads)",
                         campaign.name, name, latest.name, rank, size, threads)
            result = driver.run(member.config, folder, restart_from=latest, progress=False,
                                stop_requested=heartbeat)
        if getattr(result, "stopped", False):
            state = "interrupted"
            last = find_snapshots(folder, name)[-1].name
            message = (f"stopped by {stop.signal} after {last}; run the same command again to "
                       "resume")
    except KeyboardInterrupt:
        state, message = "interrupted", "interrupted (Ctrl-C); run the same command to resume"
        _finish_member(root, name, state, message, wall_before + time.time() - t0)
        run_log.removeHandler(handler)
        handler.close()
        raise
    except Exception as exc:                            # noqa: BLE001 - isolation is the point
        state = "failed"
        message = f"{type(exc).__name__}: {exc}"
        run_log.error("member %s failed: %s", name, message, exc_info=True)
    finally:
        numba.set_num_threads(threads_before)
        if handler in run_log.handlers:
            run_log.removeHandler(handler)
            handler.close()
    wall = wall_before + time.time() - t0
    _finish_member(root, name, state, message, wall)
    return Outcome(name, state, message, wall, rank)


def _finish_member(root, name, state, message, wall):
    """Close the attempt's provenance record, then the status: a batch killed between the
    two leaves the member unfinished (it is resumed and ends at once), never "done" with an
    open record."""
    prog = member_progress(root, name)
    end_attempt(root, name, state, wall)
    update_status(root, name, state=state, message=message, ended=now_iso(), wall_s=wall,
                  t=prog["t"], snapshot=prog["snapshot"], n_sinks=prog["n_sinks"],
                  pid=os.getpid())


# ----------------------------------------------------------------------------- the batch
def _setup_console(rank: int, size: int, root: Path, quiet: bool):
    """Campaign messages on stderr (prefixed by rank under MPI) and in DIR/campaign.log;
    member runs log to their own NAME.log, with only their warnings on stderr."""
    prefix = f"[rank {rank}] " if size > 1 else ""
    log.handlers.clear()
    log.propagate = False
    log.setLevel(logging.INFO)
    console = logging.StreamHandler(sys.stderr)
    console.setLevel(logging.WARNING if quiet else logging.INFO)
    console.setFormatter(logging.Formatter(prefix + "%(message)s"))
    log.addHandler(console)
    run_log = logging.getLogger("starsph")
    run_log.setLevel(logging.INFO)
    for h in list(run_log.handlers):
        run_log.removeHandler(h)
    member_console = logging.StreamHandler(sys.stderr)
    member_console.setLevel(logging.WARNING)
    member_console.addFilter(lambda record: not record.exc_info)    # tracebacks: NAME.log only
    member_console.setFormatter(logging.Formatter(prefix + "%(levelname)s %(message)s"))
    run_log.addHandler(member_console)
    return console, member_console


def _add_file_log(root: Path, rank: int):
    fh = logging.FileHandler(root / "campaign.log", mode="a")
    fh.setFormatter(logging.Formatter(f"%(asctime)s rank {rank} %(levelname)s %(message)s"))
    log.addHandler(fh)
    return fh


def run_campaign(campaign: Campaign, root, only=(), resets=(), threads=None, comm=None,
                 quiet=False) -> int:
    """Run every unfinished member of ``campaign`` in ``root`` on the ranks of ``comm`` (or
    one after another without MPI); returns the exit status (0, 1 failed, 143 interrupted)."""
    root = Path(root).resolve()
    rank, size = (comm.Get_rank(), comm.Get_size()) if comm is not None else (0, 1)
    run_log = logging.getLogger("starsph")
    saved = (list(run_log.handlers), run_log.level)        # restored at the end (library use)
    handlers = _setup_console(rank, size, root, quiet)
    try:
        return _run(campaign, root, only, resets, threads, comm, rank, size, handlers)
    finally:
        for h in handlers:
            h.close()
        log.handlers.clear()
        run_log.handlers[:] = saved[0]
        run_log.setLevel(saved[1])


def _run(campaign, root, only, resets, threads, comm, rank, size, handlers) -> int:
    lock = CampaignLock(root)
    plan, error = None, None
    if rank == 0:
        try:
            plan = prepare(campaign, root, only, resets, lock)
        except (CampaignError, OSError) as exc:
            error = str(exc)
            lock.release()
    if comm is not None:
        plan, error = comm.bcast((plan, error), root=0)
    if error is not None:
        if rank == 0:
            raise CampaignError(error)
        return 2
    fh = _add_file_log(root, rank)
    n_threads = member_threads(threads, campaign.threads, _ranks_on_node(comm))
    if rank == 0:
        for w in plan.warnings:
            log.warning("%s", w)
        done = len(campaign.members) - len(plan.todo)
        log.info("campaign %s: %d member%s to run on %d rank%s (%d thread%s each)%s", campaign.name,
                 len(plan.todo), "" if len(plan.todo) == 1 else "s", size,
                 "" if size == 1 else "s", n_threads, "" if n_threads == 1 else "s",
                 f"; {done} already done" if done else "")
    t0 = time.time()
    outcomes = []
    try:
        with StopFlag() as stop:
            for name in plan.todo:
                if stop.requested:
                    break
                if not _claim(root, plan, name, rank):
                    continue
                member = campaign.member(name)
                log.info("%s: started (estimated %d particles, rank %d)", name,
                         member.particles, rank)
                out = run_member(campaign, member, root, rank, size, n_threads, stop)
                outcomes.append(out)
                log.log(logging.ERROR if out.state == "failed" else logging.INFO,
                        "%s: %s in %.0f s%s", name, out.state, out.wall_s,
                        f": {_short(out.message)}" if out.message else "")
            if comm is not None:
                wall0, cpu0 = time.perf_counter(), time.process_time()
                _quiet_wait(comm.Ibarrier())
                log.info("waited %.1f s for the other ranks (%.2f s of CPU)",
                         time.perf_counter() - wall0, time.process_time() - cpu0)
                gathered = comm.gather(outcomes, root=0)
            else:
                gathered = [outcomes]
            status = 0
            if rank == 0:
                status = _report(campaign, root, [o for g in gathered for o in g], stop,
                                 time.time() - t0, plan)
            if comm is not None:
                status = comm.bcast(status, root=0)
    finally:
        if rank == 0:
            shutil.rmtree(root / ".claims", ignore_errors=True)
            lock.release()
        fh.close()
        log.removeHandler(fh)
    return status


def _short(message: str, limit: int = 240) -> str:
    """The first line of a message, cut to ``limit`` characters (the whole one is in the
    member's status.json and log)."""
    line = message.splitlines()[0] if message else ""
    return line if len(line) <= limit else line[:limit - 3] + "..."


def _report(campaign, root, outcomes, stop, wall, plan) -> int:
    write_summary_csv(root, campaign)
    failed = [o for o in outcomes if o.state == "failed"]
    interrupted = [o for o in outcomes if o.state == "interrupted"]
    not_started = [n for n in plan.todo if n not in {o.name for o in outcomes}]
    done = [o for o in outcomes if o.state == "done"]
    log.info("campaign %s: %d done, %d failed, %d interrupted, %d not started in %.0f s; "
             "summary in %s", campaign.name, len(done), len(failed), len(interrupted),
             len(not_started), wall, root / "summary.csv")
    for o in failed:
        log.error("failed: %s: %s", o.name, _short(o.message))
    if interrupted or not_started:
        log.warning("interrupted by %s: %s; run the same command again to resume",
                    stop.signal or "a signal", ", ".join([o.name for o in interrupted]
                                                         + not_started) or "nothing left")
        return EXIT_INTERRUPTED
    if failed:
        log.error("%d member%s failed: %s (see DIR/NAME/NAME.log; running the command again "
                  "retries them from their newest snapshot)", len(failed),
                  "" if len(failed) == 1 else "s", ", ".join(o.name for o in failed))
        return EXIT_FAILED
    return 0
