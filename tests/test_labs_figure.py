"""The explorers' figures in a real notebook kernel: each figure shows once, where it is made.

Issue 19: an explorer built its figure under ``plt.ioff()``, which left the inline backend
non-interactive when the explorer made the notebook's first figure (later ``plt`` figures
were lost), and a figure of pyplot's was shown again under every later ``plt`` figure.
The notebook below is executed by nbclient, as ``tests/test_labs_notebooks.py`` executes
the labs, and each cell's pictures are told apart by their pixel size.
"""

import base64
import os
import struct
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")

ROOT = Path(__file__).resolve().parents[1]

CELLS = [
    # the explorer makes the notebook's first figure (8 x 4 in at 80 dpi times Explorer.scale = 2:
    # 1280 x 640 pixels)
    "import matplotlib.pyplot as plt\nfrom gtsctl.labs.explore import BacklashExplorer\n"
    "ex = BacklashExplorer()\nex.widget()",
    # a plt figure after it: 3 x 2 in at 50 dpi, 150 x 100 pixels
    "fig, ax = plt.subplots(figsize=(3, 2), dpi=50)\nax.plot([0, 1], [0, 1]);",
    # the explorer's figure displayed on purpose, then the slider moved from code
    "ex.fig",
    "ex.set(rho=5.0)",
    # one more plt figure: 2 x 2 in at 50 dpi
    "plt.figure(figsize=(2, 2), dpi=50)\nplt.plot([0, 1]);",
]


def _png_size(data: str) -> tuple[int, int]:
    raw = base64.b64decode(data)
    return struct.unpack(">II", raw[16:24])  # the IHDR chunk: width, height


def _which(width: int, height: int) -> str:
    for name, (w, h) in {"explorer": (1280, 640), "3x2": (150, 100), "2x2": (100, 100)}.items():
        if 0.8 * w <= width <= 1.1 * w and 0.8 * h <= height <= 1.1 * h:
            return name
    return f"{width}x{height} pixels"


@pytest.mark.notebook
def test_figures_show_once_after_an_explorer(monkeypatch):
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(src) for src in CELLS]
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3").execute()
    errors = [o for c in nb.cells for o in c.outputs if o.output_type == "error"]
    assert not errors, errors
    # the inline backend crops to a tight box: a few pixels off the nominal size
    pictures = [[_which(*_png_size(o["data"]["image/png"])) for o in c.outputs if "image/png" in o.get("data", {})]
                for c in nb.cells]
    assert pictures[0] == [], "the widget cell shows the widget, not a static figure"
    assert pictures[1] == ["3x2"], "the plt figure after an explorer shows, once, and alone"
    assert pictures[2] == ["explorer"], "ex.fig shows the explorer's figure once"
    assert pictures[3] == [], "moving the widget's slider adds no static copy"
    assert pictures[4] == ["2x2"], "a later plt figure does not bring the explorer's back"
    assert "BacklashExplorer(rho=5" in nb.cells[3].outputs[0]["data"]["text/plain"]
