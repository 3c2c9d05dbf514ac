"""Reproduce Sec. 5 of the paper: Figs. 4-7, a metrics table, and its claims vs what we measure.

The study lives in :mod:`gtsctl.paper` (so ``gtsctl reproduce`` works from a wheel); this
script runs it from a checkout:  python analysis/reproduce_paper.py OUT_DIR [--quick]
"""

import sys

from gtsctl.paper import main, reproduce  # noqa: F401  (reproduce: the study itself)

if __name__ == "__main__":
    sys.exit(main())
