#!/usr/bin/env python
"""`starsph analyse column` as a script: `python analysis/column_density.py --help`."""
from starsph.analysis.cli import main_for

if __name__ == "__main__":
    main_for("column")
