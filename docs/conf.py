"""Sphinx configuration of the gtsctl documentation site.

Every ``docs/*.md`` is a design note and is listed by the glob of ``index.md``'s "Design
notes"; the labs are listed, with short titles, by ``docs/teaching/index.md``; the API pages
are under ``docs/reference/``.

Build:  pip install -e '.[docs]' && sphinx-build -W -b html docs docs/_build/html

The labs are copied from ``notebooks/`` into ``docs/labs/`` (not committed) and executed by
myst-nb at build time, in quick mode (``GTSCTL_LAB_QUICK=1``) unless ``GTSCTL_DOCS_FULL=1``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE / "_ext"))

if os.environ.get("GTSCTL_DOCS_FULL", "") in ("", "0"):
    os.environ.setdefault("GTSCTL_LAB_QUICK", "1")
os.environ.setdefault("MPLBACKEND", "module://matplotlib_inline.backend_inline")

# the labs live in notebooks/ (where Jupyter users open them); Sphinx needs them under docs/
_labs = HERE / "labs"
_labs.mkdir(exist_ok=True)
# a lab links the errata as ../docs/errata.md (from notebooks/); on the site the page is ../errata
# (a markdown link, resolved by myst) and ../errata.html (the checks' HTML output, in the kernel)
os.environ.setdefault("GTSCTL_ERRATA_LINK", "../errata.html")
for nb in sorted((ROOT / "notebooks").glob("lab*.ipynb")):
    target = _labs / nb.name
    text = nb.read_text(encoding="utf-8").replace("](../docs/errata.md)", "](../errata.md)")
    if not target.exists() or target.read_text(encoding="utf-8") != text:
        target.write_text(text, encoding="utf-8")

project = "gtsctl"
author = "gtsctl developers"
copyright = "2026, gtsctl developers"
import gtsctl  # noqa: E402

release = version = gtsctl.__version__

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    # MathJax 3.2.2 served from the site's _static/mathjax (no CDN): equations render offline
    "sphinx-mathjax-offline",
    "numpydoc",
    "plaintext_docstrings",
]
# a numpydoc References section whose citations are used by the classes of the module (their
# own docstrings) is "not referenced" in the module's page: not a defect of the text
suppress_warnings = ["ref.citation"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints"]
# the scientific Python sites' theme (numpy, scipy, pandas, pvlib); its fonts and icons are its own files
html_theme = "pydata_sphinx_theme"
html_static_path: list[str] = []
html_title = f"gtsctl {release}"
html_theme_options = {
    "navigation_depth": 2,
    # the top bar: Labs, the first design notes, then a "More" menu (the labs' long titles are
    # short in the Labs page's toctree and in the left sidebar)
    "header_links_before_dropdown": 4,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": [],
}

# API reference: autosummary pages from the docstrings, numpydoc sections
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_validation_checks: set[str] = set()

# labs: executed at build time, outputs rendered (figures as PNG)
nb_execution_mode = "force"
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
nb_output_stderr = "remove"  # numba / matplotlib chatter is not part of a lab
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
