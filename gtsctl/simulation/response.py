"""The one time-result class of gtsctl: :class:`GtsResponse`.

Longer than 500 lines: one class in place of five (SimulationResult, FastResult,
EventSimResult, LoopSimulation, a batch's trace), with python-control's names, its numpydoc
attributes and runnable examples, and the one builder every entry point calls; the plot is
apart (:mod:`gtsctl.simulation.response_plot`).

Every entry point that runs the plant in time returns it -- :func:`~gtsctl.simulation.simulator.simulate`,
:meth:`~gtsctl.simulation.fastpath.FastClosedLoop.simulate`,
:func:`~gtsctl.simulation.events.simulate_events`,
:func:`~gtsctl.limit_cycles.detection.simulate_pid_loop` -- and a
:class:`~gtsctl.simulation.batch.BatchResult` holds one per run (``batch[i]``).  It has
python-control's ``TimeResponseData`` names and layout, and ``.to_timeresponse()`` gives that
very class (docs/vocabulary.md says why it is not a subclass: python-control's import):

* states ``theta_l, omega_l, theta_m, omega_m`` [rad, rad/s] (eq. 16), then the
  controller's states where there are any (``z``, the PID integral [rad s]; a user's outer loop);
* outputs: the states, then ``tau`` [N m], ``q`` [rad], ``T_mesh`` [N m], ``mode`` (bit
  flags of :mod:`gtsctl.models.dynamics`) and whatever else the engine records
  (``fl_status``, ``z1..z4`` of eq. 21);
* input ``r`` [rad], the constant reference (none for a constant-torque run);
* python-control's ``success`` and ``message``, and what it has not: ``engine``,
  ``backend``, ``status``, ``events`` (the timeline), ``switch_count``, ``stats`` (solver
  statistics), ``metrics`` (a property) and ``scenario``.

The metrics come from the solution where the engine gives one (``dense``: the dense output
inside every solver step, :mod:`gtsctl.simulation.metrics`), else from the samples;
``metrics['metrics_from']`` says which.  :meth:`GtsResponse.plot` draws the load angle
against r, the torque and the mode (tick labels are mode names), titled with the scenario,
and returns a ``control.ControlPlot``; ``.to_pandas()`` has python-control's columns.
"""

from __future__ import annotations

import collections
import math
from typing import Any, Mapping, NamedTuple, Sequence

import numpy as np

from gtsctl.errors import GtsctlTypeError
from gtsctl.vocabulary import moved_attribute
from gtsctl.models.registry import STATE_NAMES  # the plant states of every time response (eq. 16)
from gtsctl.simulation.response_plot import plot_response

__all__ = ["STATE_NAMES", "Event", "Metrics", "Signals", "GtsResponse", "time_response", "plot_response", "sampled_switches"]


class Event(NamedTuple):
    """One entry of the mode timeline: time [s], mode codes before/after, guard name.

    Attributes
    ----------
    t : float
        Event time [s].
    old_mode, new_mode : int
        Mode codes (bit flags of :mod:`gtsctl.models.dynamics`) before and after.
    guard : str
        The guard that fired, e.g. 'gap closes (q = alpha_r)'.

    See Also
    --------
    GtsResponse.events, GtsResponse.event_times

    Examples
    --------
    >>> Event(0.5, 0, 1, "gap closes (q = alpha_r)").new_mode
    1
    """

    t: float
    old_mode: int
    new_mode: int
    guard: str


class Metrics(dict):
    """The metrics of a run, a dict (``resp.metrics['settling_time']``).

    Calling it is the old form (``res.metrics()``, when it was a method of the five result
    classes): one line naming the new one.

    Parameters
    ----------
    *args, **kwargs
        As ``dict``: the metric names and values.

    See Also
    --------
    GtsResponse.metrics : the keys, and where each value comes from.

    Examples
    --------
    >>> m = Metrics(settling_time=1.5)
    >>> m["settling_time"]
    1.5
    >>> m()
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlTypeError: metrics is a property now (a dict): res.metrics['settling_time'], not res.metrics() (docs/vocabulary.md)
    """

    def __call__(self, *args, **kwargs):
        raise GtsctlTypeError("metrics is a property now (a dict): res.metrics['settling_time'], not res.metrics() "
                              "(docs/vocabulary.md)")


