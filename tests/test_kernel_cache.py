"""gtsctl's kernel cache: keyed on what the code means, outside the package, announced.

The end-to-end cases run fresh processes that compile one small kernel
(``friction.switching_speed``) through the same :func:`kernel_cache.anchor` and
:func:`kernel_cache.graph_key` the engine uses, and read numba's own cache counters:
a miss is a compilation, a hit a load from disk.  Its value is checked against the hand
derivation v_sw = (a1 - a2) / (b2 - b1) = (1.5 - 0.5567) / (0.1 + 2.2) = 0.41013 rad/s
(Table 1, README).
"""

from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import gtsctl
from gtsctl.models import friction
from gtsctl.simulation import kernel_cache

pytest.importorskip("numba")

PACKAGE = Path(gtsctl.__file__).resolve().parent

_SCRIPT = """
import json, types, numba
from gtsctl.simulation import kernel_cache
from gtsctl.models import friction
fn = friction.switching_speed
key = kernel_cache.graph_key([fn])
copy = types.FunctionType(fn.__code__, dict(fn.__globals__), fn.__name__)
copy.__qualname__ = fn.__qualname__ + "_" + key
anchored = kernel_cache.anchor({id(fn): copy}, [fn], key, "test")
d = numba.njit(cache=True)(copy)
v = d(1.5, -2.2, 0.5567, 0.1)
import gtsctl
print(json.dumps({"package": gtsctl.__file__, "value": v, "key": key, "anchored": anchored, "file": copy.__code__.co_filename,
                  "hits": sum(d.stats.cache_hits.values()), "misses": sum(d.stats.cache_misses.values())}))
"""


