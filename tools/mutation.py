"""Mutation testing of the model and design layers: how many injected bugs the suite catches.

mutmut (https://mutmut.readthedocs.io) rewrites one operator, constant or argument at a
time in the modules of ``[tool.mutmut] only_mutate`` (pyproject.toml) and runs the tests
that reach the mutated function.  A mutant is *killed* when a test fails, *survives*
when every test passes.  The run uses the plain-Python kernels: the mutation venv has no
numba, so no mutant pays a compile (the engine tests fall back to the scipy back end and
are not in the selection; see pyproject.toml).

Usage (from the repository root; the first run makes the venv, ~1 min)::

    python tools/mutation.py                 # run, then print the table and the survivors
    python tools/mutation.py --report-only   # the table of the last run
    python tools/mutation.py --only 'gtsctl.models.loop*'   # one module's mutants only

The score is killed / (mutants - equivalent).  An *equivalent* mutant changes no result
(e.g. ``sigma'(-x)`` for ``sigma'(x)``: the logistic's derivative is even); each is listed
in ``tools/mutation_equivalent.toml`` with the reason, matched by module, function and the
mutated line, so the list survives mutmut's renumbering.  A survivor that is neither
killed nor listed there is a missing test: the script lists it and exits 1 when the score
is below :data:`GOAL`.
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".venv-mutation"
EQUIVALENT = ROOT / "tools" / "mutation_equivalent.toml"
GOAL = 0.90
"""Share of non-equivalent mutants the suite must kill (issue 22)."""
MUTMUT = "mutmut==3.10.0"
TEST_PACKAGES = ["pytest>=7", "pytest-timeout>=2.2", "hypothesis>=6", "sympy>=1.12"]


def venv_python() -> Path:
    """The mutation venv's python: the project without numba, mutmut and the test tools."""
    python = VENV / "bin" / "python"
    if not python.exists():
        print(f"mutation: creating {VENV} (the project without numba, {MUTMUT})", flush=True)
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        pip = [str(python), "-m", "pip", "install", "-q"]
        subprocess.run(pip + [MUTMUT, *TEST_PACKAGES], check=True)
        subprocess.run(pip + ["-e", str(ROOT)], check=True)
    return python


def mutmut(python: Path, *args: str, capture: bool = True) -> str:
    """Run ``mutmut ARGS`` in the repository root with the venv's interpreter."""
    exe = python.parent / "mutmut"
    done = subprocess.run([str(exe), *args], cwd=ROOT, text=True, check=False,
                          stdout=subprocess.PIPE if capture else None, stderr=subprocess.STDOUT if capture else None)
    if done.returncode not in (0, 1) and capture:
        sys.exit(f"mutation: mutmut {' '.join(args)} failed ({done.returncode}): {done.stdout[-500:]}")
    return done.stdout or ""


def statuses(python: Path) -> dict[str, str]:
    """Mutant name -> status ('killed', 'survived', 'timeout', ...) of the last run."""
    out = mutmut(python, "results", "--all", "true")
    found = {}
    for line in out.splitlines():
        m = re.match(r"\s*([\w.]+__mutmut_\d+): (.+)$", line)
        if m:
            found[m.group(1)] = m.group(2).strip()
    return found


def split_name(name: str) -> tuple[str, str]:
    """'gtsctl.models.backlash.x_dead_zone_slope__mutmut_3' -> ('gtsctl.models.backlash', 'dead_zone_slope')."""
    module, _, rest = name.rpartition(".")
    function = re.sub(r"__mutmut_\d+$", "", rest)
    function = re.sub(r"^x_", "", function)   # a function; methods are 'xǁClassǁmethod'
    return module, function.replace("ǁ", ".").lstrip("x.")


def mutated_line(python: Path, name: str) -> str:
    """The mutant's new line (the first '+' line of ``mutmut show``), stripped."""
    for line in mutmut(python, "show", name).splitlines():
        if line.startswith("+") and not line.startswith("+++"):
            return line[1:].strip()
    return ""


def load_equivalent() -> list[dict]:
    """The listed equivalent mutants (module, function, mutated line, reason)."""
    if not EQUIVALENT.exists():
        return []
    return tomllib.loads(EQUIVALENT.read_text())["equivalent"]


def report(python: Path) -> int:
    """Print the per-module table and the unexplained survivors; 0 if the goal is met."""
    found = statuses(python)
    if not found:
        print("mutation: no results (run without --report-only first)")
        return 1
    listed = load_equivalent()
    table = collections.defaultdict(collections.Counter)
    missing, used = [], set()
    for name, status in sorted(found.items()):
        module, function = split_name(name)
        row = table[module]
        row["mutants"] += 1
        if status == "killed" or status == "timeout":   # a timeout is a mutant the tests stopped
            row["killed"] += 1
            continue
        if status != "survived":
            row[status] += 1
            missing.append((name, status, ""))
            continue
        line = mutated_line(python, name)
        match = next((i for i, e in enumerate(listed) if e["module"] == module and e["function"] == function
                      and e["mutated"] == line), None)
        if match is None:
            row["survived"] += 1
            missing.append((name, status, line))
        else:
            row["equivalent"] += 1
            used.add(match)
    total = collections.Counter()
    print(f"{'module':36s} {'mutants':>8s} {'killed':>7s} {'equiv.':>7s} {'survived':>9s} {'score':>7s}")
    for module, row in sorted(table.items()):
        total.update(row)
        print(_row(module, row))
    print(_row("all", total))
    for name, status, line in missing:
        print(f"  {status}: {name}  ->  {line}")
    for i, e in enumerate(listed):
        if i not in used:
            print(f"  stale entry in {EQUIVALENT.name}: {e['module']}.{e['function']}: {e['mutated']}")
    score = _score(total)
    print(f"mutation score {score:.1%} (goal {GOAL:.0%})")
    return 0 if score >= GOAL else 1


def _score(row) -> float:
    counted = row["mutants"] - row["equivalent"]
    return row["killed"] / counted if counted else 1.0


def _row(module: str, row) -> str:
    return (f"{module:36s} {row['mutants']:8d} {row['killed']:7d} {row['equivalent']:7d} "
            f"{row['mutants'] - row['killed'] - row['equivalent']:9d} {_score(row):7.1%}")


def main(argv=None) -> int:
    """Run mutmut (unless ``--report-only``) and report the score."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--report-only", action="store_true", help="only print the last run's table")
    parser.add_argument("--only", action="append", default=[], metavar="PATTERN",
                        help="mutants to run, by name pattern (repeat), e.g. 'gtsctl.models.loop*'; default all")
    parser.add_argument("--jobs", type=int, default=max(1, (os.cpu_count() or 2) - 1),
                        help="parallel mutant runs (default: cores - 1)")
    args = parser.parse_args(argv)
    python = venv_python()
    if not args.report_only:
        mutmut(python, "run", "--max-children", str(args.jobs), *args.only, capture=False)
    return report(python)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("mutation: interrupted", file=sys.stderr)
        sys.exit(130)