class Signals(np.ndarray):
    """Signal rows that can be read by name, as python-control's ``NamedSignal``: ``sig['tau']``.

    An ndarray (rows are signals, the last axis time); a name, or a list of names, picks
    rows; anything else indexes as numpy does.  Build one with :meth:`Signals.named`.

    Parameters
    ----------
    rows : ndarray, shape (n_signals, ...)
        The signals, one a row (``named(rows, labels)``).
    labels : sequence of str
        Their names, in row order.

    See Also
    --------
    GtsResponse.outputs, GtsResponse.states : where they are used.
    control.NamedSignal : python-control's (the same indexing by name).

    Examples
    --------
    >>> sig = Signals.named(np.array([[0.0, 1.0], [2.0, 3.0]]), ["a", "b"])
    >>> sig["b"].tolist(), sig[["b", "a"]].shape, float(sig[0, 1])
    ([2.0, 3.0], (2, 2), 1.0)
    """

    labels: list

    @classmethod
    def named(cls, rows: np.ndarray, labels: Sequence[str]) -> Signals:
        """``rows`` (a view, not a copy) with the names ``labels``."""
        out = np.asarray(rows).view(cls)
        out.labels = list(labels)
        return out

    def __array_finalize__(self, obj):
        self.labels = getattr(obj, "labels", [])

    def _row(self, name: str) -> int:
        try:
            return self.labels.index(name)
        except ValueError:
            raise KeyError(f"unknown signal {name!r}; the signals are {self.labels}") from None

    def __getitem__(self, key):
        if isinstance(key, str):
            return np.asarray(self)[self._row(key)]
        if isinstance(key, list) and key and all(isinstance(k, str) for k in key):
            return np.asarray(self)[[self._row(k) for k in key]]
        return np.asarray(self)[key]


