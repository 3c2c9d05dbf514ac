"""Step-response metrics of a simulated run: from the dense solution, or from samples.

The event-driven runs (``simulate(engine='events')``, the default) report their metrics from
the solution itself: the dense output read at :data:`SAMPLES_PER_STEP` points inside each of
the solver's steps (:func:`metric_grid`), whose ends -- and the event times -- the engine
reports.  None of it depends on the output grid (``points``).  Peaks are refined by a
parabola through the three samples around them, the settling time by the cubic Hermite
interpolant of theta_l with its derivative omega_l.  Runs of the other methods
(``'ivp'``) have no dense output and are judged on their samples
(:func:`settling_time`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ["SETTLING_BAND", "SETTLING_MIN_DWELL", "settling_time", "SAMPLES_PER_STEP", "MAX_METRIC_POINTS",
           "metric_grid", "DenseTrace",
           "peak_abs_torque", "dense_settling_time", "dense_overshoot", "sampled_overshoot"]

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

    Returns
    -------
    float or None
        [s].

    See Also
    --------
    dense_settling_time : the same on the dense solution (independent of the samples).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 2001)
    >>> settling_time(t, 1 - np.exp(-t), 1.0)      # first sample after ln 50 = 3.91202 s (2 % of a unit step)
    3.915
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


# ----------------------------------------------------------------------------------------------
# metrics from the solution (issue 10): the dense output at the solver's own steps
# ----------------------------------------------------------------------------------------------
SAMPLES_PER_STEP = 4
"""Points of the dense output taken inside each solver step for the solution metrics.

