"""Exceptions raised by gtsctl.

Two kinds of trouble are kept apart so that callers (and the CLI) can react:

* :class:`GtsctlInputError` -- the caller gave a bad value.  Its message is one line
  that names the bad value.  The CLI turns it into exit status 2, no traceback.
* :class:`MissingDependencyError` -- an optional extra (sympy, numba) is needed and not
  installed; a kind of input error (exit 2 at the CLI) whose message gives the pip command.
* :class:`GtsctlNumericalError` -- the numbers went wrong (overflow, a singular
  control law, chattering, a solver that gave up).  Never returned as garbage.
"""

__all__ = ["GtsctlError", "GtsctlInputError", "GtsctlNumericalError", "MissingDependencyError"]


class GtsctlError(Exception):
    """Base class of every gtsctl error."""


class GtsctlInputError(GtsctlError, ValueError):
    """A user-supplied value is invalid; the message names it."""


class GtsctlNumericalError(GtsctlError, RuntimeError):
    """A computation failed numerically; the message says where and why."""


class MissingDependencyError(GtsctlInputError, ImportError):
    """An optional dependency is not installed; the message says how to get it."""
