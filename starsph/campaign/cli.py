"""``starsph campaign expand | run | status | batch``.

A bad campaign file or folder is one message naming the key, exit status 2; a batch in which a
member failed exits 1 and names it; a batch stopped by SIGTERM exits 143 (run it again to
resume).
"""
from __future__ import annotations

import sys
import traceback
from pathlib import Path

import click

SET_HELP = "Override a key in every member, e.g. --set time.t_end='0.1 Myr' (repeatable)."


def _fail(message: str, status: int = 2):
    click.echo(f"starsph: error: {message}", err=True)
    sys.exit(status)


def _names(values) -> tuple:
    return tuple(n.strip() for v in values for n in v.split(",") if n.strip())


def _load(file, overrides):
    from .spec import load_campaign
    return load_campaign(file, overrides)


def _table(header, rows) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    return "\n".join("  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip()
                     for r in [header, *rows])


@click.group()
def campaign():
    """Campaigns: sweeps of runs from one YAML file, run as one (MPI) batch, resumable."""


@campaign.command()
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
def expand(file, overrides):
    """Print the members of the campaign FILE and their resolved parameters."""
    from ..config import ConfigError
    from ..config.quantity import format_quantity
    from .spec import value_text
    try:
        camp = _load(file, overrides)
    except ConfigError as exc:
        _fail(str(exc))
    order = {m.name: i + 1 for i, m in enumerate(sorted(camp.members, key=lambda m: -m.cost))}
    rows = [[m.name, *[value_text(m.parameters[k]) for k in camp.swept_keys], m.particles,
             format_quantity(m.config.time.t_end), f"{m.cost:.3g}", order[m.name]]
            for m in camp.members]
    header = ["name", *camp.swept_keys, "particles~", "t_end", "cost N*t_end*w", "start order"]
    click.echo(f"campaign {camp.name} (base {camp.base}): {len(camp.members)} member"
               f"{'s' if len(camp.members) != 1 else ''}"
               + (f", sweep over {', '.join(camp.swept_keys)}" if camp.swept_keys else ""))
    if camp.overrides:
        click.echo("set for every member: " + ", ".join(f"{k}={value_text(v)}"
                                                        for k, v in camp.overrides.items()))
    click.echo(_table(header, rows))


@campaign.command()
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Campaign folder: DIR/NAME/ for each member, campaign.yaml, summary.csv.")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
@click.option("--only", multiple=True, metavar="NAME",
              help="Run only these members (repeatable, or comma-separated).")
@click.option("--reset", "resets", multiple=True, metavar="NAME",
              help="Delete this member's files and start it afresh (repeatable).")
@click.option("--threads", type=int, help="Numba threads per member (default: "
              "NUMBA_NUM_THREADS, else the campaign's threads, else cores / ranks per node).")
@click.option("--quiet", is_flag=True, help="Only warnings and errors on the terminal.")
def run(file, out_dir, overrides, only, resets, threads, quiet):
    """Run the members of FILE into DIR: across the ranks of 'mpirun -n K', or one after
    another without mpirun.  Running it again resumes what is unfinished."""
    from ..config import ConfigError
    from .runner import run_campaign, world
    if threads is not None and threads < 1:
        _fail("--threads must be >= 1")
    try:
        comm = world()
    except ConfigError as exc:
        _fail(str(exc))
    rank = comm.Get_rank() if comm is not None else 0
    try:
        camp = _load(file, overrides)
        status = run_campaign(camp, out_dir, _names(only), _names(resets), threads, comm, quiet)
    except ConfigError as exc:
        if rank == 0:
            _fail(str(exc))
        sys.exit(2)
    except BaseException as exc:       # a bug or a second Ctrl-C: do not leave ranks waiting
        if comm is not None and comm.Get_size() > 1 and not isinstance(exc, SystemExit):
            traceback.print_exc()
            comm.Abort(1)
        raise
    sys.exit(status)


@campaign.command()
@click.argument("directory", type=click.Path(file_okay=False, path_type=Path))
def status(directory):
    """Print each member's state, its time against t_end, its sinks and its wall time."""
    from ..config import ConfigError
    from .layout import status_table
    from .spec import recorded_campaign
    try:
        camp = recorded_campaign(directory)
    except ConfigError as exc:
        _fail(str(exc))
    click.echo(status_table(directory, camp), nl=False)


@campaign.command()
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--scheduler", type=click.Choice(["slurm"]), default="slurm", show_default=True)
@click.option("--nodes", type=int, required=True, help="Nodes to ask for.")
@click.option("--ranks-per-node", type=int, required=True,
              help="MPI ranks per node (members running at once on a node).")
@click.option("--threads", type=int, help="Numba threads per member (--cpus-per-task); "
              "default: the campaign's threads, else 1.")
@click.option("--time", "walltime", default="24:00:00", show_default=True,
              help="Job time limit (Slurm format).")
@click.option("--partition", help="Slurm partition.")
@click.option("--account", help="Slurm account.")
@click.option("--launcher", type=click.Choice(["mpirun", "srun"]), default="mpirun",
              show_default=True, help="mpirun: the environment's own mpiexec (hydra); srun: "
              "Slurm's launcher (needs an MPI built with Slurm's PMI).")
@click.option("--grace", type=int, default=600, show_default=True,
              help="Seconds before the time limit at which members are told to stop after "
              "their current snapshot.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              help="Campaign folder (default: runs/<campaign>).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
@click.option("--script", type=click.Path(dir_okay=False, path_type=Path),
              help="Where to write the script (default: <campaign>.sbatch here).")
def batch(file, scheduler, nodes, ranks_per_node, threads, walltime, partition, account,
          launcher, grace, out_dir, overrides, script):
    """Write a batch script that runs the campaign FILE on a cluster."""
    from ..config import ConfigError
    from .batch import sbatch_script
    try:
        camp = _load(file, overrides)
        out_dir = out_dir or Path("runs") / camp.name
        text = sbatch_script(camp, file, out_dir, nodes=nodes, ranks_per_node=ranks_per_node,
                             threads=threads, walltime=walltime, partition=partition,
                             account=account, launcher=launcher, grace=grace,
                             extra_set=overrides)
    except ConfigError as exc:
        _fail(str(exc))
    script = script or Path(f"{camp.name}.sbatch")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)       # Slurm opens --output before the job
        script.write_text(text)
    except OSError as exc:
        _fail(f"cannot write {script}: {exc.strerror or exc}")
    click.echo(f"wrote {script}: submit it with 'sbatch {script}' (and again to resume)")
