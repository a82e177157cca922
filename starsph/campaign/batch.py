"""Batch scripts for clusters: ``starsph campaign batch FILE --scheduler slurm ...``.

The script runs the same ``mpirun`` (or ``srun``) command as an interactive batch, so a job
that hits its time limit is continued by submitting the script again.  Slurm is asked to send
SIGTERM ``grace`` seconds before the limit; the script forwards it to the launcher, and the
running members stop after their current snapshot.
"""
from __future__ import annotations

import re
import shlex
import sys
from pathlib import Path

from .. import __version__
from .layout import now_iso
from .spec import Campaign, CampaignError

SCHEDULERS = ("slurm",)
LAUNCHERS = ("mpirun", "srun")
TIME_RE = re.compile(r"^(\d+-)?\d{1,3}(:\d{2}){0,2}$")


def sbatch_script(campaign: Campaign, campaign_file, out_dir, *, nodes: int, ranks_per_node: int,
                  threads: int | None = None, walltime: str = "24:00:00",
                  partition: str | None = None, account: str | None = None,
                  launcher: str = "mpirun", grace: int = 600, starsph: str | None = None,
                  extra_set=(), job_name: str | None = None) -> str:
    """The text of an sbatch script running ``campaign`` into ``out_dir``."""
    if nodes < 1 or ranks_per_node < 1:
        raise CampaignError("--nodes and --ranks-per-node must be >= 1")
    if launcher not in LAUNCHERS:
        raise CampaignError(f"--launcher must be one of {', '.join(LAUNCHERS)}")
    if not TIME_RE.match(walltime):
        raise CampaignError(f"--time {walltime!r}: give a Slurm time such as 24:00:00 or "
                            "2-00:00:00")
    if grace < 0:
        raise CampaignError("--grace must be >= 0 seconds")
    threads = threads or campaign.threads or 1
    ranks = nodes * ranks_per_node
    starsph = starsph or str(Path(sys.executable).parent / "starsph")
    mpiexec = str(Path(starsph).parent / "mpiexec")
    out_dir = Path(out_dir).resolve()
    run = [starsph, "campaign", "run", str(Path(campaign_file).resolve()), "--out", str(out_dir)]
    for item in extra_set:
        run += ["--set", item]
    if launcher == "mpirun":
        launch = [mpiexec, "-n", str(ranks), "-ppn", str(ranks_per_node)]
    else:
        launch = ["srun", "--kill-on-bad-exit=0", "--cpu-bind=cores"]
    command = shlex.join(launch + run)
    n = len(campaign.members)
    longest = max(m.cost for m in campaign.members)
    def plural(k, word):
        return f"{k} {word}{'' if k == 1 else 's'}"
    lines = [
        "#!/bin/bash",
        f"# starsph campaign {campaign.name!r}: {plural(n, 'member')} on {plural(nodes, 'node')} "
        f"x {plural(ranks_per_node, 'rank')}, {plural(threads, 'thread')} per member.",
        f"# Written by starsph {__version__} ('starsph campaign batch') on {now_iso()}.",
        "# Submit with 'sbatch THIS_FILE'. After a time-out or a crash, submit it again: finished",
        "# members are left alone, the others resume from their newest valid snapshot.",
        f"# {min(n, ranks)} member{'s' if min(n, ranks) != 1 else ''} run at once; the longest "
        f"(estimated N*t_end = {longest:.3g} particle s) start first.",
        f"#SBATCH --job-name={job_name or campaign.name}",
        f"#SBATCH --nodes={nodes}",
        f"#SBATCH --ntasks-per-node={ranks_per_node}",
        f"#SBATCH --cpus-per-task={threads}",
        f"#SBATCH --time={walltime}",
        f"#SBATCH --output={out_dir}/slurm-%j.out",
        f"#SBATCH --signal=B:TERM@{grace}",
    ]
    if partition:
        lines.append(f"#SBATCH --partition={partition}")
    if account:
        lines.append(f"#SBATCH --account={account}")
    lines += [
        "",
        "set -u",
        "export NUMBA_NUM_THREADS=${SLURM_CPUS_PER_TASK:-" + str(threads) + "}",
        "export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1",
        "",
        f"# SIGTERM {grace} s before the limit (--signal above): pass it on to the members, which",
        "# stop after their current snapshot.",
        f"{command} &",
        "launcher=$!",
        "trap 'kill -TERM $launcher 2>/dev/null' TERM",
        "wait $launcher",
        "status=$?",
        "if kill -0 $launcher 2>/dev/null; then wait $launcher; status=$?; fi",
        f"{shlex.quote(starsph)} campaign status {shlex.quote(str(out_dir))}",
        "exit $status",
        "",
    ]
    return "\n".join(lines)
