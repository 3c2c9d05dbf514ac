"""The curated entry points of ``gtsctl`` have numpydoc docstrings with runnable examples.

The examples themselves run as doctests (``--doctest-modules`` in pyproject.toml); this test
checks that the sections a user looks for are there.
"""

import inspect

import pytest

import gtsctl

EXCEPTIONS = {"GtsctlError", "GtsctlInputError", "GtsctlNumericalError"}  # exception classes: no parameters
NOT_YET = {
    # entry points whose docstrings still lack a section, each with the reason (see the issue notes)
    "load_params": "Returns/Examples: params.py was being hardened (issue 10) in parallel",
    "PIDGains": "Parameters/Examples: being validated (issue 10) in parallel",
    "simulate": "Examples: the result type changes with the one-engine issue (9) and issue 11",
    "run_batch": "Returns/Examples: the batch path becomes event-exact (issue 9)",
    "TABLE1": "a constant",
}


def _sections(obj) -> set[str]:
    doc = inspect.getdoc(obj) or ""
    if inspect.isclass(obj):  # numpydoc allows the constructor's docstring to carry them
        doc += "\n" + (inspect.getdoc(obj.__init__) or "")
    return {line.strip() for line, under in zip(doc.splitlines(), doc.splitlines()[1:])
            if under.strip() and set(under.strip()) == {"-"}}


@pytest.mark.parametrize("name", sorted(set(gtsctl.__all__) - EXCEPTIONS))
def test_entry_point_docstring_sections(name):
    if name in NOT_YET:
        pytest.skip(NOT_YET[name])
    obj = getattr(gtsctl, name)
    have = _sections(obj)
    want = {"Examples"} | ({"Parameters", "Attributes"} & have or {"Parameters"})
    if not inspect.isclass(obj):
        want.add("Returns")
    assert want <= have, f"{name}: missing {sorted(want - have)}"


def test_not_yet_list_is_current():
    """An entry point that gained its sections must leave NOT_YET (the list cannot go stale)."""
    stale = []
    for name in set(NOT_YET) - {"TABLE1"}:
        obj = getattr(gtsctl, name)
        have = _sections(obj)
        want = {"Examples", "Parameters"} | (set() if inspect.isclass(obj) else {"Returns"})
        if want <= have:
            stale.append(name)
    assert not stale, f"remove from NOT_YET: {stale}"
