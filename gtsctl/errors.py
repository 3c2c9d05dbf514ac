"""Exceptions raised by gtsctl.

Two kinds of trouble are kept apart so that callers (and the CLI) can react:

* :class:`GtsctlInputError` -- the caller gave a bad value.  Its message is one line
  that names the bad value.  The CLI turns it into exit status 2, no traceback.
* :class:`GtsctlTypeError` -- an argument of the wrong type (``t_final='10'``); both a
  ``TypeError`` and a :class:`GtsctlInputError`, so the CLI still answers with exit 2.
* :class:`MissingDependencyError` -- an optional extra (sympy, numba) is needed and not
  installed; a kind of input error (exit 2 at the CLI) whose message gives the pip command.
* :class:`GtsctlNumericalError` -- the numbers went wrong (overflow, a singular
  control law, chattering, a solver that gave up).  Never returned as garbage.
"""

__all__ = ["GtsctlError", "GtsctlInputError", "GtsctlNumericalError", "GtsctlTypeError",
           "MissingDependencyError"]


class GtsctlError(Exception):
    """Base class of every gtsctl error."""


class GtsctlInputError(GtsctlError, ValueError):
    """A user-supplied value is invalid; the message names it."""


class GtsctlTypeError(GtsctlInputError, TypeError):
    """An argument has the wrong type; the message names the argument and the type it got."""


class GtsctlNumericalError(GtsctlError, RuntimeError):
    """A computation failed numerically; the message says where and why."""


class MissingDependencyError(GtsctlInputError, ImportError):
    """An optional dependency is not installed; the message says how to get it."""
