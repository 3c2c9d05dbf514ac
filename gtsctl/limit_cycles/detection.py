"""Limit cycles by simulation: run a loop to its periodic orbit, detect it, measure it.

Longer than 500 lines: the result classes with their reprs and plots, and the numpydoc
sections and examples of the public functions (the simulation moves onto the event engine,
issue 9, part 2).

:func:`detect_cycle` works on any sampled signal: after the transient it takes the
Poincare section ``s = level`` crossed upwards (with hysteresis, so ripple near the
level does not count), the period from successive crossings, the amplitude as half
the peak-to-peak of ``s`` over each period and the mean as the time average over
whole periods.  A cycle is accepted only if the last ``n_periods`` periods and
amplitudes agree to ``rel_tol``.

:func:`simulate_pid_loop` runs a :class:`~gtsctl.limit_cycles.pid_loop.PIDLoop` on the
event-exact hybrid engine (:mod:`gtsctl.simulation.hybrid`): the physical plant's declaration
with the PID state appended, exact dead-zone corners and exact sticking at omega_m = 0; its
one budget and chatter guard end a hopeless run with a one-line
:class:`~gtsctl.errors.GtsctlNumericalError`.
:func:`compare` puts the harmonic-balance prediction and the simulation side by side.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from gtsctl.reprs import html_summary
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError, GtsctlTypeError
from gtsctl.models.registry import DEFAULT_ATOL, DEFAULT_RTOL
from gtsctl.validation import instance, integer, output_times, real_scalar, shown
from gtsctl.vocabulary import new_form
from gtsctl.simulation.response import GtsResponse, time_response

__all__ = [
    "DEFAULT_MAX_NFEV",
    "SimulatedCycle",
    "CycleDetection",
    "detect_cycle",
    "simulate_pid_loop",
    "Comparison",
    "compare",
]


@dataclasses.dataclass(frozen=True)
class SimulatedCycle:
    """A periodic orbit found in a simulated signal.

    Attributes
    ----------
    omega : float
        2 pi / period [rad/s].
    amplitude : float
        Half the peak-to-peak of the signal over a period (mean over the periods used).
    mean : float
        Time average over whole periods.
    period : float
        Mean period [s].
    n_periods : int
        Number of periods measured.
    period_spread, amplitude_spread : float
        (max - min)/mean of the periods and amplitudes measured (convergence check).
    t_start, t_end : float
        The whole periods used [s].

    See Also
    --------
    detect_cycle : finds it.
    gtsctl.limit_cycles.harmonic_balance.PredictedCycle : the predicted counterpart.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 60.0, 6001)
    >>> cycle = detect_cycle(t, 0.3 + 0.1 * np.sin(2.0 * t)).cycle    # closed form: omega 2, A 0.1, mean 0.3
    >>> round(cycle.omega, 6), round(cycle.amplitude, 4), round(cycle.mean, 4), round(cycle.period, 5)   # period pi
    (2.0, 0.1, 0.3, 3.14159)
    """

    omega: float
    amplitude: float
    mean: float
    period: float
    n_periods: int
    period_spread: float
    amplitude_spread: float
    t_start: float
    t_end: float

    def to_dict(self) -> dict:
        """The JSON form used by ``gtsctl limit-cycle``."""
        return {"omega": self.omega, "amplitude": self.amplitude, "mean": self.mean, "period": self.period,
                "n_periods": self.n_periods, "period_spread": self.period_spread,
                "amplitude_spread": self.amplitude_spread}


@dataclasses.dataclass(frozen=True)
class CycleDetection:
    """Outcome of :func:`detect_cycle`.

    ``status`` is ``'cycle'`` (then ``cycle`` is set), ``'equilibrium'`` (the signal
    settled), ``'diverged'`` (it grew without bound or became non-finite) or
    ``'not converged'`` (oscillating, but periods/amplitudes still drift: run longer).
    ``message`` says why in one line.

    Attributes
    ----------
    status : {'cycle', 'equilibrium', 'diverged', 'not converged'}
        What the tail of the signal does.
    cycle : SimulatedCycle or None
        The measured orbit (status ``'cycle'`` only).
    message : str
        One line: why this status (the spreads, the decay, the limit exceeded).

    See Also
    --------
    detect_cycle : makes it.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 60.0, 6001)
    >>> detect_cycle(t, np.exp(-0.2 * t) * np.sin(2.0 * t)).status   # damped: amplitude e^(-0.2 t)
    'equilibrium'
    >>> detect_cycle(t, np.exp(0.3 * t) * np.sin(2.0 * t)).message   # e^(0.3 60) = 6.6e7 > 1e6
    '|signal| exceeded 1e+06 or became non-finite'
    """

    status: str
    cycle: SimulatedCycle | None
    message: str


def _upward_crossings(t, s, level, band):
    """Times where ``s`` crosses ``level`` upwards after having been below ``level - band``."""
    armed = False
    out = []
    below = s < level - band
    for i in range(1, len(s)):
        if below[i - 1]:
            armed = True
        if armed and s[i - 1] < level <= s[i]:
            lam = (level - s[i - 1]) / (s[i] - s[i - 1])
            out.append(t[i - 1] + lam * (t[i] - t[i - 1]))
            armed = False
    return np.array(out)


def detect_cycle(t, s, settle_fraction: float = 0.5, n_periods: int = 5, rel_tol: float = 0.01,
                 amplitude_floor: float = 1e-9, divergence_limit: float = 1e6, section=None) -> CycleDetection:
    """Detect and measure a periodic orbit in the tail of a sampled signal.

    Parameters
    ----------
    t, s : array_like
        Sample times [s] (increasing) and the signal.  Sample densely: at least
        ~50 samples per period.
    settle_fraction : float
        Fraction of the record discarded as transient (0 <= f < 1).
    n_periods : int
        Number of last whole periods measured (>= 2).
    rel_tol : float
        Largest accepted (max - min)/mean of those periods and of their amplitudes.
    amplitude_floor : float
        Peak-to-peak below ``2 * amplitude_floor`` in the tail counts as an equilibrium.
    divergence_limit : float
        ``|s|`` above this (or non-finite) counts as divergence.
    section : array_like, optional
        The signal whose upward crossings define the Poincare section (default ``s``).
        A smooth state (e.g. the load angle) gives one crossing per period even when
        ``s`` rings within the period (stick-slip).

    Returns
    -------
    CycleDetection

    Raises
    ------
    GtsctlInputError
        ``t`` and ``s`` of different shapes or under 10 samples, ``settle_fraction`` outside
        [0, 1), ``n_periods`` < 2, a ``section`` of another shape.

    See Also
    --------
    simulate_pid_loop : detects the cycle of the mesh angle q with it.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 60.0, 6001)               # 100 samples per period of pi s
    >>> det = detect_cycle(t, 0.3 + 0.1 * np.sin(2.0 * t))
    >>> det.status, round(det.cycle.omega, 6), round(det.cycle.amplitude, 4)   # closed form: 2 rad/s, 0.1
    ('cycle', 2.0, 0.1)
    >>> detect_cycle(t, 0.1 * np.sin(2.0 * t) * (1 + 0.01 * t)).status          # still growing 1 % per second
    'not converged'
    """
    t = np.asarray(t, dtype=float)
    s = np.asarray(s, dtype=float)
    if t.shape != s.shape or t.ndim != 1 or t.size < 10:
        raise GtsctlInputError("t and s must be 1-D arrays of the same length (>= 10 samples)")
    if not (0.0 <= settle_fraction < 1.0):
        raise GtsctlInputError(f"settle_fraction = {settle_fraction!r} must be in [0, 1)")
    if n_periods < 2:
        raise GtsctlInputError(f"n_periods = {n_periods!r} must be >= 2")
    if not np.all(np.isfinite(s)) or np.max(np.abs(s)) > divergence_limit:
        return CycleDetection("diverged", None, f"|signal| exceeded {divergence_limit:g} or became non-finite")
    sec = s if section is None else np.asarray(section, dtype=float)
    if sec.shape != s.shape:
        raise GtsctlInputError("section must have the shape of s")
    if not np.all(np.isfinite(sec)):
        return CycleDetection("diverged", None, "the section signal became non-finite")
    tail = t >= t[0] + settle_fraction * (t[-1] - t[0])
    tt, ss, xx = t[tail], s[tail], sec[tail]
    ptp = float(np.ptp(ss))
    if ptp <= 2.0 * amplitude_floor:
        return CycleDetection("equilibrium", None, f"peak-to-peak {ptp:.3g} in the tail: the signal settled")
    # a decaying oscillation: the last quarter much smaller than the first quarter of the tail
    q = len(ss) // 4
    ptp_first, ptp_last = float(np.ptp(ss[:q])), float(np.ptp(ss[-q:]))
    level = 0.5 * (float(np.max(xx[-q:])) + float(np.min(xx[-q:])))
    cross = _upward_crossings(tt, xx, level, 0.25 * float(np.ptp(xx[-q:])))
    if cross.size < n_periods + 1:
        if ptp_last < 0.5 * ptp_first:
            return CycleDetection("equilibrium", None,
                                  f"oscillation decays (peak-to-peak {ptp_first:.3g} -> {ptp_last:.3g}), too few periods")
        return CycleDetection("not converged", None,
                              f"only {max(cross.size - 1, 0)} whole period(s) in the tail; run longer")
    c = cross[-(n_periods + 1):]
    periods = np.diff(c)
    amps = np.empty(n_periods)
    for k in range(n_periods):
        m = (tt >= c[k]) & (tt <= c[k + 1])
        amps[k] = 0.5 * np.ptp(ss[m])
    p_spread = float(np.ptp(periods) / np.mean(periods))
    a_spread = float(np.ptp(amps) / np.mean(amps))
    if ptp_last < 0.5 * ptp_first and a_spread > rel_tol:
        return CycleDetection("equilibrium", None, f"oscillation decays (amplitude spread {a_spread:.3g})")
    if p_spread > rel_tol or a_spread > rel_tol:
        return CycleDetection("not converged", None,
                              f"period spread {p_spread:.3g}, amplitude spread {a_spread:.3g} > {rel_tol:g}; run longer")
    m = (tt >= c[0]) & (tt <= c[-1])
    tm, sm = tt[m], ss[m]
    # mean over exactly the whole periods: trapezoid plus the slivers to the crossing times
    # mean over the whole periods (the slivers to the crossing times are below one sample)
    mean = float(np.trapezoid(sm, tm) / (tm[-1] - tm[0]))
    period = float(np.mean(periods))
    cyc = SimulatedCycle(omega=2.0 * math.pi / period, amplitude=float(np.mean(amps)), mean=mean, period=period,
                         n_periods=n_periods, period_spread=p_spread, amplitude_spread=a_spread,
                         t_start=float(c[0]), t_end=float(c[-1]))
    return CycleDetection("cycle", cyc, f"{n_periods} periods agree to {max(p_spread, a_spread):.2g}")


DEFAULT_MAX_NFEV = 2_000_000
"""Default evaluation budget of :func:`simulate_pid_loop` (CLI ``--max-nfev``, a sweep's ``study.max_nfev``)."""
MAX_NFEV_LIMIT = 10**9
"""Largest evaluation budget accepted by the CLI's ``--max-nfev`` and a sweep's ``study.max_nfev`` (a budget,
not a goal: ~1e9 evaluations are hours)."""
BUDGET_ADVICE = "CLI --max-nfev raises it, or shorten --t-final"
"""The end of the message of a spent budget; a caller with other option names (a sweep) replaces it."""


@new_form("simulate_pid_loop(loop, x0, t_final, *, t_eval=None, method='RK45', ...)", positional=3,
          renamed={"samples_per_second": "t_eval"})
def simulate_pid_loop(loop, x0=None, t_final: float = 200.0, *, t_eval=None,
                      max_step: float | None = None, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
                      method: str = "RK45", max_nfev: int = DEFAULT_MAX_NFEV, backend: str = "auto",
                      **detect_kw) -> GtsResponse:
    """Simulate a PID loop event-exactly on the hybrid engine and detect the cycle of ``q``.

    The loop is the physical plant's declaration (:mod:`gtsctl.models.hybrid_gts`: exact dead
    zone corners; omega_m = 0 with exact stiction (Stribeck) or Filippov sliding (two-line,
    the stick phase of eq. 3 with breakaway a1)) with the PID state z appended
    (:meth:`PIDLoop.engine_data`), run by :mod:`gtsctl.simulation.hybrid`.  The loop's
    Karnopp band ``v_stick`` plays no part: the motor sticks at omega_m = 0 exactly.

    Parameters
    ----------
    loop : PIDLoop
    x0 : sequence of 4 or 5 floats, optional
        Initial ``theta_l, omega_l, theta_m, omega_m`` [rad, rad/s] (and ``z`` [rad s],
        default 0).  Default: at rest at 0 (with the loop's reference r this is a step).
    t_final : float
        Simulated time [s].
    t_eval : int or sequence of float, optional
        Output times [s] within [0, t_final], or their number on [0, t_final] (default:
        40000 intervals over ``t_final``, at least 20 a second; was ``samples_per_second``).
    max_step : float, optional
        Largest solver step [s] (default: 10 mean output intervals); a guard is watched at the
        step ends, so this also bounds how fast a guard may cross twice unnoticed.
    rtol, atol : float
        Tolerances of the engine's RK45 (scipy's error control).
    method : str
        ``solve_ivp`` method of the scipy back end (the compiled one runs RK45).
    max_nfev : int
        Budget of right-hand-side evaluations (default 2e6, CLI ``--max-nfev``); the run
        stops with a message naming it when it is spent.
    backend : {'auto', 'numba', 'scipy'}
        The engine's back end ('auto': compiled when numba is installed).
    **detect_kw
        Passed to :func:`detect_cycle`; ``amplitude_floor`` defaults to 1e-6 of the gap.

    Returns
    -------
    GtsResponse
        The one time result: states ``theta_l .. omega_m, z``, outputs ``q``, ``tau``,
        ``mode``; ``detection`` (the cycle of q: ``cycle``), ``events``, ``switch_count``;
        ``status`` 'diverged' for a loop that diverged (the samples up to it).

    Raises
    ------
    GtsctlNumericalError
        If the evaluation budget is spent or the engine's chatter/Zeno guard trips (more
        than 50 events in 50 ms); before the run, if the contact oscillation
        (:func:`gtsctl.models.dynamics.contact_frequency`) is faster than
        :data:`~gtsctl.simulation.hybrid.trouble.RESOLVABLE_PERIOD` of ``t_final``
        (:func:`~gtsctl.simulation.hybrid.trouble.stiffness_problem`; a stiffness of 1e100: an overflow, not a
        divergence of the loop).  A state that diverges (beyond 1e8 or not finite) is the
        detection status ``'diverged'``, with the samples (states, q, mode) and the event
        counts up to it.

    See Also
    --------
    gtsctl.limit_cycles.pid_prediction.predict_pid_loop : the harmonic-balance prediction.
    compare : prediction against simulation.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop
    >>> sim = simulate_pid_loop(PIDLoop(TABLE1, PIDGains(1.0, 0.2, 0.02), r=1.0), t_final=100.0)
    >>> sim.detection.status, round(sim.cycle.omega, 2), sim.states.shape[0]
    ('cycle', 2.87, 5)
    """
    from gtsctl.models.dynamics import STATE_LIMIT
    from gtsctl.simulation.hybrid.gts import failure_message, gts_model, resolve_backend, run_gts
    from gtsctl.simulation.hybrid.trouble import stiffness_problem
    from gtsctl.simulation.hybrid.engine import ST_BUDGET, ST_DIVERGED, ST_OK
    from gtsctl.limit_cycles.pid_loop import PIDLoop  # here: pid_loop is the heavier import

    instance("loop", loop, PIDLoop)
    t_final = real_scalar("t_final", t_final, positive=True)
    max_nfev = integer("max_nfev", max_nfev, minimum=1)
    if max_step is not None:
        max_step = real_scalar("max_step", max_step, positive=True)
    rtol = real_scalar("rtol", rtol, positive=True)
    atol = real_scalar("atol", atol, positive=True)
    y0 = np.zeros(5)
    if x0 is not None:
        if isinstance(x0, (str, bytes)) or np.asarray(x0).dtype.kind not in "iuf":
            raise GtsctlTypeError(f"x0 = {shown(x0)} must be 4 or 5 numbers (got {type(x0).__name__})")
        x0 = np.asarray(x0, dtype=float).ravel()
        if x0.size not in (4, 5) or not np.all(np.isfinite(x0)):
            raise GtsctlInputError(f"x0 = {shown(x0)} must be 4 or 5 finite numbers (theta_l, omega_l, theta_m, omega_m[, z])")
        if np.max(np.abs(x0)) > STATE_LIMIT:  # as simulate() and linearize(): diverged at once otherwise (issue 21)
            raise GtsctlInputError(f"x0 = {x0.tolist()!r} is beyond the state limit {STATE_LIMIT:g} [rad, rad/s]")
        y0[: x0.size] = x0
    rate = max(20.0, 40000.0 / t_final)  # the default: 40000 intervals, at least 20 a second
    given = t_eval is not None
    t_eval = output_times(t_eval, t_final, default=int(math.ceil(t_final * rate)) + 1)
    if max_step is None:
        max_step = 10.0 * (t_eval[-1] - t_eval[0]) / (t_eval.size - 1) if given else 10.0 / rate
    why = stiffness_problem(loop.params.vector(), t_final)  # the one rule (trouble.stiffness_problem)
    if why:
        raise GtsctlNumericalError(why)
    model = gts_model("physical")
    d = loop.engine_data()
    kind = resolve_backend(backend)
    raw = run_gts(model, d, y0, t_eval, 0.0, t_final, backend=kind, method=method, rtol=rtol, atol=atol,
                  max_step=max_step, max_nfev=max_nfev, state_limit=STATE_LIMIT)
    if raw.status == ST_BUDGET:
        raise GtsctlNumericalError(
            f"evaluation budget max_nfev = {max_nfev} spent at t = {raw.t_stop:.4g} s of {t_final:g} s "
            f"(friction {loop.friction!r}); {BUDGET_ADVICE}")
    timeline = [(t, old, new, model.guard_names[g]) for t, old, new, g in raw.events]
    if raw.status == ST_DIVERGED:  # an unstable loop is an outcome, not a failure: the samples up to it
        if raw.t.size:
            t, y, mode = raw.t, raw.x, raw.codes.astype(int)
        else:  # diverged before the first sample: the initial state, in the mode the engine was in
            t, y, mode = t_eval[:1], y0[:, None], np.array([model.code(int(raw.mode), d)], dtype=int)
        det = CycleDetection("diverged", None, f"the loop diverged: |state| > {STATE_LIMIT:g} or not finite at "
                                               f"t = {raw.t_stop:.6g} s")
        return _response(loop, t, y, mode, det, raw, timeline, "diverged", y0, method, rtol, atol)
    if raw.status != ST_OK:
        raise GtsctlNumericalError(f"PID loop simulation: {failure_message(raw, model, d, max_nfev, STATE_LIMIT, 1000.0, 50)}")
    y = raw.x
    q = loop.mesh_angle(y)
    p = loop.params
    detect_kw.setdefault("amplitude_floor", 1e-6 * max(p.alpha_r + p.alpha_l, 1e-6))
    detect_kw.setdefault("section", y[0])  # Poincare section on the load angle
    det = detect_cycle(raw.t, q, **detect_kw)
    return _response(loop, raw.t, y, raw.codes.astype(int), det, raw, timeline, "ok", y0, method, rtol, atol)


def _response(loop, t, y, mode, det, raw, timeline, status, y0, method, rtol, atol) -> GtsResponse:
    """The :class:`~gtsctl.simulation.response.GtsResponse` of a PID-loop run, from the engine's ``RawRun``:
    states theta_l .. omega_m and z, outputs the states, ``q``, ``tau`` (the law on the states) and ``mode``."""
    from gtsctl.models.registry import STATE_NAMES

    outputs = {"q": loop.mesh_angle(y), "tau": np.asarray(loop.torque(y), dtype=float), "mode": mode}
    g = loop.gains
    scenario = f"PID loop Kp={g.kp:g}, Ki={g.ki:g}, Kd={g.kd:g}, {loop.friction} friction, r = {loop.r:g} rad: {det.status}"
    stats = {"nfev": int(raw.nfev), "segments": int(raw.n_segments), "method": method if raw.backend == "scipy"
             else "RK45", "rtol": float(rtol), "atol": float(atol), "t_stop": float(raw.t_stop)}
    message = det.message if status == "ok" else det.message
    return time_response(t, y, outputs, r=float(loop.r), state_names=list(STATE_NAMES) + ["z"], scenario=scenario,
                         sysname="pid_loop", engine="events", backend=raw.backend, status=status, message=message,
                         events=timeline, stats=stats, knots=raw.knots, plant="physical", friction=loop.friction,
                         controller=f"PID Kp={g.kp:g}, Ki={g.ki:g}, Kd={g.kd:g}", x0=y0, loop=loop, detection=det)


LoopSimulation = GtsResponse  # (the old name, for one release: docs/vocabulary.md)


@dataclasses.dataclass(frozen=True)
class Comparison:
    """Harmonic-balance prediction vs simulation of one loop.

    ``rel_err_*`` are (predicted - simulated)/simulated for the predicted stable cycle
    closest in amplitude to the simulated one (None when either side has no cycle).
    ``rel_err_mean`` compares the predicted bias with the simulated mean relative to
    the simulated amplitude (the mean may be 0).

    Attributes
    ----------
    predicted : list of PredictedCycle
        The harmonic-balance cycles (stable and unstable).
    simulated : SimulatedCycle or None
        The cycle of the simulation, if it found one.
    status : str
        The simulation's detection status (:class:`CycleDetection`).
    rel_err_omega, rel_err_amplitude : float or None
        (predicted - simulated)/simulated [-].
    rel_err_mean : float or None
        (predicted bias - simulated mean)/simulated amplitude [-].

    See Also
    --------
    compare : makes it.

    Examples
    --------
    README limit-cycle table, row 2 (Table 1 gaps, Kp 1, Ki 0.2, Kd 0.02): simulated 0.006355 rad,
    2.871 rad/s; error +5.3 % / +1.6 %.

    >>> from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop
    >>> from gtsctl.limit_cycles.pid_prediction import predict_pid_loop
    >>> from gtsctl.params import TABLE1
    >>> loop = PIDLoop(TABLE1, PIDGains(1.0, 0.2, 0.02), r=1.0)
    >>> compare(predict_pid_loop(loop), simulate_pid_loop(loop, t_final=100.0))
    Comparison(1 predicted, simulated A=0.006355 omega=2.871 (cycle); error A +5.3 %, omega +1.6 %)
    """

    predicted: list
    simulated: SimulatedCycle | None
    status: str
    rel_err_omega: float | None
    rel_err_amplitude: float | None
    rel_err_mean: float | None

    def to_dict(self) -> dict:
        return {"predicted": [c.to_dict() for c in self.predicted],
                "simulated": None if self.simulated is None else self.simulated.to_dict(),
                "simulation_status": self.status,
                "rel_err": {"omega": self.rel_err_omega, "amplitude": self.rel_err_amplitude,
                            "mean_over_amplitude": self.rel_err_mean}}

    def _errors(self) -> str:
        if self.rel_err_amplitude is None:
            return "no error (a side has no cycle)"
        return f"error A {100 * self.rel_err_amplitude:+.1f} %, omega {100 * self.rel_err_omega:+.1f} %"

    def __repr__(self) -> str:
        sim = "none" if self.simulated is None else f"A={self.simulated.amplitude:.4g} omega={self.simulated.omega:.4g}"
        return (f"Comparison({len(self.predicted)} predicted, simulated {sim} ({self.status}); {self._errors()})")

    def _repr_html_(self) -> str:
        rows = {f"predicted {i + 1}": repr(c) for i, c in enumerate(self.predicted)} or {"predicted": "no cycle"}
        rows["simulated"] = "none" if self.simulated is None else (
            f"A = {self.simulated.amplitude:.6g}, omega = {self.simulated.omega:.6g} rad/s")
        rows["simulation status"] = self.status
        rows["errors"] = self._errors()
        return html_summary("Prediction vs simulation", rows)


def compare(prediction, simulation: GtsResponse) -> Comparison:
    """Pair the predicted cycles (a :class:`~gtsctl.limit_cycles.harmonic_balance.HarmonicBalanceResult`) with a simulation.

    The simulated cycle is paired with the predicted stable cycle closest to it in amplitude.

    Parameters
    ----------
    prediction : HarmonicBalanceResult
        E.g. from :func:`~gtsctl.limit_cycles.pid_prediction.predict_pid_loop`.
    simulation : GtsResponse
        E.g. from :func:`simulate_pid_loop` (its ``cycle`` and detection status are used).

    Returns
    -------
    Comparison

    See Also
    --------
    gtsctl.limit_cycles.pid_prediction.predict_pid_loop, simulate_pid_loop

    Examples
    --------
    README limit-cycle table, row 2 (Table 1 gaps, Kp 1, Ki 0.2, Kd 0.02): predicted 0.006695 rad,
    2.917 rad/s; simulated 0.006355, 2.871; error +5.3 % / +1.6 %.

    >>> from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop
    >>> from gtsctl.limit_cycles.pid_prediction import predict_pid_loop
    >>> from gtsctl.params import TABLE1
    >>> loop = PIDLoop(TABLE1, PIDGains(1.0, 0.2, 0.02), r=1.0)
    >>> c = compare(predict_pid_loop(loop), simulate_pid_loop(loop, t_final=100.0))
    >>> round(100 * c.rel_err_amplitude, 1), round(100 * c.rel_err_omega, 1)
    (5.3, 1.6)
    """
    pred = list(prediction.cycles)
    sim = simulation.cycle
    eo = ea = em = None
    stable = [c for c in pred if c.stable]
    if sim is not None and stable:
        c = min(stable, key=lambda c: abs(c.amplitude - sim.amplitude))
        eo = (c.omega - sim.omega) / sim.omega
        ea = (c.amplitude - sim.amplitude) / sim.amplitude
        em = (c.bias - sim.mean) / sim.amplitude
    return Comparison(predicted=pred, simulated=sim, status=simulation.detection.status,
                      rel_err_omega=eo, rel_err_amplitude=ea, rel_err_mean=em)
