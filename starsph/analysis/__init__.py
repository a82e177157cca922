"""Analysis of runs and campaigns: column-density maps (FITS and a members-by-times grid),
star-formation histories (N_sinks, SFE against t/t_ff) and sink mass functions against the
Chabrier (2003, 2005) and Kroupa (2001) IMFs.  Command line: ``starsph analyse``; scripts:
``analysis/column_density.py``, ``analysis/star_formation.py``, ``analysis/imf.py``."""
from .runs import AnalysisError, Run, TimeSpec, find_runs

__all__ = ["AnalysisError", "Run", "TimeSpec", "find_runs"]
