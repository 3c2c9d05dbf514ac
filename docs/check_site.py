"""Check the built site: every lab page shows its figures, and the API and notes pages exist.

Run:  python docs/check_site.py docs/_build/html

First reads the HTML: there is one ``labs/lab*.html`` per lab of ``notebooks/``, and each must embed at least ``MIN_FIGURES`` PNG
images whose files exist in the build (myst-nb writes the figures of the executed cells as
files), and no cell may show a Python traceback.  Then ``docs/browser_check.py`` opens the
lab pages in headless Chromium, checks that every figure loaded (``naturalWidth`` > 0) and
writes a screenshot of lab 3 beside the site (``docs/_build/lab3_screenshot.png``; a copy is
``docs/figures/lab3_screenshot.png``); without Chromium it prints a skip line.  Exit status 1
with one line per problem.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

MIN_FIGURES = 2
#: the labs that exist: one page each
LABS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("lab*.ipynb"))
PAGES = ("index.html", "reference/api.html", "reference/api/gtsctl.sweep.html", "errata.html", "events.html", "fastpath.html")


def problems(site: Path) -> list[str]:
    out = []
    for name in PAGES:
        if not (site / name).is_file():
            out.append(f"{name}: missing")
    labs = sorted((site / "labs").glob("lab*.html"))
    expected = [nb.stem for nb in LABS]
    if [page.stem for page in labs] != expected:
        out.append(f"labs/: {len(labs)} lab pages, expected {len(expected)} ({', '.join(expected)})")
    for page in labs:
        html = page.read_text(encoding="utf-8")
        srcs = re.findall(r'<img[^>]+src="([^"]+\.png)"', html)
        found = [s for s in srcs if (page.parent / s).is_file()]
        if len(found) < MIN_FIGURES:
            out.append(f"{page.name}: {len(found)} figure(s) found of {len(srcs)} <img> tags, expected >= {MIN_FIGURES}")
        if "Traceback (most recent call last)" in html:
            out.append(f"{page.name}: a cell raised")
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    site = Path(argv[0] if argv else "docs/_build/html")
    bad = problems(site)
    for line in bad:
        print(line)
    if bad:
        return 1
    print(f"site ok: {site}")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import browser_check

    return browser_check.main([str(site), "--screenshot", str(site.parent / "lab3_screenshot.png")])


if __name__ == "__main__":
    raise SystemExit(main())
