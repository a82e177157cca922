"""``starsph analyse column | star-formation | imf``: the figures and tables of a run or a
campaign folder (the same functions as the scripts in ``analysis/``)."""
from __future__ import annotations

import logging
import sys
from pathlib import Path

import click

PATH = click.Path(path_type=Path)


def _fail(message: str, status: int = 2):
    click.echo(f"starsph: error: {message}", err=True)
    sys.exit(status)


def _run(func, *args, **kwargs):
    """Call an analysis function; bad input ends with one message and exit status 2."""
    from ..io.snapshot import SnapshotError
    from .runs import AnalysisError
    logger = logging.getLogger("starsph.analysis")
    if not logger.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("starsph: warning: %(message)s"))
        logger.addHandler(handler)
        logger.setLevel(logging.WARNING)
        logger.propagate = False
    try:
        return func(*args, **kwargs)
    except (AnalysisError, SnapshotError, FileNotFoundError) as exc:
        _fail(str(exc))


def _select_option(f):
    f = click.option("--select", "select", multiple=True, metavar="KEY=VALUE",
                     help="Only campaign members with this value in members.csv, e.g. "
                          "--select problem.mass_to_flux=5 (repeatable).")(f)
    f = click.option("--name", help="The run's name, in a folder holding several runs.")(f)
    f = click.option("--out", type=PATH, help="Output folder (default: DIR/analysis).")(f)
    return f


@click.group("analyse")
def analyse():
    """Figures and tables of a run folder or a campaign folder (with members.csv)."""


@analyse.command("column")
@click.argument("directory", type=PATH)
@click.option("--times", multiple=True, metavar="T[,T...]",
              help="Times: free-fall times (1.2), with a unit (0.1Myr, 80kyr) or 'last'; "
                   "default four times up to the end of the shortest run.")
@click.option("--axis", type=click.Choice(["x", "y", "z"]), default="z", show_default=True)
@click.option("--npix", type=int, default=512, show_default=True, help="Pixels across.")
@click.option("--extent", help="Width (0.12), or xmin,xmax,ymin,ymax, in --unit; or 'box'. "
                               "Default: 2.2 cloud radii.")
@click.option("--unit", type=click.Choice(["pc", "au"]), default="pc", show_default=True)
@click.option("--nh2", is_flag=True, help="Also N(H2) in cm^-2 (FITS extension, colour bar).")
@click.option("--mu-h2", type=float, default=2.8, show_default=True,
              help="Mean mass per H2 molecule in m_H (Kauffmann et al. 2008).")
@click.option("--vmin", type=float, help="Lower end of the colour scale, g cm^-2.")
@click.option("--vmax", type=float, help="Upper end of the colour scale, g cm^-2.")
@click.option("--chunk", type=int, default=1 << 20, show_default=True,
              help="Particles read from a snapshot at a time (bounds the memory).")
@_select_option
def column(directory, times, axis, npix, extent, unit, nh2, mu_h2, vmin, vmax, chunk, select,
           name, out):
    """Column-density maps of DIRECTORY: a grid figure (members by times) and FITS images."""
    from .column import column_density_maps
    result = _run(column_density_maps, directory, times, axis, npix, extent, unit, out, nh2,
                  mu_h2, select, name, chunk, vmin, vmax)
    click.echo(f"figure: {result.figure}")
    click.echo(f"fits: {len(result.fits)} maps in {result.figure.parent / 'fits'}")


@analyse.command("star-formation")
@click.argument("directory", type=PATH)
@_select_option
def star_formation(directory, select, name, out):
    """Number of sinks and SFE against t/t_ff for every member, with the onset times."""
    from .star_formation import star_formation as run_it
    result = _run(run_it, directory, out, select, name)
    click.echo(result.text)
    click.echo(f"figure: {result.figure}")
    click.echo(f"tables: {result.table}, {result.series}")


@analyse.command("imf")
@click.argument("directory", type=PATH)
@click.option("--time", default="last", show_default=True,
              help="Time of the sink masses: free-fall times (1.5), 0.1Myr, or 'last'.")
@click.option("--group-by", "group_by", multiple=True, metavar="KEY",
              help="Also pool the members sharing a value of KEY, e.g. all seeds of one "
                   "problem.mass_to_flux (repeatable: pool by several keys).")
@click.option("--bin-width", type=float, default=0.2, show_default=True,
              help="Histogram bin width in dex.")
@click.option("--mass-range", nargs=2, type=float, default=(0.01, 100.0), show_default=True,
              help="Range in Msun over which the reference IMFs are normalised.")
@_select_option
def imf(directory, time, group_by, bin_width, mass_range, select, name, out):
    """Sink mass functions against Chabrier (2003, 2005) and Kroupa (2001), with KS and
    Anderson-Darling tests and a statistics table."""
    from .imf import imf_analysis
    result = _run(imf_analysis, directory, time, out, select, group_by, name, bin_width,
                  mass_range)
    click.echo(result.text)
    click.echo(f"figures: {result.histograms}, {result.cumulative}")
    click.echo(f"tables: {result.statistics_csv}, {result.two_sample_csv}, {result.sinks_csv}")


def main_for(command: str):
    """Entry point of the scripts in ``analysis/``: ``starsph analyse COMMAND`` itself."""
    return analyse.commands[command].main(prog_name=f"analysis/{command}", standalone_mode=True)
