"""Provenance of a member run: software versions, machine, rank, threads, times, command line.

``DIR/NAME/provenance.json`` holds ``{"campaign", "member", "attempts": [...]}``; each attempt
(the first run, then every resume) records everything needed to say what produced the files.
"""
from __future__ import annotations

import functools
import os
import platform
import shlex
import socket
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from .layout import now_iso, provenance_path, read_json, write_json

# Environment variables worth keeping (batch system and threading), never secrets.
ENV_KEYS = ("SLURM_JOB_ID", "SLURM_JOB_NAME", "SLURM_NODELIST", "SLURM_NTASKS",
            "SLURM_CPUS_PER_TASK", "PBS_JOBID", "NUMBA_NUM_THREADS", "OMP_NUM_THREADS")


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


@functools.lru_cache(maxsize=1)
def git_info() -> dict:
    """Commit of the repository holding the package and whether its tracked files differ."""
    here = Path(__file__).resolve().parent

    def git(*args):
        return subprocess.run(["git", *args], cwd=here, capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()
    try:
        commit = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit or None, "dirty": dirty}


@functools.lru_cache(maxsize=1)
def software() -> dict:
    """Versions of starsph and the stack it runs on (read from package metadata, so PETSc is
    not initialised by asking)."""
    from .. import __version__
    info = {"starsph": __version__, "git": git_info(),
            "python": platform.python_version(), "python_executable": sys.executable}
    for dist in ("numpy", "numba", "h5py", "astropy", "pydantic", "mpi4py", "mpich", "petsc",
                 "petsc4py"):
        info[dist] = _version(dist)
    info["mpi_library"] = None
    if "mpi4py.MPI" in sys.modules:                     # only when this batch uses MPI
        mpi = sys.modules["mpi4py.MPI"]
        info["mpi_library"] = mpi.Get_library_version().strip().splitlines()[0]
        info["mpi_standard"] = "%d.%d" % mpi.Get_version()
    return info


def attempt_record(rank: int, size: int, threads: int, resumed_from: str | None) -> dict:
    return {
        **software(),
        "host": socket.gethostname(),
        "platform": platform.platform(),
        "rank": rank, "ranks": size, "pid": os.getpid(), "threads": threads,
        "command": shlex.join(sys.argv), "argv": list(sys.argv), "cwd": os.getcwd(),
        "environment": {k: os.environ[k] for k in ENV_KEYS if k in os.environ},
        "resumed_from": resumed_from,
        "started": now_iso(), "ended": None, "outcome": "running",
    }


def start_attempt(root, campaign_name, member_name, record) -> None:
    path = provenance_path(root, member_name)
    data = read_json(path) or {}
    attempts = data.get("attempts", []) if data.get("member") == member_name else []
    attempts.append(record)
    write_json(path, {"campaign": campaign_name, "member": member_name,
                      "started": attempts[0]["started"], "ended": None, "attempts": attempts})


def end_attempt(root, member_name, outcome: str, wall_s: float) -> None:
    path = provenance_path(root, member_name)
    data = read_json(path)
    if not data or not data.get("attempts"):
        return
    last = data["attempts"][-1]
    last.update(ended=now_iso(), outcome=outcome, wall_s=wall_s)
    data["ended"] = last["ended"]
    write_json(path, data)
