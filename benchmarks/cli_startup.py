"""Start-up of ``gtsctl design --poles -3`` against ``python -c "import control"``, side by side.

Run:  python benchmarks/cli_startup.py [--repeat 15]

Both commands run as fresh processes, alternated (A B A B ...) so that a change in the
machine's load hits both; the medians and their ratio are printed.  Goal (issue 11): the
design command takes at most 1/3 of python-control's import time, because it needs neither
python-control nor scipy.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

DESIGN = [sys.executable, "-c", "import sys; from gtsctl.cli import main; sys.exit(main(['design', '--poles', '-3']))"]
IMPORT_CONTROL = [sys.executable, "-c", "import control"]


def _time(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args(argv)
    _time(DESIGN), _time(IMPORT_CONTROL)  # warm the file cache
    a, b = [], []
    for _ in range(args.repeat):
        a.append(_time(DESIGN))
        b.append(_time(IMPORT_CONTROL))
    ta, tb = statistics.median(a), statistics.median(b)
    print(f"gtsctl design --poles -3   median {1e3 * ta:7.1f} ms")
    print(f"python -c 'import control' median {1e3 * tb:7.1f} ms")
    print(f"ratio design / import control = {ta / tb:.3f}  (goal <= 0.333: {'met' if ta / tb <= 1 / 3 else 'NOT met'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
