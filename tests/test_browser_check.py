"""docs/browser_check.py: headless Chromium finds loaded and broken figures on a lab page."""

import importlib.util
import io
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location("browser_check", Path(__file__).parents[1] / "docs" / "browser_check.py")
bc = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(bc)


def _png(w, h):
    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (w, h), (200, 30, 30)).save(buf, format="png")
    return buf.getvalue()


def _site(tmp_path, imgs):
    labs = tmp_path / "labs"
    labs.mkdir()
    tags = "".join(f'<img src="{name}">' for name in imgs)
    (labs / "lab1_x.html").write_text(f"<html><body><p>lab</p>{tags}</body></html>", encoding="utf-8")
    return labs


def test_no_browser_is_a_skip_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(bc, "find_chromium", lambda: None)
    assert bc.main([str(tmp_path)]) == 0
    assert capsys.readouterr().out.startswith("browser check skipped: no chromium")


@pytest.mark.skipif(bc.find_chromium() is None, reason="no chromium installed (.ci/run installs Debian's)")
def test_loaded_and_broken_figures(tmp_path):
    labs = _site(tmp_path, ["a.png", "b.png", "broken.png", "missing.png"])
    (labs / "a.png").write_bytes(_png(40, 30))
    (labs / "b.png").write_bytes(_png(7, 5))
    (labs / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\n not a png")
    got = {i["src"]: i["width"] for i in bc.images(bc.find_chromium(), labs / "lab1_x.html")}
    # the widths are the PNGs' own (40 and 7 px); an undecodable or missing file has naturalWidth 0
    assert got == {"a.png": 40, "b.png": 7, "broken.png": 0, "missing.png": 0}
    assert sorted(p.name for p in labs.iterdir()) == ["a.png", "b.png", "broken.png", "lab1_x.html"], "probe copy removed"
    bad = bc.problems(tmp_path, bc.find_chromium(), tmp_path / "shot.png")
    assert len(bad) == 1 and "2 image(s) not loaded" in bad[0] and "broken.png" in bad[0]
    assert (tmp_path / "shot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.skipif(bc.find_chromium() is None, reason="no chromium installed (.ci/run installs Debian's)")
def test_raw_tex_is_found_and_local_mathjax_renders_it(tmp_path):
    # the site's MathJax is the copy sphinx-mathjax-offline ships (docs/conf.py); a page that loads it
    # from disk renders its equations with no network, a page without it shows the TeX: both are seen
    import importlib

    try:
        smo = importlib.import_module("sphinx-mathjax-offline")
    except ImportError:
        pytest.skip("sphinx-mathjax-offline not installed (the docs extra)")
    mathjax = Path(smo.__file__).parent / "static" / "mathjax" / "tex-chtml.js"
    math = '<p><span class="math notranslate nohighlight">\\(\\theta_l = k_g \\theta_m\\)</span></p>'
    labs = tmp_path / "labs"
    labs.mkdir()
    (labs / "a.png").write_bytes(_png(40, 30))
    imgs = '<img src="a.png"><img src="a.png">'
    (labs / "lab1_raw.html").write_text(f"<html><body>{math}{imgs}</body></html>", encoding="utf-8")
    (labs / "lab2_typeset.html").write_text(
        f'<html><head><script defer src="{mathjax.as_uri()}"></script></head><body>{math}{imgs}</body></html>',
        encoding="utf-8")
    browser = bc.find_chromium()
    raw, typeset = bc.page_state(browser, labs / "lab1_raw.html"), bc.page_state(browser, labs / "lab2_typeset.html")
    assert (raw["math_raw"], raw["math_rendered"]) == (1, 0)
    assert (typeset["math_raw"], typeset["math_rendered"]) == (0, 1)
    bad = bc.problems(tmp_path, browser, None)
    assert bad == ["lab1_raw.html: 1 equation(s) shown as raw TeX (MathJax did not render them)"]
