"""One name per concept across the public API, and the one-line errors for the old forms.

``docs/vocabulary.md`` is the table (concept, the one name, where, the old names, and why the
name is python-control's or scipy's).  This module holds what the code needs of it:

* :data:`RENAMED` -- each retired name and the one that replaces it.  ``tests/test_vocabulary.py``
  walks the public callables and fails on any of them (a function, a class, a parameter, an
  attribute), and the packages' ``__getattr__`` answer a retired name with its successor.
* :func:`new_form` -- the decorator that gives a call in an old form (too many positional
  arguments, a renamed keyword) a one-line :class:`~gtsctl.errors.GtsctlTypeError` naming the
  new form, for one release.
"""

from __future__ import annotations

import functools
import reprlib
import inspect
from typing import Callable

from gtsctl.errors import GtsctlTypeError

__all__ = ["RENAMED", "MOVED_ATTRIBUTES", "new_form", "renamed_attribute", "moved_attribute", "retired"]

RENAMED: dict[str, str] = {
    # the FL law: each name says which concept it is (docs/vocabulary.md)
    "fl_controller": "fl_law_system",
    "FLController": "FLFeedback",
    "closed_loop_torque": "fl_feedback_torque",
    "controller_torque": "gts_controller_torque",
    # signal names
    "STATES": "STATE_NAMES",
    "OUT_NAMES": "OUTPUT_NAMES",
    "OUTPUTS": "PLANT_OUTPUT_NAMES",
    # results
    "mode_switches": "switch_count",
    # tables
    "SIMULATE_METHODS": "ENGINES",
    "FAST_METHODS": "ENGINES",
    "LINEARIZE_METHODS": "JACOBIANS",
    # options
    "integrator": "method",
    "points": "t_eval",
    "samples_per_second": "t_eval",
    "max_rhs_evals": "max_nfev",
    "max_steps": "max_nfev",
}
"""Retired name -> the one name of its concept."""

MOVED_ATTRIBUTES: dict[str, str] = {
    # an attribute of the five retired time-result classes -> where the one class, GtsResponse, has it
    # (names such as rtol are right elsewhere, so they are not in RENAMED, which the walk forbids)
    "settling_time": "metrics['settling_time']",
    "max_abs_tau": "metrics['max_abs_tau']",
    "overshoot": "metrics['overshoot']",
    "mode_switches": "switch_count",
    "n_events": "metrics['events']",
    "n_segments": "stats['segments']",
    "n_accepted": "stats['n_accepted']",
    "n_rejected": "stats['n_rejected']",
    "rtol": "stats['rtol']",
    "atol": "stats['atol']",
    "z": "outputs[['z1', 'z2', 'z3', 'z4']] (the FL coordinates; a PID loop's integral is states['z'])",
}
"""Attributes of the retired result classes (SimulationResult, EventSimResult, FastResult,
LoopSimulation) that the one time result has elsewhere (docs/vocabulary.md)."""


def moved_attribute(cls: str, name: str) -> AttributeError:
    """The ``AttributeError`` of a missing attribute ``name`` of class ``cls``, naming where it is now.

    Parameters
    ----------
    cls : str
        The class asked (``'GtsResponse'``).
    name : str
        The attribute asked for.

    Returns
    -------
    AttributeError
        One line: "'GtsResponse' object has no attribute 'settling_time'; it is now
        metrics['settling_time'] (docs/vocabulary.md)" for a name of :data:`MOVED_ATTRIBUTES`,
        Python's usual message otherwise.

    See Also
    --------
    renamed_attribute : the same for a module attribute.

    Examples
    --------
    >>> str(moved_attribute("GtsResponse", "n_segments"))
    "'GtsResponse' object has no attribute 'n_segments'; it is now stats['segments'] (docs/vocabulary.md)"
    """
    new = MOVED_ATTRIBUTES.get(name)
    suffix = f"; it is now {new} (docs/vocabulary.md)" if new else ""
    return AttributeError(f"{cls!r} object has no attribute {name!r}{suffix}")


