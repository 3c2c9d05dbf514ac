"""The teaching labs: committed without outputs, as ``notebooks/make_labs.py`` writes them, and
each one executes top to bottom in a fresh kernel (quick mode, ``GTSCTL_LAB_QUICK=1``)."""

import os
import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")

ROOT = Path(__file__).resolve().parents[1]
LABS = sorted((ROOT / "notebooks").glob("lab*.ipynb"))


def _make_labs():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_labs", ROOT / "notebooks" / "make_labs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_seven_labs():
    assert [p.stem[:4] for p in LABS] == ["lab1", "lab2", "lab3", "lab4", "lab5", "lab6", "lab7"]


@pytest.mark.parametrize("path", LABS, ids=lambda p: p.stem)
def test_committed_without_outputs_and_as_generated(path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name}: outputs committed"
    generated = _make_labs().notebook(_make_labs().LABS[path.stem])
    assert [c.source for c in nb.cells] == [c.source for c in generated.cells], \
        f"{path.name} differs from notebooks/make_labs.py: run python notebooks/make_labs.py"


@pytest.mark.parametrize("path", LABS, ids=lambda p: p.stem)
def test_lab_uses_the_library_only(path):
    """No model code in a lab: no def of a right-hand side, dead zone or friction law.

    The one exception (issue 19 item 4) is a code task: a cell that starts with
    ``# Exercise N (complete the code)``, defines its functions with a body the learner
    completes (a line marked ``None  # your code``) and hands each to a check of
    ``gtsctl.labs.checks`` in the same cell.
    """
    cells = [c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]
    for src in cells:
        if "def " not in src:
            continue
        assert TASK.match(src), f"{path.name} defines a function outside a code task; model code belongs in gtsctl"
        assert "None  # your code" in src, f"{path.name}: a code task whose body is already written"
        for name in re.findall(r"^def (\w+)\(", src, re.M):
            assert re.search(rf"^checks\.check_\w+\({name}\b", src, re.M), f"{path.name}: {name} is not checked"
        assert not re.findall(r"^[ \t]+def ", src, re.M), f"{path.name}: a nested def in a code task"


#: the first line of a code task's cell
TASK = re.compile(r"# Exercise \d+ \(complete the code\)")


@pytest.mark.parametrize("path", LABS, ids=lambda p: p.stem)
def test_every_lab_has_a_code_task(path):
    """Issue 19 item 4: each lab has at least one "complete this code" task that a check runs."""
    cells = [c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]
    tasks = [src for src in cells if TASK.match(src) and "None  # your code" in src and "def " in src]
    assert tasks, f"{path.name} has no code task"


@pytest.mark.parametrize("path", LABS, ids=lambda p: p.stem)
def test_lab_states_objectives_and_ends_with_a_summary(path):
    """Issue 19 item 5: objectives, prerequisites and time first, a summary last; no developer text."""
    cells = nbformat.read(path, as_version=4).cells
    first = cells[0].source
    for part in ("**Objectives.**", "**Prerequisites.**", "**Time.** About"):
        assert part in first, f"{path.name}: the first cell has no {part}"
    assert cells[-1].cell_type == "markdown" and cells[-1].source.startswith("## Summary"), path.name
    text = "\n".join(c.source for c in cells)
    for developer in ("GTSCTL_LAB_QUICK", "test suite", "benchmarks/", "lab_latency"):
        assert developer not in text, f"{path.name}: developer text {developer!r} in a student cell"
    md = "\n".join(c.source for c in cells if c.cell_type == "markdown")
    # the math is LaTeX: a backslash lost to a Python escape (\t in \tau) shows as a tab
    assert "\t" not in md and not any(c.source.startswith("\\") for c in cells), path.name
    bare = re.findall(r"(?<!\[)erratum E\d+(?!\]\()", md)
    assert not bare, f"{path.name}: erratum codes without a link to docs/errata.md: {bare}"


