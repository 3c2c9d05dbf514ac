"""Solution metrics on dense samples, in kernel style: twins of :mod:`gtsctl.simulation.metrics`.

The batch kernel (:func:`gtsctl.simulation.hybrid.gts._gts_many`) reads peak |tau| and the
settling time off the samples :func:`~gtsctl.simulation.hybrid.engine.engine_dense` takes of
each run's dense solution, with these functions: the same floating-point operations as
:func:`~gtsctl.simulation.metrics.peak_abs_torque` and
:func:`~gtsctl.simulation.metrics.dense_settling_time` (``tests/test_dense_metrics.py``: equal,
bit for bit, on the same samples).  numpy + math, loops over scalars: numba compiles them.
"""

from __future__ import annotations

import numpy as np

__all__ = ["dense_peak_abs", "dense_settling"]


def _argmax(a):
    """Index of the first maximum of a (of the first NaN, as numpy.argmax)."""
    k = 0
    for i in range(1, a.shape[0]):
        if a[k] != a[k]:
            break
        if a[i] > a[k] or a[i] != a[i]:
            k = i
    return k


def _spans_break(breaks, t0, t2):
    """Whether an event time lies in (t0, t2]: metrics._spans_break."""
    for i in range(breaks.shape[0]):
        if breaks[i] > t0:
            return breaks[i] <= t2
    return False


def _parabola_peak(t, y, k, breaks):
    """(time, value) of the parabola's vertex through samples k-1, k, k+1: metrics._parabola_peak."""
    if k == 0 or k == t.shape[0] - 1:
        return t[k], y[k]
    t0 = t[k - 1]
    t1 = t[k]
    t2 = t[k + 1]
    y0 = y[k - 1]
    y1 = y[k]
    y2 = y[k + 1]
    if _spans_break(breaks, t0, t2):
        return t1, y1
    if not (t0 < t1 and t1 < t2):
        return t1, y1
    ratio = (t2 - t1) / (t1 - t0)
    if not (1.0 / 3.0 <= ratio and ratio <= 3.0):
        return t1, y1
    denom = (t0 - t1) * (t0 - t2) * (t1 - t2)
    a = (t2 * (y1 - y0) + t1 * (y0 - y2) + t0 * (y2 - y1)) / denom
    b = (t2 * t2 * (y0 - y1) + t1 * t1 * (y2 - y0) + t0 * t0 * (y1 - y2)) / denom
    if not a < 0.0:
        return t1, y1
    tv = -b / (2.0 * a)
    if not (t0 <= tv and tv <= t2):
        return t1, y1
    c = y1 - a * t1 * t1 - b * t1
    v = a * tv * tv + b * tv + c
    if not (y1 <= v and v <= y1 + 0.3 * max(y1 - y0, y1 - y2)):
        return t1, y1
    return tv, v


def _hermite_value(s, h, e0, e1, d0, d1, level):
    s2 = s * s
    s3 = s * s * s
    return ((2 * s3 - 3 * s2 + 1) * e0 + (s3 - 2 * s2 + s) * h * d0 + (-2 * s3 + 3 * s2) * e1
            + (s3 - s2) * h * d1) - level


def _hermite_root(t0, t1, e0, e1, d0, d1, level):
    """Root of the cubic Hermite interpolant minus ``level`` on [t0, t1]: metrics._hermite_root."""
    h = t1 - t0
    lo = 0.0
    hi = 1.0
    flo = _hermite_value(lo, h, e0, e1, d0, d1, level)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        fm = _hermite_value(mid, h, e0, e1, d0, d1, level)
        if (fm > 0) == (flo > 0):
            lo = mid
            flo = fm
        else:
            hi = mid
    return t0 + 0.5 * (lo + hi) * h


def dense_peak_abs(t, v, breaks):
    """(max |v|, its time) on dense samples: :func:`gtsctl.simulation.metrics.peak_abs_torque` in kernel style.

    The largest sample of |v|, refined by the parabola through it and its two neighbours
    (not across a kink, a jump or uneven spacing), as the Python function; the batch kernel
    calls it on the dense samples of :func:`engine_dense` (``tests/test_dense_metrics.py``:
    equal to the Python function).

    Parameters
    ----------
    t : ndarray, shape (m,)
        Sorted sample times [s].
    v : ndarray, shape (m,)
        The signal (the motor torque tau [N m] for peak_torque).
    breaks : ndarray, shape (b,)
        Sorted event times [s]: no refinement across one (a jump).

    Returns
    -------
    peak : float
        max |v| [v's unit].
    time : float
        Where it is reached [s].

    See Also
    --------
    gtsctl.simulation.metrics.peak_abs_torque : the Python function on a DenseTrace.
    dense_settling

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 2001)
    >>> peak, when = dense_peak_abs(t, np.sin(t), np.empty(0))
    >>> round(float(peak), 9), round(float(when), 6)   # sin t peaks at pi/2 (closed form)
    (1.0, 1.570796)
    """
    a = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        a[i] = abs(v[i])
    tv, pv = _parabola_peak(t, a, _argmax(a), breaks)
    return pv, tv


def dense_settling(t, e, w, band, min_dwell, breaks):
    """Settling time of e = theta_l - r on dense samples: :func:`gtsctl.simulation.metrics.dense_settling_time` in kernel style.

    The band is ``band`` times the largest deviation max |e| (parabolic refinement at its
    sample); the band's last exit is located on the cubic Hermite interpolant of e with slopes
    w between the two samples around it; the signal must then stay in the band for
    ``min_dwell`` of the run.  NaN where the Python function returns None
    (``tests/test_dense_metrics.py``: equal to it).

    Parameters
    ----------
    t : ndarray, shape (m,)
        Sorted sample times [s].
    e : ndarray, shape (m,)
        theta_l - r [rad].
    w : ndarray, shape (m,)
        omega_l = d theta_l / dt [rad/s].
    band : float
        Relative band (``metrics.SETTLING_BAND``, 2 %).
    min_dwell : float
        Fraction of the run the signal must stay in the band (``metrics.SETTLING_MIN_DWELL``).
    breaks : ndarray
        Sorted event times [s] (as :func:`dense_peak_abs`).

    Returns
    -------
    float
        [s]; NaN if it never settles.

    See Also
    --------
    gtsctl.simulation.metrics.dense_settling_time : the Python function on a DenseTrace.
    dense_peak_abs

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 2001)
    >>> round(float(dense_settling(t, -np.exp(-t), np.exp(-t), 0.02, 0.1, np.empty(0))), 9)   # ln 50 = 3.912023005 s (closed form)
    3.912023005
    """
    n = t.shape[0]
    a = np.empty(n)
    for i in range(n):
        a[i] = abs(e[i])
    scale = _parabola_peak(t, a, _argmax(a), breaks)[1]
    if scale == 0.0:
        return t[0]
    level = band * scale
    last = -1
    for i in range(n - 1, -1, -1):
        if a[i] > level:
            last = i
            break
    if last < 0:
        return t[0]
    if last == n - 1:
        return np.nan
    i = last
    j = last + 1
    sgn = 1.0 if e[i] > 0 else -1.0
    if t[j] > t[i]:
        ts = _hermite_root(t[i], t[j], sgn * e[i], sgn * e[j], sgn * w[i], sgn * w[j], level)
    else:
        ts = t[j]
    if t[n - 1] - ts < min_dwell * (t[n - 1] - t[0]):
        return np.nan
    return ts
