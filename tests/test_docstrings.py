"""Every public callable of ``gtsctl`` has a numpydoc docstring with the sections a user looks for.

Public: the names in ``gtsctl.__all__`` and in the ``__all__`` of every module the Sphinx API
reference documents (``docs/reference/api.rst``: every subpackage except the command line,
``gtsctl.cli``, whose interface is ``gtsctl --help``).  Each needs Parameters (when it takes
any), Returns (a function that returns something), See Also and Examples.  The examples run
as doctests (``--doctest-modules`` in pyproject.toml; only plots may carry ``+SKIP``).

Modules not yet brought up to this are listed in PENDING with the reason; a test keeps that
list from going stale (a module that passes must leave it).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import gtsctl

PENDING: dict[str, str] = {
    # module -> why its public callables still lack a section (each is a named, open item)
}

NOT_PUBLIC_PACKAGES = ("gtsctl.cli",)  # the command line: documented by `gtsctl --help` and the README


def public_callables() -> list[tuple[str, str, object]]:
    """(module, name, object) for every public callable defined in a documented module."""
    out, seen = [], set()
    for name in gtsctl.__all__:
        obj = getattr(gtsctl, name)
        if _is_callable_api(obj) and not _is_exception(obj):
            out.append((obj.__module__, name, obj))
            seen.add(id(obj))
    for info in pkgutil.walk_packages(gtsctl.__path__, "gtsctl."):
        if info.name.startswith(NOT_PUBLIC_PACKAGES):
            continue
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if (not _is_callable_api(obj) or _is_exception(obj) or id(obj) in seen
                    or getattr(obj, "__module__", None) != info.name):
                continue  # constants, exception classes, and names re-exported from elsewhere
            out.append((info.name, name, obj))
            seen.add(id(obj))
    return out


def _is_callable_api(obj) -> bool:
    """Functions and classes (a callable constant such as ``PAPER_TWO_LINE`` is documented as data)."""
    return inspect.isfunction(obj) or inspect.isclass(obj)


def _is_exception(obj) -> bool:
    return inspect.isclass(obj) and issubclass(obj, BaseException)


def _sections(obj) -> set[str]:
    doc = inspect.getdoc(obj) or ""
    if inspect.isclass(obj):  # numpydoc allows the constructor's docstring to carry them
        doc += "\n" + (inspect.getdoc(obj.__init__) or "")
    lines = doc.splitlines()
    return {line.strip() for line, under in zip(lines, lines[1:])
            if under.strip() and set(under.strip()) == {"-"}}


def _takes_arguments(obj) -> bool:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return True
    return any(p.name not in ("self", "cls") for p in sig.parameters.values())


def _returns_something(obj) -> bool:
    try:
        ann = inspect.signature(obj).return_annotation
    except (TypeError, ValueError):
        return True
    return ann not in (None, "None")


def missing_sections(obj) -> list[str]:
    """The numpydoc sections ``obj``'s docstring lacks (empty: complete)."""
    have = _sections(obj)
    want = {"Examples", "See Also"}
    if _takes_arguments(obj):
        want |= ({"Parameters", "Attributes"} & have) or {"Parameters"}
    if not inspect.isclass(obj) and _returns_something(obj):
        want.add("Returns")
    return sorted(want - have)


ROWS = public_callables()


@pytest.mark.parametrize("module, name, obj", ROWS, ids=[f"{m}.{n}" for m, n, _ in ROWS])
def test_public_callable_docstring_sections(module, name, obj):
    if module in PENDING:
        pytest.skip(f"{module}: {PENDING[module]}")
    missing = missing_sections(obj)
    assert not missing, f"{module}.{name}: missing {missing}"


def test_curated_entry_points_are_never_pending():
    """The top level (``gtsctl.__all__``) is what a new user reads first: all of it is complete."""
    pending = sorted(f"{obj.__module__}.{name}" for name in gtsctl.__all__
                     if _is_callable_api(obj := getattr(gtsctl, name)) and not _is_exception(obj) and missing_sections(obj))
    assert not pending, pending


def test_pending_list_is_current():
    """A module whose public callables are complete must leave PENDING (the list cannot go stale)."""
    done = [m for m in PENDING if all(not missing_sections(obj) for mod, _, obj in ROWS if mod == m)]
    unknown = [m for m in PENDING if not any(mod == m for mod, _, _ in ROWS)]
    assert not done, f"remove from PENDING: {done}"
    assert not unknown, f"not a documented module: {unknown}"


def test_examples_skip_only_plots():
    """``+SKIP`` is for plots only: every skipped example line draws (plot/show/savefig/widget)."""
    bad = []
    for module, name, obj in ROWS:
        if module in PENDING:
            continue
        for line in (inspect.getdoc(obj) or "").splitlines():
            if "+SKIP" in line and not re.search(r"plot|show|savefig|widget|figure|display", line):
                bad.append(f"{module}.{name}: {line.strip()}")
    assert not bad, bad


def test_the_walk_finds_the_api():
    """The walk is not vacuous: it sees the curated entry points and the subpackages' modules."""
    names = {f"{m}.{n}" for m, n, _ in ROWS}
    assert "gtsctl.simulation.simulator.simulate" in names and "gtsctl.params.load_params" in names
    assert "gtsctl.sweep.run.run_sweep" in names and "gtsctl.validation.choice" in names
    assert not any(m.startswith("gtsctl.cli") for m in names)
    assert len(ROWS) > 200
