"""The teaching labs: committed without outputs, as ``notebooks/make_labs.py`` writes them, and
each one executes top to bottom in a fresh kernel (quick mode, ``GTSCTL_LAB_QUICK=1``)."""

import os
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


def test_six_labs():
    assert [p.stem[:4] for p in LABS] == ["lab1", "lab2", "lab3", "lab4", "lab5", "lab6"]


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
    """No model code in a lab: no def of a right-hand side, dead zone or friction law."""
    src = "\n".join(c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code")
    assert "def " not in src, f"{path.name} defines a function; model code belongs in gtsctl"


@pytest.mark.notebook
@pytest.mark.parametrize("path", LABS, ids=lambda p: p.stem)
def test_lab_executes(path, monkeypatch):
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    monkeypatch.setenv("GTSCTL_LAB_QUICK", "1")
    # the kernel imports this checkout, not whichever gtsctl is installed
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    figures = [o for o in outputs if "image/png" in o.get("data", {})]
    widgets = [o for o in outputs if "application/vnd.jupyter.widget-view+json" in o.get("data", {})]
    assert figures, f"{path.name} shows no figure"
    assert widgets, f"{path.name} has no interactive control"
    # the exercises run and, left unanswered, say 'not yet' with a hint
    verdicts = [o["data"]["text/plain"] for o in outputs if "not yet:" in o.get("data", {}).get("text/plain", "")]
    assert verdicts and all("Hint:" in v for v in verdicts)
