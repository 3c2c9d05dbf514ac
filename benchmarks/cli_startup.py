"""Start-up of ``gtsctl design`` and ``gtsctl simulate`` against ``import control`` and numba's floor, side by side.

Run:  python benchmarks/cli_startup.py [--repeat 15]

Every command runs as a fresh process, the commands alternated (A B C D A B C D ...) so that
a change in the machine's load hits all of them; the medians and their ratios are printed.

* ``gtsctl design --poles -3`` (goal, issue 11: at most 1/3 of python-control's import time,
  because it needs neither python-control nor scipy);
* ``gtsctl simulate --plant hybrid4 --json`` on a warm numba cache (goal, issue 18: at most
  1.5 s; it needs numba but not python-control);
* ``python -c "import control"``;
* numba's floor: a fresh process that calls one cached one-line ``@njit`` function (importing
  numba, its first-call set-up, the cache load and the interpreter's teardown) -- what any
  command that runs compiled code pays before gtsctl does anything.

The first round is untimed: it warms the file cache and, for the two compiled commands, the
numba disk cache.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

DESIGN = [sys.executable, "-c", "import sys; from gtsctl.cli import main; sys.exit(main(['design', '--poles', '-3']))"]
SIMULATE = [sys.executable, "-c",
            "import sys; from gtsctl.cli import main; sys.exit(main(['simulate', '--plant', 'hybrid4', '--json']))"]
IMPORT_CONTROL = [sys.executable, "-c", "import control"]
NUMBA_FLOOR_SOURCE = "import numba\n\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1.0\n\n\nf(1.0)\n"


def _time(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="gtsctl-floor-") as tmp:
        floor = os.path.join(tmp, "numba_floor.py")
        with open(floor, "w", encoding="utf-8") as fh:
            fh.write(NUMBA_FLOOR_SOURCE)
        commands = {"design": DESIGN, "simulate": SIMULATE, "control": IMPORT_CONTROL,
                    "numba": [sys.executable, floor]}
        for cmd in commands.values():  # warm the file cache and the numba disk caches
            _time(cmd)
        times: dict = {name: [] for name in commands}
        for _ in range(args.repeat):
            for name, cmd in commands.items():
                times[name].append(_time(cmd))
    med = {name: statistics.median(v) for name, v in times.items()}
    print(f"machine: {os.cpu_count()} cpus, load average {os.getloadavg()[0]:.2f} at the end; median of {args.repeat}")
    print(f"gtsctl design --poles -3                  median {1e3 * med['design']:7.1f} ms")
    print(f"gtsctl simulate --plant hybrid4 --json    median {1e3 * med['simulate']:7.1f} ms")
    print(f"python -c 'import control'                median {1e3 * med['control']:7.1f} ms")
    print(f"numba floor (one cached @njit call)       median {1e3 * med['numba']:7.1f} ms")
    ratio = med["design"] / med["control"]
    print(f"ratio design / import control = {ratio:.3f}  (goal <= 0.333: {'met' if ratio <= 1 / 3 else 'NOT met'})")
    print(f"simulate = {med['simulate']:.2f} s (goal <= 1.5 s: {'met' if med['simulate'] <= 1.5 else 'NOT met'}); "
          f"simulate - numba floor = {1e3 * (med['simulate'] - med['numba']):.0f} ms; "
          f"simulate / import control = {med['simulate'] / med['control']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
