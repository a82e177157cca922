#!/usr/bin/env python
"""`starsph analyse star-formation` as a script: `python analysis/star_formation.py --help`."""
from starsph.analysis.cli import main_for

if __name__ == "__main__":
    main_for("star-formation")