def _run(pythonpath: Path, env_extra: dict) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", kernel_cache.CACHE_ENV)}
    env.update(env_extra, PYTHONPATH=str(pythonpath))
    proc = subprocess.run([sys.executable, "-c", _SCRIPT], env=env, capture_output=True, text=True, timeout=300,
                          cwd=pythonpath.parent)  # not the checkout: its gtsctl/ would come first on sys.path
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture
def package_copy(tmp_path):
    """A copy of the gtsctl sources to edit (the installed one is never touched)."""
    dest = tmp_path / "src"
    shutil.copytree(PACKAGE, dest / "gtsctl", ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def test_a_docstring_edit_recompiles_nothing_and_a_code_edit_does(package_copy, tmp_path):
    env = {kernel_cache.CACHE_ENV: str(tmp_path / "cache")}
    first = _run(package_copy, env)
    assert first["package"].startswith(str(package_copy))
    assert first["value"] == pytest.approx(0.9433 / 2.3, rel=1e-12)
    assert (first["misses"], first["hits"]) == (1, 0)
    assert first["file"].startswith(str(tmp_path / "cache"))
    assert (_run(package_copy, env)["hits"], _run(package_copy, env)["misses"]) == (1, 0)

    src = package_copy / "gtsctl" / "models" / "friction.py"
    text = src.read_text()
    head, sep, rest = text.partition("def switching_speed(")
    doc_start = rest.index('"""') + 3
    edited = head + "\n\n# two blank lines and a comment move every line\n" + sep + rest[:doc_start] + \
        "Edited docstring. " + rest[doc_start:]
    src.write_text(edited)
    again = _run(package_copy, env)
    assert again["key"] == first["key"] and (again["hits"], again["misses"]) == (1, 0)

    body = rest.index("\n    return ", doc_start) + len("\n    ")
    src.write_text(head + sep + rest[:body] + "a1 = a1 + 0.0\n    " + rest[body:])  # same value, other code
    changed = _run(package_copy, env)
    assert changed["key"] != first["key"] and changed["misses"] == 1
    assert changed["value"] == pytest.approx(first["value"], rel=1e-15)


def _mount_tmpfs(path: Path, options: str) -> None:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("needs root to mount a read-only tmpfs (permissions do not stop root)")
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")


def test_a_read_only_package_folder_still_caches(tmp_path):
    """An install whose package folder is read-only (a system site-packages, an image):
    the kernels cache in the user's cache folder, and the second process loads them."""
    site = tmp_path / "site"
    site.mkdir()
    _mount_tmpfs(site, "size=64m")
    try:
        shutil.copytree(PACKAGE, site / "gtsctl", ignore=shutil.ignore_patterns("__pycache__"))
        subprocess.run(["mount", "-o", "remount,ro", str(site)], check=True)
        with pytest.raises(OSError):
            (site / "gtsctl" / "probe").write_text("x")
        env = {"XDG_CACHE_HOME": str(tmp_path / "user-cache"), "PYTHONDONTWRITEBYTECODE": "1"}
        first, second = _run(site, env), _run(site, env)
    finally:
        subprocess.run(["umount", str(site)], check=False)
    assert first["package"].startswith(str(site)) and first["anchored"] and first["file"].startswith(str(tmp_path / "user-cache" / "gtsctl"))
    assert (first["misses"], second["hits"], second["misses"]) == (1, 1, 0)
    assert first["value"] == second["value"] == pytest.approx(0.41013043478260863, rel=1e-12)


def test_no_writable_folder_means_no_anchor(monkeypatch):
    monkeypatch.setattr(kernel_cache, "_ROOT", [None])
    copy = type(friction.switching_speed)(friction.switching_speed.__code__, {})
    assert kernel_cache.anchor({id(friction.switching_speed): copy}, [friction.switching_speed], "0" * 12, "t") is False
    assert copy.__code__ is friction.switching_speed.__code__


def test_the_engine_copies_are_anchored_in_the_cache_folder():
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.hybrid.gts import gts_model

    run = compile_model(gts_model("hybrid4")).run  # dispatchers only: nothing compiles here
    path = Path(run.py_func.__code__.co_filename)
    assert path.parent.parent == kernel_cache.cache_root() and path.parent.name.startswith("engine-")
    assert "def engine_run(" in path.read_text() and '"""' not in path.read_text()


def test_the_engine_key_ignores_docstrings_and_follows_constants():
    """graph_key over the real engine graph, with one kernel module re-executed from an
    edited source: docstrings and line numbers edited, then one constant."""
    from gtsctl.models import hybrid_gts
    from gtsctl.simulation.hybrid import compiled, engine
    from gtsctl.simulation.hybrid.gts import gts_model

    overrides = gts_model("hybrid4").overrides()
    graph = compiled._graph([engine.engine_run], overrides)
    key = kernel_cache.graph_key(graph, overrides)
    text = Path(hybrid_gts.__file__).read_text()

    def key_with(source: str) -> str:
        ns = {"__name__": hybrid_gts.__name__}
        exec(compile(source, hybrid_gts.__file__, "exec"), ns)
        ov = {k: ns[v.__name__] if getattr(v, "__module__", None) == hybrid_gts.__name__ else v
              for k, v in overrides.items()}
        return kernel_cache.graph_key(compiled._graph([engine.engine_run], ov), ov)

    assert key_with(text) == key
    edited = "\n\n\n" + text.replace('    """Public code of a mode.', '    """Edited: public code of a mode.')
    edited = edited.replace('"""The GTS plants as hybrid models', '"""Edited. The GTS plants as hybrid models', 1)
    assert key_with(edited) == key
    assert key_with(text.replace("TINY_SPEED = 1e-300", "TINY_SPEED = 1e-299")) != key


def test_the_notice_is_one_line_and_silent_on_a_cached_dispatcher(monkeypatch):
    out = io.StringIO()
    with kernel_cache.compile_notice(object(), "event engine", stream=out):
        pass
    lines = out.getvalue().splitlines()
    assert len(lines) == 1 and "once per install" in lines[0] and lines[0].endswith(" s")
    monkeypatch.setattr(kernel_cache, "is_cached", lambda d: True)
    quiet = io.StringIO()
    with kernel_cache.compile_notice(object(), "event engine", stream=quiet):
        pass
    assert quiet.getvalue() == ""


def test_the_notice_says_when_the_compile_stopped():
    out = io.StringIO()
    with pytest.raises(KeyboardInterrupt):
        with kernel_cache.compile_notice(object(), "fast path", stream=out):
            raise KeyboardInterrupt
    assert out.getvalue().endswith(" stopped\n") and out.getvalue().count("\n") == 1
