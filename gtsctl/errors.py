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

A warning names the user's line, not gtsctl's: :func:`user_stacklevel`.
"""

import os
import sys

__all__ = ["GtsctlError", "GtsctlInputError", "GtsctlNumericalError", "GtsctlTypeError",
           "MissingDependencyError", "user_stacklevel"]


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


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep


def user_stacklevel() -> int:
    """The ``stacklevel`` of :func:`warnings.warn` that names the first caller outside gtsctl.

    A warning raised deep in the package (``design_outer_loop`` -> ``normalize_poles``, or
    ``simulate`` -> ... -> ``normalize_poles``) then points at the user's line, whatever the
    path; a fixed ``stacklevel`` is right for one caller only.

    Returns
    -------
    int
        Counted from the function that calls :func:`warnings.warn` (1 = that function).

    See Also
    --------
    warnings.warn : takes it as ``stacklevel``.
    gtsctl.design.outer_loop.normalize_poles : warns with it (poles with Re >= 0).

    Examples
    --------
    >>> import warnings
    >>> def inside():                     # stands for a gtsctl function: this file is not gtsctl,
    ...     return user_stacklevel()      # so the first frame outside is the caller of user_stacklevel
    >>> inside()
    1
    """
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE_DIR):
        frame, level = frame.f_back, level + 1
    return level
