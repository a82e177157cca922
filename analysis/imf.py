#!/usr/bin/env python
"""`starsph analyse imf` as a script: `python analysis/imf.py --help`."""
from starsph.analysis.cli import main_for

if __name__ == "__main__":
    main_for("imf")
