"""Support for the teaching labs in ``notebooks/``: self-checking exercises and explorers.

* :mod:`gtsctl.labs.checks` -- one check function per exercise; each returns a
  :class:`~gtsctl.labs.checks.CheckResult` that says right or wrong, with a hint.  The expected
  answers are computed inside the check from a closed form or a hand derivation (named in
  each docstring), never from the learner's own cell.
* :mod:`gtsctl.labs.explore` -- the interactive figures: each explorer re-simulates on
  ``update(**values)`` and redraws its lines; ``widget()`` wraps it in ipywidgets sliders.
* :mod:`gtsctl.labs.figure` -- their machinery: controls, the figure recomputed on change and
  its blitted redraw (lines on a cached background, PNG at zlib level 1).
* :mod:`gtsctl.labs.rig` -- lab 7's synthetic test rig, whose parameters a seeded generator
  draws and the lab does not print.

The labs read :func:`quick` (environment variable ``GTSCTL_LAB_QUICK=1``, set by the test
suite) to shorten their long studies.
"""

from __future__ import annotations

import os

__all__ = ["quick", "QUICK_ENV"]

QUICK_ENV = "GTSCTL_LAB_QUICK"
"""Name of the environment variable that switches the labs to their short runs."""


def quick() -> bool:
    """True when ``GTSCTL_LAB_QUICK`` is set to a non-empty value other than ``0``.

    Returns
    -------
    bool

    See Also
    --------
    gtsctl.labs.explore : the explorers whose studies it shortens.

    Examples
    --------
    >>> import os
    >>> os.environ["GTSCTL_LAB_QUICK"] = "1"; quick()
    True
    >>> os.environ["GTSCTL_LAB_QUICK"] = "0"; quick()
    False
    >>> del os.environ["GTSCTL_LAB_QUICK"]
    """
    return os.environ.get(QUICK_ENV, "") not in ("", "0")