class GtsResponse:
    """The one gtsctl time result: the names of ``control.TimeResponseData``, plus the run's
    engine, events and metrics.

    Returned by every time-domain entry point (module notes); build one from arrays with
    :func:`time_response`.  python-control's attributes are all here with their meaning
    (``time``/``t``, ``outputs``/``y``, ``states``/``x``, ``inputs``/``u``, the labels,
    ``ntraces``, ``success``, ``message``, ``to_pandas()``), and :meth:`to_timeresponse`
    gives the very ``control.TimeResponseData`` (python-control is imported only then:
    docs/vocabulary.md says why this is not a subclass).  Signals are read by name
    (``resp.outputs['tau']``) or as the properties below.

    Parameters
    ----------
    time : array_like, shape (n,)
        Times [s].
    outputs : array_like, shape (ny, n) or (ny, N, n)
        Output rows (the states first), or N traces of them.
    states : array_like, shape (nx, n) or (nx, N, n)
    inputs : array_like, shape (1, n) or (1, N, n), optional
        The reference r.
    output_labels, state_labels, input_labels, trace_labels : list of str
    title, sysname : str
    message : str
    **run
        The attributes below.

    Attributes
    ----------
    engine : str
        What ran the loop: 'events' (the event-exact hybrid engine) or 'ivp' (a
        state-decided right-hand side); None when unknown.
    backend : str
        'numba', 'scipy' or 'python-control' (``input_output_response``).
    status : str
        'ok', or how the run ended (:data:`gtsctl.simulation.status.STATUS_NAMES`:
        'chattering', 'diverged', ...); ``success`` is ``status == 'ok'``.
    events : tuple of Event or None
        The mode timeline (t, old code, new code, guard); None where the engine records none
        (engine 'ivp'; a batch run, which keeps the counts only).
    switch_count : int
        Mode switches: exact (events that change the mode code) for engine 'events', counted
        between samples for 'ivp' (``metrics['switch_count_on']`` says which).
    stats : dict
        Solver statistics: ``nfev`` (right-hand-side evaluations), ``segments``, ``method``
        (the integrator), ``rtol``, ``atol``, ``t_stop`` [s], and where known
        ``n_accepted``, ``n_rejected``, ``wall_time`` [s].
    r : float or None
        The constant reference [rad] (input ``r``), None without one.
    scenario : str
        One line naming the plant, friction, controller and reference (the plot title).
    plant, friction, controller : str
        What was simulated ('physical', 'stribeck', 'fl' or a description of the controller).
    x0 : ndarray or None
        The initial state as given.
    dense : DenseTrace, callable or None
        theta_l, omega_l and tau read off the dense solution inside every solver step (a
        callable: built by it on first use); the
        metrics come from it when it is there.
    knots : ndarray or None
        Ends of the solver's accepted steps and the event times (where the pieces of the
        dense solution join; engine 'events').
    loop : object or None
        The loop that ran (:class:`~gtsctl.simulation.fastpath.FastClosedLoop`,
        :class:`~gtsctl.limit_cycles.pid_loop.PIDLoop`).
    detection : CycleDetection or None
        The cycle found in ``q`` (:func:`~gtsctl.limit_cycles.detection.simulate_pid_loop`).
    setup : dict
        The controller's settings for :meth:`summary` (``poles``, ``tau_max``, ``open_loop_torque``).

    ``metrics`` (a mapping) replaces the metrics computed from the run; ``metrics_update``
    replaces some of them (a batch run's values from the dense solution).

    See Also
    --------
    time_response : builds one from arrays.
    control.TimeResponseData : what :meth:`to_timeresponse` gives (``time_response_plot``, ...).

    Examples
    --------
    >>> resp = time_response([0.0, 1.0], [[0, 1], [0, 0], [0, 10], [0, 0]], {"tau": [1.0, 0.0]}, r=1.0,
    ...                      scenario="a ramp")
    >>> resp.metrics["steady_state_error"], resp.scenario, resp.success
    (0.0, 'a ramp', True)
    >>> resp.outputs["tau"].tolist(), resp.theta_l.tolist()
    ([1.0, 0.0], [0.0, 1.0])
    """

    def __init__(self, time, outputs, states=None, inputs=None, *, output_labels: Sequence[str] = (),
                 state_labels: Sequence[str] = (), input_labels: Sequence[str] = (),
                 trace_labels: Sequence[str] | None = None, title: str = "", sysname: str = "",
                 message: str | None = None, metrics: Mapping | None = None, scenario: str = "",
                 engine: str | None = None,
                 backend: str = "", status: str = "ok", events: Sequence | None = None,
                 switch_count: int | None = None, stats: Mapping | None = None, r: float | None = None,
                 dense=None, knots=None, plant: str = "", friction: str = "", controller: str = "", x0=None,
                 loop: Any = None, detection: Any = None, setup: Mapping | None = None,
                 metrics_update: Mapping | None = None):
        self.t = np.asarray(time, dtype=float)
        self.y = np.asarray(outputs, dtype=float)
        self.x = None if states is None else np.asarray(states, dtype=float)
        self.u = None if inputs is None else np.asarray(inputs, dtype=float)
        self.ntraces = int(self.y.shape[1]) if self.y.ndim == 3 else 0
        self.output_labels, self.state_labels = list(output_labels), list(state_labels)
        self.input_labels = list(input_labels) if self.u is not None else []
        self.trace_labels = list(trace_labels) if self.ntraces else None
        if len(self.output_labels) != self.y.shape[0] or (self.x is not None and len(self.state_labels) != self.x.shape[0]):
            raise ValueError(f"{self.y.shape[0]} output rows for {len(self.output_labels)} labels, "
                             f"{0 if self.x is None else self.x.shape[0]} state rows for {len(self.state_labels)}")
        self.title, self.sysname, self.message = title, sysname, message
        self.scenario = scenario
        self.engine, self.backend, self.status = engine, backend, status
        self.events = None if events is None else tuple(Event(float(t), int(a), int(b), str(g))
                                                        for t, a, b, g in events)
        self.stats = dict(stats or {})
        self.r = None if r is None or (isinstance(r, float) and math.isnan(r)) else r
        self._dense, self.knots = dense, knots
        self.plant, self.friction, self.controller = plant, friction, controller
        self.x0 = None if x0 is None else np.asarray(x0, dtype=float)
        self.loop, self.detection = loop, detection
        self.setup = dict(setup or {})
        if switch_count is None:
            switch_count = (sum(1 for e in self.events if e.old_mode != e.new_mode) if self.events is not None
                            else sampled_switches(self.y[self.output_labels.index("mode")])
                            if "mode" in self.output_labels and not self.ntraces else None)
        self.switch_count = switch_count
        self._metrics = dict(metrics) if metrics is not None else None
        if metrics_update:  # values the caller knows better (a batch run's dense-solution metrics)
            self._metrics = {**self.metrics, **metrics_update}

    # -- python-control's names -------------------------------------------------------
    @property
    def time(self) -> np.ndarray:
        """Times [s] (python-control's name; ``t`` is the same array)."""
        return self.t

    @property
    def outputs(self) -> Signals:
        """Output rows (the states first, then ``tau``, ``q``, ...), readable by name: ``outputs['tau']``."""
        return Signals.named(self.y, self.output_labels)

    @property
    def states(self) -> Signals:
        """State rows ``theta_l, omega_l, theta_m, omega_m`` (and the controller's), readable by name."""
        return Signals.named(self.x, self.state_labels)

    @property
    def inputs(self) -> Signals | None:
        """The input row ``r`` (None without a reference)."""
        return None if self.u is None else Signals.named(self.u, self.input_labels)

    @property
    def noutputs(self) -> int:
        """Number of outputs."""
        return len(self.output_labels)

    @property
    def nstates(self) -> int:
        """Number of states."""
        return len(self.state_labels)

    @property
    def ninputs(self) -> int:
        """Number of inputs (1 with a reference r, else 0)."""
        return len(self.input_labels)

    @property
    def success(self) -> bool:
        """True if the run reached its end (python-control's name; ``status == 'ok'``)."""
        return self.status == "ok"

    def __getattr__(self, name: str):
        # only for a missing attribute: a moved one answers with where it is now (gtsctl.vocabulary)
        if name.startswith("__") or name == "_dense":  # pickle's probes on a bare instance
            raise AttributeError(name)
        raise moved_attribute(type(self).__name__, name)

    @property
    def dense(self):
        """The DenseTrace the metrics read (None: the samples), built on first use where the run
        left a way to build it (simulate_events: the same run sampled on the metric grid)."""
        if callable(self._dense):
            self._dense = self._dense()
        return self._dense

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_dense"] = self.dense  # a pending trace is built: the result pickles without its run
        return state

    # -- signals by name ----------------------------------------------------------------
    def _signal(self, name: str):
        if name not in self.output_labels:
            return None
        return self.y[self.output_labels.index(name)]

    @property
    def theta_l(self) -> np.ndarray:
        """Load angle [rad]."""
        return self._signal("theta_l")

    @property
    def omega_l(self) -> np.ndarray:
        """Load speed [rad/s]."""
        return self._signal("omega_l")

    @property
    def theta_m(self) -> np.ndarray:
        """Motor angle [rad]."""
        return self._signal("theta_m")

    @property
    def omega_m(self) -> np.ndarray:
        """Motor speed [rad/s]."""
        return self._signal("omega_m")

    @property
    def tau(self) -> np.ndarray | None:
        """Motor torque [N m] (None if the run has no torque output)."""
        return self._signal("tau")

    @property
    def q(self) -> np.ndarray | None:
        """Backlash (mesh) angle theta_m - k_g theta_l [rad]."""
        return self._signal("q")

    @property
    def T_mesh(self) -> np.ndarray | None:
        """Torque through the mesh [N m], in each sample's frozen mode."""
        return self._signal("T_mesh")

    @property
    def mode(self) -> np.ndarray | None:
        """Mode code on the grid (bit flags of :mod:`gtsctl.models.dynamics`), integers."""
        m = self._signal("mode")
        return None if m is None else np.rint(m).astype(int)

    @property
    def fl_status(self) -> np.ndarray | None:
        """1 where the FL torque limit was active (None without the FL law)."""
        s = self._signal("fl_status")
        return None if s is None else np.rint(s).astype(int)

    # -- the run's outcome ------------------------------------------------------------
    @property
    def ok(self) -> bool:
        """True if the run reached its end (``status == 'ok'``)."""
        return self.status == "ok"

    @property
    def nfev(self) -> int | None:
        """Right-hand-side evaluations (``stats['nfev']``, scipy's name)."""
        return self.stats.get("nfev")

    @property
    def t_stop(self) -> float:
        """Last simulated time [s] (the end of the run for status 'ok')."""
        return float(self.stats.get("t_stop", self.t[-1]))

    @property
    def cycle(self):
        """The limit cycle measured in ``q`` (a ``SimulatedCycle``), or None."""
        return None if self.detection is None else self.detection.cycle

    def event_times(self, guard: str | None = None) -> np.ndarray:
        """Times [s] of the events, optionally only those whose guard name starts with ``guard``."""
        return np.array([e.t for e in self.events or () if guard is None or e.guard.startswith(guard)])

    def guard_counts(self) -> dict[str, int]:
        """How many events each guard caused."""
        return dict(collections.Counter(e.guard for e in self.events or ()))

    # -- metrics ----------------------------------------------------------------------
    @property
    def metrics(self) -> Metrics:
        """The run's metrics, a dict.

        ``settling_time`` [s] (2 % band; None if not settled or without r),
        ``steady_state_error`` r - theta_l(t_end) [rad] (None without r), ``overshoot`` [rad]
        beyond r (None without a step), ``max_abs_tau`` [N m], ``metrics_from`` ('solution':
        the dense solution, independent of the output grid; 'output samples' otherwise),
        ``switch_count``, ``switch_count_on`` ('events' or 'output grid'), ``events`` (the
        engine's events; None without an event engine), ``status``; a PID loop's cycle
        ``amplitude`` [rad], ``omega`` [rad/s] and ``cycle`` (the detection status).
        Arrays of one value per trace for a batch's multi-trace response.
        """
        if self._metrics is None:
            self._metrics = _run_metrics(self)
        return Metrics(self._metrics)

    def summary(self) -> dict:
        """JSON-ready metrics, the scenario and the solver statistics.

        Keys: ``t_final`` [s], ``final_state``, ``load_angle_final`` [rad], the
        :attr:`metrics` (numbers), ``plant``, ``controller``, ``engine``, ``friction``,
        ``reference``, ``x0``, ``points``, the controller's settings (``poles``, ``tau_max``,
        ``torque_limit_active_fraction`` for the FL law; ``open_loop_torque``) and ``solver``
        (:attr:`stats`).
        """
        m = self.metrics
        final = [float(v) for v in np.asarray(self.x)[:4, -1]]
        out = {"t_final": float(self.t[-1]), "final_state": final, "load_angle_final": final[0]}
        out |= {k: _plain(v) for k, v in m.items()}
        out |= {"plant": self.plant, "controller": self.controller, "engine": self.engine, "friction": self.friction,
                "reference": None if self.r is None else float(self.r),
                "x0": None if self.x0 is None else [float(v) for v in self.x0], "points": int(self.t.size)}
        out |= {k: _plain(v) for k, v in self.setup.items()}
        if self.fl_status is not None and "tau_max" in self.setup:
            out["torque_limit_active_fraction"] = float(np.mean(self.fl_status == 1))
        out["solver"] = {k: _plain(v) for k, v in self.stats.items()}
        return out

    # -- output -----------------------------------------------------------------------
    def to_timeresponse(self):
        """The run as python-control's ``control.TimeResponseData`` (the same arrays and labels).

        So python-control's tools work on it (``ct.time_response_plot``, ``.outputs['tau']``).
        The gtsctl attributes (metrics, events, ...) stay on this object.
        """
        import control as ct

        kw = {}
        if self.u is not None:
            kw = {"inputs": self.u, "input_labels": self.input_labels}
        if self.ntraces:
            kw |= {"multi_trace": True, "trace_labels": self.trace_labels}
        return ct.TimeResponseData(self.t, self.y, states=self.x, output_labels=self.output_labels,
                                   state_labels=self.state_labels, issiso=False, title=self.title or self.scenario,
                                   sysname=self.sysname, plot_inputs=False, success=self.success,
                                   message=self.message, **kw)

    def to_pandas(self):
        """A table (pandas): columns ``time`` (``trace`` for several traces), the input ``r``, then
        every output -- python-control's ``TimeResponseData.to_pandas()`` columns, without
        importing python-control."""
        import pandas

        n = self.t.size
        data = {"time": np.tile(self.t, self.ntraces or 1)}
        if self.ntraces:
            data["trace"] = np.hstack([np.full(n, label) for label in self.trace_labels])
        for rows, labels in ((self.u, self.input_labels), (self.y, self.output_labels), (self.x, self.state_labels)):
            if rows is not None:
                data.update({name: rows[i].reshape(-1) for i, name in enumerate(labels)})
        return pandas.DataFrame(data)

    def to_csv(self, path):
        """Write columns ``t, theta_l, omega_l, theta_m, omega_m, tau, mode`` to ``path`` (atomically)
        or to a text stream (see :func:`gtsctl.simulation.output.write_csv`)."""
        from gtsctl.simulation.output import write_csv

        return write_csv(self, path)

    def plot(self, ax=None, signals: Sequence[str] | None = None):
        """Plot the run: load angle and r, torque, mode; a PID loop's ``q`` with its cycle.

        Parameters
        ----------
        ax : Axes, sequence of Axes, or None
            None: a new figure, one panel per signal (see :func:`plot_response`).
        signals : sequence of str, optional
            Output names, one panel each.  Default ``theta_l, tau, mode`` (those present);
            ``q`` for a run with a cycle detection (the periods measured shaded).

        Returns
        -------
        control.ControlPlot

        Notes
        -----
        Mode-changing events are drawn as grey lines on the ``mode`` panel.
        """
        return plot_response(self, ax=ax, signals=signals)

    # -- reprs ------------------------------------------------------------------------
    def _facts(self) -> dict:
        m = self.metrics
        ts = m.get("settling_time")
        rows = {"scenario": self.scenario or self.sysname,
                "t [s]": f"{self.t[0]:.3g} .. {self.t[-1]:.3g} ({self.t.size} points), status {self.status}"}
        if self.theta_l is not None and not self.ntraces:
            ref = "" if self.r is None else f" (r = {self.r:.6g})"
            rows["theta_l [rad]"] = f"{self.theta_l[0]:.6g} -> {self.theta_l[-1]:.6g}{ref}"
        if self.r is not None and not self.ntraces:
            rows["settling time (2 %)"] = "not settled" if ts is None else f"{ts:.3g} s"
        if m.get("max_abs_tau") is not None and not self.ntraces:
            rows["max |tau| [N m]"] = f"{m['max_abs_tau']:.4g} ({m['metrics_from']})"
        ev = m.get("events")
        rows["mode switches / events"] = f"{self.switch_count} / {'-' if ev is None else ev}"
        if self.cycle is not None:
            c = self.cycle
            rows["cycle of q"] = f"amplitude {c.amplitude:.6g} rad, omega {c.omega:.6g} rad/s, mean {c.mean:.4g} rad"
        elif self.detection is not None:
            rows["cycle of q"] = f"{self.detection.status}: {self.detection.message}"[:200]
        solver = [self.engine and f"engine {self.engine}", self.backend,
                  self.nfev is not None and f"{self.nfev} evaluations"]
        rows["solver"] = ", ".join(s for s in solver if s)
        return rows

    def _repr_html_(self) -> str:
        from gtsctl.reprs import html_summary

        return html_summary("Time response", self._facts())

    def __repr__(self) -> str:
        m = self.metrics
        run = [f"t = [{self.t[0]:.3g}, {self.t[-1]:.3g}] s ({self.t.size} points)"]
        if self.theta_l is not None and not self.ntraces:
            ref = "" if self.r is None else f" (r = {self.r:.6g})"
            run.append(f"theta_l {self.theta_l[0]:.6g} -> {self.theta_l[-1]:.6g} rad{ref}")
            if self.r is not None:
                ts = m.get("settling_time")
                run.append("not settled" if ts is None else f"settles in {ts:.3g} s")
        if m.get("max_abs_tau") is not None and not self.ntraces:
            run.append(f"max|tau| = {m['max_abs_tau']:.4g} N m")
        ev = m.get("events")
        run.append(f"switch_count = {self.switch_count}" + ("" if ev is None else f", events = {ev}"))
        lines = [f"GtsResponse({self.scenario or self.sysname}", "  " + ", ".join(run)]
        if self.cycle is not None:
            lines.append(f"  cycle of q: omega = {self.cycle.omega:.6g} rad/s, amplitude = {self.cycle.amplitude:.6g} rad")
        elif self.detection is not None:
            lines.append(f"  no cycle of q ({self.detection.status})")
        lines.append(f"  status {self.status!r}, engine {self.engine!r} ({self.backend}), nfev = {self.nfev})")
        return "\n".join(lines)