4 (8 until stop 28): against 64 per step, on the paper's and a from-rest run of hybrid4,
smooth and physical (viscous, Stribeck), the settling time moves by <= 5.6e-10 s (8: 1.3e-10)
and the peak |tau| by <= 1.2e-10 N m (8: 4.2e-11; measured before the refinement stopped
spanning events, where the Stribeck run's peak moved by 3e-3 N m at any of them), both refined between samples (Hermite root,
parabola).  Half the samples halve the batch kernel's torque evaluations: a hybrid4 sweep point
1.6 -> ~1.3 ms."""
MAX_METRIC_POINTS = 250_000
"""At most this many metric points (fewer per step on long runs, at least the step ends): a
1e4 s hybrid4 run has ~1.1e5 steps, and 8 points each held ~100 MB of samples (measured: peak
memory 350 MB instead of 245 MB); capped, ~30 MB."""


def metric_grid(step_times: np.ndarray, t0: float, t_final: float,
                per_step: int = SAMPLES_PER_STEP, max_points: int = MAX_METRIC_POINTS) -> np.ndarray:
    """Times at which the dense solution is read for the metrics: ``per_step`` points per solver step.

    ``step_times`` are the ends of the solver's accepted steps and the event times, as the
    event engine reports them; they do not depend on the output grid, so neither does this
    grid, nor anything computed on it.  On a run with more than ``max_points / per_step``
    steps fewer points per step are taken (at least the step ends).

    Parameters
    ----------
    step_times : ndarray
        Step ends and event times [s].
    t0, t_final : float
        The run's interval [s].
    per_step : int
        Points per step.
    max_points : int
        Cap on the grid's size.

    Returns
    -------
    ndarray
        Sorted times [s], from t0 to t_final.

    See Also
    --------
    DenseTrace : the solution read at these times.

    Examples
    --------
    >>> metric_grid([0.5, 1.0], 0.0, 1.0, per_step=2).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    knots = np.unique(np.clip(np.r_[t0, np.asarray(step_times, dtype=float), t_final], t0, t_final))
    if knots.size < 2:
        return knots
    per_step = max(1, min(per_step, (max_points - 1) // (knots.size - 1)))
    frac = np.arange(per_step) / per_step
    inner = (knots[:-1, None] + np.diff(knots)[:, None] * frac[None, :]).ravel()
    return np.r_[inner, knots[-1]]


@dataclasses.dataclass(frozen=True)
class DenseTrace:
    """theta_l, omega_l and tau read off the dense solution at :func:`metric_grid` times.

    Attributes
    ----------
    t : ndarray
        Times [s], sorted (an event time may appear twice: before and after it).
    theta_l, omega_l, tau : ndarray
        Load angle [rad], load speed [rad/s] (= d theta_l/dt), motor torque [N m].
    breaks : ndarray
        Event times [s], sorted (default none): the signals may jump there, so no refinement
        between samples spans one.

    See Also
    --------
    metric_grid, dense_settling_time, peak_abs_torque

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 2001)
    >>> trace = DenseTrace(t, 1 - np.exp(-t), np.exp(-t), np.sin(t))   # theta_l = 1 - e^-t, tau = sin t
    >>> trace.t.size
    2001
    """

    t: np.ndarray
    theta_l: np.ndarray
    omega_l: np.ndarray
    tau: np.ndarray
    breaks: np.ndarray = dataclasses.field(default_factory=lambda: np.empty(0))

    @classmethod
    def from_run(cls, raw) -> DenseTrace:
        """The trace of an engine run sampled on :func:`metric_grid` (a ``RawRun``: its times, states,
        output row 0 = tau, and its event times as the breaks)."""
        return cls(t=raw.t, theta_l=raw.x[0], omega_l=raw.x[1], tau=raw.out[0],
                   breaks=np.array([e[0] for e in raw.events], dtype=float))


def _spans_break(breaks: np.ndarray, t0: float, t2: float) -> bool:
    """Whether an event time lies in (t0, t2]: samples on both sides of a possible jump."""
    i = int(np.searchsorted(breaks, t0, side="right"))
    return i < breaks.size and breaks[i] <= t2


def _parabola_peak(t: np.ndarray, y: np.ndarray, k: int, breaks: np.ndarray = np.empty(0)) -> tuple[float, float]:
    """Vertex of the parabola through samples k-1, k, k+1 (the sample itself at an end, a kink or a jump).

    Not across an event time in ``breaks``: before stop 28 the parabola through the last sample
    before a jump and the first after it rose above both (physical/Stribeck paper run: a peak
    |tau| of 1.62-1.75 N m, by samples per step, where the solution's is 1.448 N m).
    """
    if k == 0 or k == t.size - 1:
        return float(t[k]), float(y[k])
    t0, t1, t2 = t[k - 1], t[k], t[k + 1]
    y0, y1, y2 = y[k - 1], y[k], y[k + 1]
    if _spans_break(breaks, t0, t2):
        return float(t1), float(y1)
    if not (t0 < t1 < t2) or not 1.0 / 3.0 <= (t2 - t1) / (t1 - t0) <= 3.0:
        return float(t1), float(y1)  # spacings this uneven: an event (a jump) sits between the samples
    denom = (t0 - t1) * (t0 - t2) * (t1 - t2)
    a = (t2 * (y1 - y0) + t1 * (y0 - y2) + t0 * (y2 - y1)) / denom
    b = (t2 * t2 * (y0 - y1) + t1 * t1 * (y2 - y0) + t0 * t0 * (y1 - y2)) / denom
    if not a < 0.0:
        return float(t1), float(y1)
    tv = -b / (2.0 * a)
    if not t0 <= tv <= t2:
        return float(t1), float(y1)
    c = y1 - a * t1 * t1 - b * t1
    v = a * tv * tv + b * tv + c
    # a parabola through evenly spaced samples peaks at most 1/4 of the larger neighbour difference
    # above its best sample; more means the samples straddle a kink or a jump: keep the sample
    if not y1 <= v <= y1 + 0.3 * max(y1 - y0, y1 - y2):
        return float(t1), float(y1)
    return float(tv), float(v)


def peak_abs_torque(trace: DenseTrace) -> tuple[float, float]:
    """max |tau(t)| [N m] and its time [s], from the dense trace (parabolic refinement at the peak).

    Parameters
    ----------
    trace : DenseTrace

    Returns
    -------
    peak : float
        max |tau| [N m].
    time : float
        Where it is reached [s].

    See Also
    --------
    dense_settling_time

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 2001)
    >>> trace = DenseTrace(t, 1 - np.exp(-t), np.exp(-t), np.sin(t))   # theta_l = 1 - e^-t, tau = sin t
    >>> peak, when = peak_abs_torque(trace)
    >>> round(peak, 9), round(when, 6)               # sin t peaks at pi/2 (closed form)
    (1.0, 1.570796)
    """
    a = np.abs(trace.tau)
    k = int(np.argmax(a))
    return _parabola_peak(trace.t, a, k, trace.breaks)[::-1]


def _hermite_root(t0, t1, e0, e1, d0, d1, level):
    """Root of the cubic Hermite interpolant of e (slopes d) minus ``level`` on [t0, t1] (bisection)."""
    h = t1 - t0

    def value(s):
        s2, s3 = s * s, s * s * s
        return ((2 * s3 - 3 * s2 + 1) * e0 + (s3 - 2 * s2 + s) * h * d0 + (-2 * s3 + 3 * s2) * e1
                + (s3 - s2) * h * d1) - level

    lo, hi = 0.0, 1.0
    flo = value(lo)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        fm = value(mid)
        if (fm > 0) == (flo > 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return float(t0 + 0.5 * (lo + hi) * h)


def dense_settling_time(trace: DenseTrace, r: float, band: float = SETTLING_BAND,
                        min_dwell: float = SETTLING_MIN_DWELL) -> float | None:
    """The settling time of :func:`settling_time`, read off the dense solution.

    The scale is the largest deviation max |theta_l - r| of the solution (the extrema of
    theta_l are where omega_l = d theta_l/dt changes sign: parabolic refinement there); the
    band's last exit is located on the cubic Hermite interpolant of theta_l with slopes
    omega_l between the two samples around it.

    Parameters
    ----------
    trace : DenseTrace
    r : float
        Reference [rad].
    band : float
        Relative band (default 2 %).
    min_dwell : float
        Fraction of the run the signal must then stay in the band.

    Returns
    -------
    float or None
        [s]; None if it never settles.

    See Also
    --------
    settling_time : the sampled version.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 2001)
    >>> trace = DenseTrace(t, 1 - np.exp(-t), np.exp(-t), np.sin(t))   # theta_l = 1 - e^-t, tau = sin t
    >>> round(dense_settling_time(trace, 1.0), 9)    # ln 50 = 3.912023005 s (closed form)
    3.912023005
    """
    t, e, w = trace.t, trace.theta_l - r, trace.omega_l
    a = np.abs(e)
    k = int(np.argmax(a))
    scale = _parabola_peak(t, a, k, trace.breaks)[1]
    if scale == 0.0:
        return float(t[0])
    level = band * scale
    outside = np.nonzero(a > level)[0]
    if outside.size == 0:
        return float(t[0])
    last = int(outside[-1])
    if last == t.size - 1:
        return None
    i, j = last, last + 1
    sgn = 1.0 if e[i] > 0 else -1.0
    if t[j] > t[i]:
        ts = _hermite_root(t[i], t[j], sgn * e[i], sgn * e[j], sgn * w[i], sgn * w[j], level)
    else:  # a jump at an event time (a reset of theta_l does not happen; kept for safety)
        ts = float(t[j])
    if t[-1] - ts < min_dwell * (t[-1] - t[0]):
        return None
    return ts


def dense_overshoot(trace: DenseTrace, r: float, y0: float) -> float | None:
    """Overshoot [rad]: how far theta_l goes beyond r on the far side from theta_l(0), >= 0.

    ``None`` when theta_l(0) = r (no step, e.g. the paper's scenario).

    Parameters
    ----------
    trace : DenseTrace
    r : float
        Reference [rad].
    y0 : float
        theta_l(0) [rad].

    Returns
    -------
    float or None

    See Also
    --------
    sampled_overshoot

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, np.pi, 201)
    >>> trace = DenseTrace(t, 1 + 0.1 * np.sin(t), 0.1 * np.cos(t), 0 * t)   # a step 0 -> 1 that overshoots
    >>> round(dense_overshoot(trace, r=1.0, y0=0.0), 12)   # 0.1 sin t peaks at 0.1 (closed form)
    0.1
    """
    step = r - y0
    if step == 0.0:
        return None
    beyond = (trace.theta_l - r) * math.copysign(1.0, step)
    k = int(np.argmax(beyond))
    return max(0.0, _parabola_peak(trace.t, beyond, k, trace.breaks)[1])


def sampled_overshoot(y: np.ndarray, r: float, y0: float) -> float | None:
    """:func:`dense_overshoot` on samples (methods without dense output).

    Parameters
    ----------
    y : ndarray
        theta_l samples [rad].
    r : float
        Reference [rad].
    y0 : float
        theta_l(0) [rad].

    Returns
    -------
    float or None
        [rad].

    See Also
    --------
    dense_overshoot

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, np.pi, 201)
    >>> round(sampled_overshoot(1 + 0.1 * np.sin(t), r=1.0, y0=0.0), 12)   # the sample at pi/2
    0.1
    """
    step = r - y0
    if step == 0.0:
        return None
    return max(0.0, float(np.max((np.asarray(y, dtype=float) - r) * math.copysign(1.0, step))))