def renamed_attribute(module: str, name: str) -> AttributeError:
    """The ``AttributeError`` of a module's ``__getattr__`` for ``name``, naming its successor.

    Parameters
    ----------
    module : str
        The module asked (``'gtsctl'``).
    name : str
        The attribute asked for.

    Returns
    -------
    AttributeError
        "module 'gtsctl' has no attribute 'fl_controller'; it is now 'fl_law_system'" for a
        name of :data:`RENAMED`, Python's usual message otherwise.

    See Also
    --------
    new_form : the same for a call in an old form.

    Examples
    --------
    >>> str(renamed_attribute("gtsctl", "fl_controller"))
    "module 'gtsctl' has no attribute 'fl_controller'; it is now 'fl_law_system' (docs/vocabulary.md)"
    """
    new = RENAMED.get(name)
    suffix = f"; it is now {new!r} (docs/vocabulary.md)" if new else ""
    return AttributeError(f"module {module!r} has no attribute {name!r}{suffix}")


def retired(module: str) -> Callable:
    """A module's ``__getattr__`` (PEP 562) that answers a retired name with its successor.

    Parameters
    ----------
    module : str
        The module's ``__name__``.

    Returns
    -------
    callable
        ``__getattr__(name)``, raising :func:`renamed_attribute`'s error.

    See Also
    --------
    renamed_attribute

    Examples
    --------
    >>> __getattr__ = retired("gtsctl.systems.plants")
    >>> __getattr__("STATES")
    Traceback (most recent call last):
    ...
    AttributeError: module 'gtsctl.systems.plants' has no attribute 'STATES'; it is now 'STATE_NAMES' (docs/vocabulary.md)
    """
    def __getattr__(name: str):
        raise renamed_attribute(module, name)

    return __getattr__


def new_form(form: str, *, positional: int | None = None, renamed: dict[str, str] | None = None) -> Callable:
    """Decorator: a call in an old form raises one line that names the new ``form``.

    Parameters
    ----------
    form : str
        The new form, as the user writes it (``"simulate(plant, controller, x0, r, t_final, *,
        params=..., ...)"``).
    positional : int, optional
        How many positional arguments the new form takes (``self`` included for a method); a
        call with more is an old form.
    renamed : dict of str to str, optional
        Old keyword -> what replaces it (``{"method": "engine"}``); a call that passes the old
        keyword is an old form.

    A call that does not bind to the signature (a required argument missing, one given twice,
    an unknown keyword) gets the same one line, with Python's reason.

    Returns
    -------
    callable
        The decorator; the wrapped function keeps its signature and docstring
        (``functools.wraps``).

    Raises
    ------
    GtsctlTypeError
        From the wrapped function, on a call in an old form.

    See Also
    --------
    renamed_attribute : the same for a retired module attribute.

    Examples
    --------
    >>> @new_form("f(a, *, b=0)", positional=1, renamed={"c": "b"})
    ... def f(a, *, b=0):
    ...     return a + b
    >>> f(1, b=2)
    3
    >>> f(1, 2)
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlTypeError: f() takes 1 positional argument, got 2 (an old form): the new form is f(a, *, b=0)
    """
    renamed = dict(renamed or {})

    def decorate(fn):
        name = fn.__qualname__
        signature = inspect.signature(fn)

        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            if positional is not None and len(args) > positional:
                shown = positional - 1 if "." in name else positional  # self is not the user's argument
                got = len(args) - (positional - shown)
                raise GtsctlTypeError(f"{name}() takes {shown} positional argument{'s' * (shown != 1)}, got {got} "
                                      f"(an old form): the new form is {form}")
            for old, new in renamed.items():
                if old in kwargs:
                    raise GtsctlTypeError(f"{name}({old}={reprlib.repr(kwargs[old])}) is an old form: {old} is now {new}; "
                                          f"the new form is {form}")
            try:
                return fn(*args, **kwargs)
            except TypeError:  # a call that does not bind fails before the body runs: nothing done yet
                try:
                    signature.bind(*args, **kwargs)
                except TypeError as exc:
                    raise GtsctlTypeError(f"{name}(): {exc} (an old form?): the new form is {form}") from None
                raise

        return wrapper

    return decorate