def _plain(v):
    """A JSON-ready value: numpy scalars as Python numbers."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return float(v) if isinstance(v, float) else v


def _run_metrics(resp: GtsResponse) -> dict:
    """The metrics of one trace: from ``resp.dense`` where there is one, else from the samples."""
    from gtsctl.simulation.metrics import (dense_overshoot, dense_settling_time, peak_abs_torque, sampled_overshoot,
                                           settling_time)

    r, theta, tau = resp.r, resp.theta_l, resp.tau
    ok = resp.status == "ok" or resp.events is not None  # a stopped event run: the samples up to the stop
    y0 = float(resp.x0[0]) if resp.x0 is not None else float(theta[0])
    dense = resp.dense
    m = {"settling_time": None, "steady_state_error": None, "overshoot": None}
    if r is not None and ok:
        if dense is not None:
            m["settling_time"] = dense_settling_time(dense, r)
            m["overshoot"] = dense_overshoot(dense, r, y0)
        else:
            m["settling_time"] = settling_time(resp.t, theta, r)
            m["overshoot"] = sampled_overshoot(theta, r, y0)
        m["steady_state_error"] = float(r - theta[-1])
    if dense is not None:
        m["max_abs_tau"] = peak_abs_torque(dense)[0]
    else:
        m["max_abs_tau"] = None if tau is None or not np.any(np.isfinite(tau)) else float(np.nanmax(np.abs(tau)))
    m["metrics_from"] = "solution" if dense is not None else "output samples"
    m["switch_count"] = resp.switch_count
    m["switch_count_on"] = "events" if resp.engine == "events" else "output grid"
    m["events"] = None if resp.events is None else len(resp.events)
    m["status"] = resp.status
    if resp.detection is not None:
        c = resp.detection.cycle
        m |= {"cycle": resp.detection.status, "amplitude": None if c is None else c.amplitude,
              "omega": None if c is None else c.omega}
    return m


def sampled_switches(mode: np.ndarray) -> int | np.ndarray:
    """Changes of ``mode`` between consecutive samples (last axis): a lower bound on the switch count.

    Parameters
    ----------
    mode : array_like of int, shape (n,) or (N, n)
        Mode codes on an output grid (one row per run).

    Returns
    -------
    int or ndarray of int, shape (N,)
        The number of sample-to-sample changes (switches between two samples that cancel
        are not seen; the event engine's ``switch_count`` is exact).

    See Also
    --------
    GtsResponse.switch_count

    Examples
    --------
    >>> sampled_switches([0, 0, 1, 1, 0])
    2
    """
    mode = np.asarray(mode)
    return np.count_nonzero(np.diff(mode, axis=-1) != 0, axis=-1) if mode.ndim > 1 else int(
        np.count_nonzero(np.diff(mode) != 0))


def time_response(t, states, outputs: Mapping[str, np.ndarray], *, r=None,
                  state_names: Sequence[str] = STATE_NAMES, scenario: str = "", sysname: str = "gts",
                  metrics: Mapping | None = None, trace_labels: Sequence[str] | None = None,
                  **run) -> GtsResponse:
    """A :class:`GtsResponse` from arrays: the one builder every entry point calls.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times [s].
    states : array_like, shape (nx, n), or (N, nx, n) for N traces
        State trajectories, rows named ``state_names``.
    outputs : mapping of str -> array_like, shape (n,) or (N, n)
        Outputs other than the states (which are outputs too, first).
    r : float, array_like of N floats, or None
        The constant reference [rad] (input ``r``); None: no input.
    state_names : sequence of str
    scenario, sysname : str
        Title of the plots; the system name.
    metrics : mapping, optional
        Given metrics (a batch's arrays); default: computed from the run (:attr:`GtsResponse.metrics`).
    trace_labels : sequence of str, optional
        Names of the traces (default ``run 0 .. run N-1``) when ``states`` is 3-D.
    **run
        The run's other attributes (``engine``, ``backend``, ``status``, ``events``, ``stats``,
        ``dense``, ``knots``, ``plant``, ``friction``, ``controller``, ``x0``, ``loop``,
        ``detection``, ``setup``, ``switch_count``, ``message``, ``metrics_update``; see
        :class:`GtsResponse`).

    Returns
    -------
    GtsResponse

    See Also
    --------
    GtsResponse, plot_response

    Examples
    --------
    >>> resp = time_response([0.0, 1.0], [[2, 2], [0, 0], [10, 10], [0, 0]], {"tau": [0.0, 0.0]}, r=2.0)
    >>> list(resp.to_pandas().columns)
    ['time', 'r', 'theta_l', 'omega_l', 'theta_m', 'omega_m', 'tau']
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(states, dtype=float)
    multi = x.ndim == 3
    if multi:
        x = np.transpose(x, (1, 0, 2))  # (N, nx, n) -> python-control's (nx, N, n)
    names = list(state_names)
    if x.shape[0] != len(names):
        raise ValueError(f"states have {x.shape[0]} rows but {len(names)} names {names}")
    out_names = names + list(outputs)
    y = np.concatenate([x, np.array([np.asarray(v, dtype=float) for v in outputs.values()]).reshape(
        (len(outputs),) + x.shape[1:])]) if outputs else x.copy()
    kw = {}
    if r is not None:
        u = np.broadcast_to(np.asarray(r, dtype=float).reshape((1, -1, 1) if multi else (1, 1)), (1,) + x.shape[1:])
        kw = {"inputs": np.array(u), "input_labels": ["r"]}
        if not multi:
            run.setdefault("r", float(r))
    if multi:
        n_tr = x.shape[1]
        kw |= {"trace_labels": list(trace_labels) if trace_labels is not None else [f"run {i}" for i in range(n_tr)]}
    return GtsResponse(t, y, states=x, output_labels=out_names, state_labels=names, title=scenario,
                       sysname=sysname, metrics=metrics, scenario=scenario, **kw, **run)
