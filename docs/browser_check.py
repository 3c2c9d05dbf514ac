"""Open the built lab pages in headless Chromium: every figure image must have loaded, every equation rendered.

Run:  python docs/browser_check.py docs/_build/html [--screenshot docs/_build/lab3_screenshot.png]

For each ``labs/lab*.html`` a copy beside it (same folder, so the figures' relative paths hold)
gets a script that, on the page's load event, writes each ``<img>``'s ``naturalWidth`` into the
DOM; ``chromium --headless --dump-dom`` prints that DOM and the check reads it.  A figure that
the browser could not decode or find has ``naturalWidth`` 0.  On a page with MathJax the
script waits for its typesetting (``MathJax.startup.promise``); in the same dump the check counts the
equations MathJax rendered (``mjx-container``) and Sphinx's math elements (``.math``) still showing
raw TeX (``\\(``, ``\\[``): the site serves MathJax itself (``sphinx-mathjax-offline``), so
without a network an equation that shows as TeX is a defect.  Every lab page must show at
least ``MIN_FIGURES`` images, all of them loaded, and no raw TeX; then one page is
photographed (``--screenshot``).  Exit 0 when all is well, 1 with one line per problem, and 0 with a line
``browser check skipped: ...`` when no Chromium is installed (``.ci/run`` installs Debian's).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MIN_FIGURES = 2
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--virtual-time-budget=15000")
CANDIDATES = ("/usr/bin/chromium", "chromium", "chromium-browser")
MARK = "gtsctl-image-check"
PROBE = f"""<script>
window.addEventListener("load", function () {{
  function report() {{
    var imgs = Array.prototype.map.call(document.images, function (im) {{
      return {{src: im.getAttribute("src"), width: im.naturalWidth, complete: im.complete}};
    }});
    var pre = document.createElement("pre");
    pre.id = "{MARK}";
    pre.textContent = JSON.stringify(imgs);
    document.body.appendChild(pre);
  }}
  // MathJax typesets after the load event: report when it is done (its startup promise)
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {{
    MathJax.startup.promise.then(report, report);
  }} else {{
    report();
  }}
}});
</script>
"""
#: a Sphinx math element (``<span class="math ...">`` or ``<div class="math ...">``) whose content
#: still starts with the TeX delimiter: MathJax did not replace it with an ``mjx-container``
RAW_MATH = re.compile(r'<(?:span|div)[^>]*class="math\b[^"]*"[^>]*>\s*\\[(\[]')


def find_chromium() -> str | None:
    """The Chromium executable, or None."""
    for name in CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def _run(browser: str, args: list[str], timeout: float = 120.0) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="gtsctl-chromium-") as profile:
        return subprocess.run([browser, *FLAGS, f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=timeout)


def images(browser: str, page: Path) -> list[dict]:
    """``[{src, width, complete}]`` of every ``<img>`` of ``page`` as Chromium loaded it."""
    return page_state(browser, page)["images"]


def page_state(browser: str, page: Path) -> dict:
    """``page`` as Chromium showed it: ``images`` (see :func:`images`), ``math_rendered`` (equations
    MathJax typeset) and ``math_raw`` (Sphinx math elements still showing TeX)."""
    html = page.read_text(encoding="utf-8")
    probe = page.with_name(f"_browser_check_{page.name}")
    probe.write_text(html.replace("</body>", PROBE + "</body>", 1), encoding="utf-8")
    try:
        done = _run(browser, ["--dump-dom", probe.resolve().as_uri()])
    finally:
        probe.unlink()
    # (a theme may add attributes to a <pre>: pydata-sphinx-theme adds tabindex)
    found = re.search(rf'<pre id="{MARK}"[^>]*>(.*?)</pre>', done.stdout, re.S)
    if not found:
        raise RuntimeError(f"{page.name}: no result from chromium (exit {done.returncode}): "
                           f"{done.stderr.strip().splitlines()[-1:] or ''}")
    imgs = json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&").replace("&lt;", "<")
                      .replace("&gt;", ">"))
    return {"images": imgs, "math_rendered": done.stdout.count("<mjx-container"),
            "math_raw": len(RAW_MATH.findall(done.stdout))}


def screenshot(browser: str, page: Path, out: Path, size: tuple[int, int] = (1200, 2600)) -> None:
    """A PNG of ``page`` at ``size`` (width, height) in pixels."""
    out.parent.mkdir(parents=True, exist_ok=True)
    done = _run(browser, [f"--screenshot={out.resolve()}", f"--window-size={size[0]},{size[1]}",
                          page.resolve().as_uri()])
    if not out.is_file():
        raise RuntimeError(f"screenshot of {page.name} not written (exit {done.returncode})")


def problems(site: Path, browser: str, shot: Path | None, shot_page: str = "lab3_hybrid_switching.html") -> list[str]:
    out = []
    labs = sorted(p for p in (site / "labs").glob("lab*.html"))
    if not labs:
        return [f"{site / 'labs'}: no lab pages"]
    for page in labs:
        try:
            state = page_state(browser, page)
        except (RuntimeError, subprocess.TimeoutExpired) as exc:
            out.append(str(exc).splitlines()[0])
            continue
        imgs = state["images"]
        if state["math_raw"]:
            out.append(f"{page.name}: {state['math_raw']} equation(s) shown as raw TeX (MathJax did not render them)")
        loaded = [i for i in imgs if i["complete"] and i["width"] > 0]
        broken = [i["src"] for i in imgs if not (i["complete"] and i["width"] > 0)]
        if broken:
            out.append(f"{page.name}: {len(broken)} image(s) not loaded in the browser: {broken[:3]}")
        if len(loaded) < MIN_FIGURES:
            out.append(f"{page.name}: {len(loaded)} figure(s) loaded in the browser, expected >= {MIN_FIGURES}")
        else:
            print(f"browser: {page.name}: {len(loaded)} of {len(imgs)} images loaded, "
                  f"{state['math_rendered']} equations rendered", flush=True)
    if shot is not None:
        page = site / "labs" / shot_page
        try:
            screenshot(browser, page if page.is_file() else labs[0], shot)
            print(f"browser: screenshot {shot}")
        except (RuntimeError, subprocess.TimeoutExpired) as exc:
            out.append(str(exc).splitlines()[0])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("site", nargs="?", default="docs/_build/html")
    ap.add_argument("--screenshot", default=None, help="PNG of a rendered lab (lab 3) to write")
    args = ap.parse_args(argv)
    browser = find_chromium()
    if browser is None:
        print("browser check skipped: no chromium installed (.ci/run installs Debian's as root)")
        return 0
    t0 = time.perf_counter()
    bad = problems(Path(args.site), browser, Path(args.screenshot) if args.screenshot else None)
    for line in bad:
        print(line)
    print(f"browser check {'failed' if bad else 'ok'} in {time.perf_counter() - t0:.1f} s ({browser})")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
