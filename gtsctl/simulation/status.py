"""The status codes of every simulation run: one set for the event engine, the fast path and batches.

A compiled run returns one of these integers (``RawRun.status``, ``BatchResult.status``, a
sweep table's ``status`` column); :data:`STATUS_NAMES` gives its name.  The state-decided
fast path (``engine='ivp'``, a declaration without guards on the same engine) uses the same
codes: it can end 'ok', 'budget' (``max_nfev`` spent), 'diverged' (a non-finite state) or
'step too small'.

Examples
--------
>>> STATUS_NAMES[ST_BUDGET], STATUS_NAMES[ST_STEP_TOO_SMALL]
('budget', 'step too small')
"""

import math

__all__ = ["ST_OK", "ST_CHATTER", "ST_BUDGET", "ST_DIVERGED", "ST_STEP_TOO_SMALL", "ST_BAD_INITIAL", "ST_ABORTED",
           "STATUS_NAMES", "run_failure_message"]

ST_OK = 0
ST_CHATTER = 1
ST_BUDGET = 2
ST_DIVERGED = 3
ST_STEP_TOO_SMALL = 4
ST_BAD_INITIAL = 5
ST_ABORTED = 6

STATUS_NAMES = ("ok", "chattering", "budget", "diverged", "step too small", "bad initial state", "aborted")
"""Name of each status code, in order 0-6: 'ok' reached t_final; 'chattering' more than
``event_burst`` events in ``event_burst / max_event_rate`` s (the arrays end there); 'budget'
the evaluation or step budget spent; 'diverged' a state beyond ``state_limit`` or a
non-finite field; 'step too small' the integrator gave up; 'bad initial state' no mode fits
x0; 'aborted' stopped by the caller (Ctrl-C, a wall-clock budget)."""


def run_failure_message(status: int, t_stop: float, rtol: float, atol: float, max_steps: int) -> str:
    """One line for a compiled loop run that ended with ``status`` at ``t_stop`` [s].

    The words of the fast path and the event engine alike (:func:`gtsctl.simulation.exact`
    and :mod:`gtsctl.simulation.fastpath` both call it; here, below both, so that neither
    imports the other).

    Parameters
    ----------
    status : int
        ST_BUDGET, STST_STEP_TOO_SMALL, or another (a non-finite state).
    t_stop : float
        Where the run stopped [s].
    rtol, atol : float
        The run's tolerances.
    max_steps : int
        Its budget in RK45 step attempts (6 max_steps + 2 evaluations).

    Returns
    -------
    str

    See Also
    --------
    STATUS_NAMES

    Examples
    --------
    >>> run_failure_message(ST_BUDGET, 1.5, 1e-10, 1e-12, 10)[:60]
    'integrator gave up: the budget max_nfev=62 (10 steps) was sp'
    """
    if status == ST_BUDGET:
        return (f"integrator gave up: the budget max_nfev={6 * max_steps + 2} ({max_steps} steps) was spent before t = {t_stop:.6g} s "
                f"(rtol={rtol:g}, atol={atol:g}); the loop may be chattering")
    if status == ST_STEP_TOO_SMALL:
        min_step = 10.0 * abs(math.nextafter(t_stop, math.inf) - t_stop)
        return (f"integrator step size underflowed at t = {t_stop:.6g} s: rtol={rtol:g}, atol={atol:g} cannot be "
                f"met with steps above 10 ulp(t) = {min_step:.3g} s (tolerances too tight, a discontinuous "
                "right-hand side, or a start time too large for double precision)")
    return (f"state or derivative became non-finite at t = {t_stop:.6g} s (an overflow, or the FL law "
            "is singular there: Lg Lf^3 h = 0 and no torque limit tau_max)")
