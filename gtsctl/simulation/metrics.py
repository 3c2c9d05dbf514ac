"""Step-response metrics of a simulated run."""

from __future__ import annotations

import numpy as np

__all__ = ["SETTLING_BAND", "SETTLING_MIN_DWELL", "settling_time"]

SETTLING_BAND = 0.02
"""Settling band: 2 % (see :func:`settling_time`)."""
SETTLING_MIN_DWELL = 0.1
"""Fraction of the run a response must stay in the band to count as settled."""


def settling_time(t: np.ndarray, y: np.ndarray, r: float, band: float = SETTLING_BAND) -> float | None:
    """First time after which ``|y - r|`` stays within the band; ``None`` if it never does.

    The band is ``band`` times the step from y(0) to r.  When the initial state moves y
    farther from r than that -- as in the paper's scenario, where theta_l(0) = r and the
    step is zero -- the scale is the largest deviation ``max |y - r|`` instead.  (For a
    step response from rest both are the same number.)  Judged on the samples.  A
    response counts as settled only if it then stays in the band for at least
    ``SETTLING_MIN_DWELL`` (10 %) of the run: an oscillation that happens to pass r near
    the last sample has not settled.

    Parameters
    ----------
    t, y : ndarray
        Sample times [s] and the signal [rad].
    r : float
        Reference [rad].
    band : float
        Relative half-width of the band (0.02 = 2 %).
    """
    err = np.abs(np.asarray(y, dtype=float) - r)
    scale = float(np.max(err))  # >= |y(0) - r|, equal to it for a step from rest
    if scale == 0.0:
        return float(t[0])
    outside = np.nonzero(err > band * scale)[0]
    if outside.size == 0:
        return float(t[0])
    last = int(outside[-1])
    if last == len(t) - 1:
        return None
    ts = float(t[last + 1])
    if t[-1] - ts < SETTLING_MIN_DWELL * (t[-1] - t[0]):
        return None
    return ts
