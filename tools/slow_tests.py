"""Write tests/slow_tests.txt, the tests that `pytest -m "not slow"` leaves out, from measured durations.

The inner loop of a contributor (README, Tests) is ``pytest -n auto -m "not slow"``; the
``slow`` marker goes on every test that took at least ``--threshold`` seconds in a full run
(``tests/conftest.py`` reads the list).  A test is listed by its function (all its
parametrizations), so a new parameter of a slow test is slow too.

Usage::

    pytest -n auto --durations=0 -q > durations.log
    python tools/slow_tests.py durations.log            # rewrites tests/slow_tests.txt
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIST = ROOT / "tests" / "slow_tests.txt"
LINE = re.compile(r"^\s*([0-9.]+)s (call|setup|teardown)\s+(\S+)")


def slow_functions(log: str, threshold: float) -> list[str]:
    """Test functions (node id without the parameters) with a phase of at least ``threshold`` s."""
    found = set()
    for line in log.splitlines():
        m = LINE.match(line)
        if m and float(m.group(1)) >= threshold:
            found.add(m.group(3).split("[", 1)[0])
    return sorted(found)


def main(argv=None) -> int:
    """Read a ``--durations`` log and rewrite the list (temporary file, then rename)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log", help="output of pytest --durations=0 (or --durations=N with N large enough)")
    parser.add_argument("--threshold", type=float, default=1.0, help="seconds (default 1.0)")
    args = parser.parse_args(argv)
    names = slow_functions(Path(args.log).read_text(), args.threshold)
    if not names:
        print(f"slow_tests: no durations >= {args.threshold} s in {args.log}", file=sys.stderr)
        return 2
    text = (f"# tests with a phase >= {args.threshold:g} s in a full run (tools/slow_tests.py); "
            "the slow marker is added by tests/conftest.py\n" + "\n".join(names) + "\n")
    tmp = LIST.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(LIST)
    print(f"slow_tests: {len(names)} test functions -> {LIST.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