@pytest.mark.parametrize("path", LABS, ids=lambda p: p.stem)
def test_no_answer_before_its_exercise(path):
    """Issue 19 item 3: a check cell comes before any cell that prints what it asks.

    The printed answers the issue found, by the call that printed them: an exercise on the
    same quantity must come first (or use other parameters, as lab 1's exercises 3-4 and
    lab 6's exercise 1 do).
    """
    revealing = {"check_relative_degree": "fl.relative_degree", "check_place_repeated": "ct.place(",
                 "check_exact_switch_count": 'engine="ivp"', "check_gap_eigenvalues": "gap_vs_contact(",
                 "check_cycle_exists": "simulate_pid_loop(loop", "check_df_fails": 'friction="stribeck"',
                 "check_zero_error_plant": "gtsctl.simulate(plant", "check_planned_motion": "PlanExplorer(",
                 "check_better_design": "rig.run_batch("}
    src = [c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]
    for check, reveal in revealing.items():
        asked = [i for i, c in enumerate(src) if f"checks.{check}(" in c]
        shown = [i for i, c in enumerate(src) if reveal in c]
        if asked and shown:
            assert asked[0] < shown[0], f"{path.name}: {check} is asked after the cell that answers it"


def test_solutions_fill_every_exercise(tmp_path):
    mod = _make_labs()
    paths = mod.write(tmp_path, solutions=True)
    assert [p.name for p in paths] == [p.name for p in LABS]
    for path in paths:
        src = "\n".join(c.source for c in nbformat.read(path, as_version=4).cells)
        assert "= None" not in src.replace("is None", ""), f"{path.name}: an exercise without its answer"
        # one answer at least per check (a code task may have several lines to complete)
        assert len(mod.SOLUTIONS[path.stem]) >= src.count("checks.check_") > 0, path.name
    assert mod.main(["--solutions", str(tmp_path / "key")]) == 0 and len(list((tmp_path / "key").glob("*.ipynb"))) == len(LABS)
    with pytest.raises(SystemExit):
        mod.main(["--solutions", str(ROOT / "notebooks")])


def _execute(path, monkeypatch):
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    monkeypatch.setenv("GTSCTL_LAB_QUICK", "1")
    # the kernel imports this checkout, not whichever gtsctl is installed
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(ROOT / "notebooks")}}).execute()
    return nb


@pytest.mark.notebook
@pytest.mark.parametrize("name", [p.stem for p in LABS])
def test_instructors_set_answers_right(name, tmp_path, monkeypatch):
    """Issue 19 item 6: the instructor's set executes and every check in it says right."""
    mod = _make_labs()
    path = tmp_path / f"{name}.ipynb"
    nbformat.write(mod.notebook(mod.LABS[name], mod.SOLUTIONS[name]), path)
    nb = _execute(path, monkeypatch)
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    verdicts = [o["data"]["text/plain"] for o in outputs
                if o.get("data", {}).get("text/plain", "").startswith(("right:", "not yet:"))]
    asked = sum(c.source.count("checks.check_") for c in nb.cells if c.cell_type == "code")
    assert len(verdicts) == asked, verdicts
    assert all(v.startswith("right:") for v in verdicts), [v for v in verdicts if not v.startswith("right:")]


@pytest.mark.notebook
@pytest.mark.parametrize("path", LABS, ids=lambda p: p.stem)
def test_lab_executes(path, monkeypatch):
    nb = _execute(path, monkeypatch)
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    figures = [o for o in outputs if "image/png" in o.get("data", {})]
    widgets = [o for o in outputs if "application/vnd.jupyter.widget-view+json" in o.get("data", {})]
    assert figures, f"{path.name} shows no figure"
    assert widgets, f"{path.name} has no interactive control"
    # the exercises run and, left unanswered, say 'not yet' with a hint
    verdicts = [o["data"]["text/plain"] for o in outputs if "not yet:" in o.get("data", {}).get("text/plain", "")]
    assert verdicts and all("Hint:" in v for v in verdicts)
