"""The result of :func:`gtsctl.simulation.events.simulate_events`: :class:`EventSimResult`.

Kept apart from the engine's front end (:mod:`gtsctl.simulation.events`, which re-exports
both names): the arrays, the event timeline, metrics, the python-control view
(:mod:`gtsctl.simulation.response`), plot and reprs.
"""

from __future__ import annotations

import collections
import dataclasses
from typing import NamedTuple

import numpy as np

__all__ = ["Event", "EventSimResult"]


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
    EventSimResult.events, EventSimResult.event_times

    Examples
    --------
    >>> Event(0.5, 0, 1, "gap closes (q = alpha_r)").new_mode
    1
    """

    t: float
    old_mode: int
    new_mode: int
    guard: str


@dataclasses.dataclass
class EventSimResult:
    """Result of :func:`simulate_events`.

    Attributes
    ----------
    plant : str
        'hybrid4', 'physical' or 'smooth' (with the friction model, e.g. 'physical/stribeck').
    t : ndarray, shape (N,)
        Output grid [s].
    x : ndarray, shape (4, N)
        States theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s] on the grid
        (after the reset at an event time).
    tau : ndarray, shape (N,)
        Motor torque [N m] on the grid.
    q : ndarray, shape (N,)
        Backlash (mesh) angle theta_m - k_g theta_l [rad] on the grid.
    T_mesh : ndarray, shape (N,)
        Torque through the mesh [N m] on the grid, in the frozen mode of each sample
        (:func:`gtsctl.models.hybrid_gts.gts_outputs`: physical, the dead zone's branch;
        hybrid4, the contact torque, 0 in backlash and for a pair held at rest; smooth, Ts(q)).
    mode : ndarray of int, shape (N,)
        Mode code (bit flags of :mod:`gtsctl.models.dynamics`) on the grid.
    events : list of Event
        Timeline of every discrete-state change (t, old code, new code, guard).  A sign
        flip of omega_m changes the friction branch but not the code (old == new).
    switch_count : int
        Number of events that change the mode code.
    status : str
        'ok', or 'chattering' (event-rate limit hit; the arrays end at ``t_stop``).
    message : str
        Human-readable status.
    t_stop : float
        Last simulated time [s] (= t_final if status == 'ok').
    n_segments : int
        Number of solve_ivp restarts.
    nfev : int
        Right-hand-side evaluations, all segments.
    backend : str
        'numba' (compiled engine) or 'scipy'.
    knots : ndarray or None
        Ends of the solver's accepted steps and the event times: where the pieces of the
        dense solution join.  They do not depend on the output grid; the solution metrics of
        :mod:`gtsctl.simulation.metrics` read the dense output between them.
    r : float or None
        The reference [rad] of an :class:`FLFeedback` run; None otherwise.
    controller : str
        What drove the plant ('FL, poles ...', 'constant torque ...', 'callback').

    ``states`` is ``x`` (the name every time result shares); ``to_timeresponse()`` gives
    the run as python-control's ``TimeResponseData`` (:mod:`gtsctl.simulation.response`).

    See Also
    --------
    gtsctl.simulation.events.simulate_events : makes it.
    gtsctl.simulation.response.GtsResponse : the shared time-response type.

    Examples
    --------
    A free motor (no torque, viscous friction) closing the gap: one event, the corner of the
    dead zone at q = alpha_r (Table 1: 0.001 rad; the motor starts at q = -0.0005 with 0.3 rad/s):

    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.events import simulate_events
    >>> res = simulate_events("physical", 0.0, [0.0, 0.0, -0.0005, 0.3], 0.01, params=TABLE1, t_eval=11)
    >>> res.status, res.states.shape, [e.guard for e in res.events]
    ('ok', (4, 11), ['corner q = alpha_r'])
    >>> round(res.events[0].t, 4)      # 0.0015 rad at ~0.3 rad/s (slowed by friction): ~5 ms
    0.0051
    >>> list(res.to_pandas().columns)     # no reference: no input column
    ['time', 'theta_l', 'omega_l', 'theta_m', 'omega_m', 'tau', 'q', 'T_mesh', 'mode']
    >>> round(float(res.q[0]), 12), float(res.T_mesh[0]) == 0.0   # q(0) = theta_m - k_g theta_l; gap: T = 0
    (-0.0005, True)
    >>> bool(res.T_mesh[-1] > 0.0)        # past the corner: k_r (q - alpha_r) > 0
    True
    """

    plant: str
    t: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    q: np.ndarray
    T_mesh: np.ndarray
    mode: np.ndarray
    events: list
    switch_count: int
    status: str
    message: str
    t_stop: float
    n_segments: int
    nfev: int
    backend: str = "scipy"
    knots: np.ndarray | None = dataclasses.field(default=None, repr=False)
    r: float | None = None
    controller: str = ""

    @property
    def states(self) -> np.ndarray:
        """States theta_l, omega_l, theta_m, omega_m, shape (4, N) (the same array as ``x``)."""
        return self.x

    @property
    def ok(self) -> bool:
        """True if the run reached t_final."""
        return self.status == "ok"

    def event_times(self, guard: str | None = None) -> np.ndarray:
        """Times [s] of the events, optionally only those whose guard name starts with ``guard``."""
        return np.array([e.t for e in self.events if guard is None or e.guard.startswith(guard)])

    def guard_counts(self) -> dict[str, int]:
        """How many events each guard caused."""
        return dict(collections.Counter(e.guard for e in self.events))

    def metrics(self) -> dict:
        """Settling time [s] (2 % band of the samples) and steady-state error r - theta_l(end)
        [rad] (None without a reference ``r``), ``switches`` and ``events`` (exact counts)."""
        from gtsctl.simulation.metrics import settling_time

        return {"settling_time": None if self.r is None else settling_time(self.t, self.x[0], self.r),
                "steady_state_error": None if self.r is None else float(self.r - self.x[0, -1]),
                "switch_count": self.switch_count, "events": len(self.events), "status": self.status}

    def scenario(self) -> str:
        """One line: plant/friction, controller, reference, status (the plot title)."""
        ref = "" if self.r is None else f", r = {self.r:g} rad"
        ctrl = f", {self.controller}" if self.controller else ""
        return f"{self.plant} (event engine){ctrl}{ref}: {len(self.events)} events, {self.switch_count} switches"

    def to_timeresponse(self):
        """The run as a :class:`~gtsctl.simulation.response.GtsResponse` (a ``control.TimeResponseData``).

        States ``theta_l .. omega_m`` (and any controller state); outputs the states, ``tau``
        [N m], ``q`` [rad], ``T_mesh`` [N m] and ``mode``, as the engine recorded them; input
        ``r`` when known; ``metrics`` as :meth:`metrics`.
        """
        from gtsctl.simulation.response import time_response

        outputs = {"tau": self.tau, "q": self.q, "T_mesh": self.T_mesh, "mode": self.mode}
        return time_response(self.t, self.x, outputs, r=self.r,
                             scenario=self.scenario(), sysname=self.plant.replace("/", "_"), metrics=self.metrics())

    def to_pandas(self):
        """``to_timeresponse().to_pandas()``: columns time, (r,) theta_l .. omega_m, tau, q, T_mesh, mode."""
        return self.to_timeresponse().to_pandas()

    def plot(self, ax=None):
        """theta_l (and r), omega_m, tau and the mode (names) against time; mode-changing events
        as grey lines on the mode panel.

        Parameters
        ----------
        ax : sequence of up to 4 matplotlib Axes, optional
            Created (one figure, shared time axis) if omitted.

        Returns
        -------
        control.ControlPlot
        """
        cplt = self.to_timeresponse().plot(ax=ax, signals=("theta_l", "omega_m", "tau", "mode"))
        axes = cplt.axes[:, 0]
        if len(axes) == 4:
            for e in self.events:
                if e.old_mode != e.new_mode:
                    axes[3].axvline(e.t, color="0.8", lw=0.5, zorder=0)
        return cplt

    def __repr__(self) -> str:
        n = len(self.t)
        return (
            f"EventSimResult(plant={self.plant!r}, t=[{self.t[0]:g}, {self.t[-1]:g}] s, {n} points, "
            f"{len(self.events)} events, switch_count={self.switch_count}, status={self.status!r})"
        )

    def _repr_html_(self) -> str:
        from gtsctl.reprs import html_summary

        m = self.metrics()
        ts = m["settling_time"]
        guards = ", ".join(f"{g}: {c}" for g, c in sorted(self.guard_counts().items())) or "none"
        rows = {"plant": self.plant, "controller": self.controller or "-",
                "t [s]": f"{self.t[0]:.3g} .. {self.t[-1]:.3g} ({self.t.size} points), status {self.status}",
                "theta_l [rad]": f"{self.x[0, 0]:.6g} -> {self.x[0, -1]:.6g}"
                                 + ("" if self.r is None else f" (r = {self.r:g})"),
                "settling time (2 %)": "-" if self.r is None else ("not settled" if ts is None else f"{ts:.3g} s"),
                "events / switches": f"{len(self.events)} / {self.switch_count}",
                "events by guard": guards if len(guards) <= 200 else guards[:197] + "...",
                "solver": f"{self.backend}, {self.n_segments} segments, {self.nfev} evaluations"}
        return html_summary("Event-driven run", rows)
