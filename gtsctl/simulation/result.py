"""The result of :func:`gtsctl.simulation.simulator.simulate`: signals, metrics, export."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TextIO

import numpy as np

from gtsctl.reprs import html_summary
from gtsctl.simulation.metrics import (SETTLING_BAND, DenseTrace, dense_overshoot, dense_settling_time,
                                       peak_abs_torque, sampled_overshoot, settling_time)
from gtsctl.simulation.output import write_csv

__all__ = ["SimulationResult"]


@dataclasses.dataclass(frozen=True)
class SimulationResult:
    """Sampled response of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    states : ndarray, shape (4, n)
        theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    tau : ndarray, shape (n,)
        Motor torque [N m].
    mode : ndarray of int, shape (n,)
        Mode bit flags of :mod:`gtsctl.models.dynamics` (contact 1, high speed 2, stuck 4).
    q : ndarray, shape (n,)
        Backlash angle theta_m - k_g theta_l [rad].
    T_mesh : ndarray, shape (n,)
        Mesh torque [N m].
    z : ndarray, shape (4, n) or None
        FL coordinates z = T(x) (eq. 21); None in open loop.
    fl_status : ndarray of int or None
        1 where the torque limit was active; None in open loop.
    r : float
        Reference [rad].
    plant, controller, engine, friction : str
    x0 : tuple of 4 floats
    poles : tuple of complex
    tau_max : float
    open_loop_torque : float
    stats : dict
        Solver statistics: ``rhs_evals``, ``wall_time`` [s], ``segments``, ``method`` (the integrator),
        ``rtol``, ``atol``, and for engine 'events' ``switch_count`` and ``events``.
    dense : DenseTrace or None
        theta_l, omega_l and tau read off the dense solution inside every solver step
        (engine 'events'); the metrics (settling time, peak torque, overshoot) come from it
        and do not depend on the output grid.  None for engine 'ivp': the metrics are
        then judged on the samples (``summary()['metrics_from']`` says which).

    See Also
    --------
    gtsctl.simulation.simulator.simulate : makes it.
    gtsctl.simulation.response.GtsResponse : the shared time-response type (``to_timeresponse``).

    Examples
    --------
    The paper scenario on the smooth plant (README: settles in 3.26 s, 3 switches):

    >>> from gtsctl.simulation.simulator import simulate
    >>> res = simulate(t_eval=101)
    >>> res.states.shape, res.switch_count, round(res.settling_time(), 2)
    ((4, 101), 3, 3.26)
    """

    t: np.ndarray
    states: np.ndarray
    tau: np.ndarray
    mode: np.ndarray
    q: np.ndarray
    T_mesh: np.ndarray
    z: np.ndarray | None
    fl_status: np.ndarray | None
    r: float
    plant: str
    controller: str
    engine: str
    friction: str
    x0: tuple
    poles: tuple
    tau_max: float
    open_loop_torque: float
    stats: dict
    dense: DenseTrace | None = dataclasses.field(default=None, repr=False, compare=False)

    # -- signals by name ------------------------------------------------------------
    @property
    def theta_l(self) -> np.ndarray:
        """Load angle [rad]."""
        return self.states[0]

    @property
    def omega_l(self) -> np.ndarray:
        """Load speed [rad/s]."""
        return self.states[1]

    @property
    def theta_m(self) -> np.ndarray:
        """Motor angle [rad]."""
        return self.states[2]

    @property
    def omega_m(self) -> np.ndarray:
        """Motor speed [rad/s]."""
        return self.states[3]

    # -- metrics ----------------------------------------------------------------------
    @property
    def switch_count(self) -> int:
        """Number of mode switches (the name every time result shares).

        Method 'events': the exact count of mode-changing events.  Otherwise the number of
        changes of ``mode`` between consecutive samples, a lower bound on the true count
        (switches between two samples that cancel are not seen).
        """
        if "switch_count" in self.stats:
            return int(self.stats["switch_count"])
        return int(np.count_nonzero(np.diff(self.mode) != 0))

    def settling_time(self, band: float = SETTLING_BAND) -> float | None:
        """Settling time of theta_l [s] (see :func:`~gtsctl.simulation.metrics.settling_time`); None if
        not settled.  From the dense solution when there is one, else from the samples."""
        if self.dense is not None:
            return dense_settling_time(self.dense, self.r, band)
        return settling_time(self.t, self.theta_l, self.r, band)

    def max_abs_tau(self) -> float:
        """Largest |tau| [N m]: of the dense solution when there is one, else of the samples."""
        if self.dense is not None:
            return peak_abs_torque(self.dense)[0]
        return float(np.max(np.abs(self.tau)))

    def overshoot(self) -> float | None:
        """How far theta_l goes beyond r on the far side from theta_l(0) [rad] (>= 0); None if theta_l(0) = r."""
        if self.dense is not None:
            return dense_overshoot(self.dense, self.r, float(self.x0[0]))
        return sampled_overshoot(self.theta_l, self.r, float(self.x0[0]))

    def summary(self) -> dict:
        """JSON-ready metrics.

        Keys: ``t_final`` [s], ``final_state`` (4 numbers), ``load_angle_final`` [rad],
        ``steady_state_error`` (r - theta_l(t_final) [rad]), ``settling_time`` (2 % band,
        [s] or None), ``max_abs_tau`` [N m], ``overshoot`` [rad] (None without a step),
        ``metrics_from`` ('solution': the dense solution, independent of the output grid;
        'output samples' otherwise), ``switch_count``, plus the scenario (plant, controller, engine, reference, x0, poles) and the
        solver statistics.
        """
        final = [float(v) for v in self.states[:, -1]]
        out = {
            "t_final": float(self.t[-1]),
            "final_state": final,
            "load_angle_final": final[0],
            "steady_state_error": float(self.r - final[0]),
            "settling_time": self.settling_time(),
            "max_abs_tau": self.max_abs_tau(),
            "overshoot": self.overshoot(),
            "metrics_from": "solution" if self.dense is not None else "output samples",
            "switch_count": self.switch_count,
            "switch_count_on": "events" if "switch_count" in self.stats else "output grid",
            "plant": self.plant,
            "controller": self.controller,
            "engine": self.engine,
            "friction": self.friction,
            "reference": float(self.r),
            "x0": [float(v) for v in self.x0],
            "points": int(self.t.size),
        }
        if self.controller == "fl":
            out["poles"] = [[float(complex(p).real), float(complex(p).imag)] for p in self.poles]
            out["tau_max"] = None if math.isinf(self.tau_max) else float(self.tau_max)
            out["torque_limit_active_fraction"] = float(np.mean(self.fl_status == 1))
        else:
            out["open_loop_torque"] = float(self.open_loop_torque)
        out["solver"] = {k: (float(v) if isinstance(v, float) else v) for k, v in self.stats.items()}
        return out

    # -- output -----------------------------------------------------------------------
    def to_csv(self, path: str | Path | TextIO) -> Path | TextIO:
        """Write columns ``t, theta_l, omega_l, theta_m, omega_m, tau, mode`` to ``path`` (atomically)
        or to a text stream (see :func:`gtsctl.simulation.output.write_csv`)."""
        return write_csv(self, path)

    def metrics(self) -> dict:
        """Settling time [s] (2 % band) or None, steady-state error r - theta_l(t_final) [rad],
        mode ``switches`` and ``events`` (engine events; None for an engine without events)."""
        return {"settling_time": self.settling_time(), "steady_state_error": float(self.r - self.theta_l[-1]),
                "switch_count": self.switch_count, "events": self.stats.get("events"),
                "max_abs_tau": self.max_abs_tau(), "overshoot": self.overshoot()}

    def scenario(self) -> str:
        """One line: plant, friction, controller, engine and reference (the plot title)."""
        friction = f", {self.friction} friction" if self.plant == "physical" else ""
        return (f"{self.plant} plant{friction}, controller {self.controller}, engine {self.engine}, "
                f"r = {self.r:g} rad")

    def to_timeresponse(self):
        """The run as a :class:`~gtsctl.simulation.response.GtsResponse` (a ``control.TimeResponseData``).

        Outputs ``theta_l, omega_l, theta_m, omega_m`` [rad, rad/s], ``tau`` [N m], ``q``
        [rad], ``T_mesh`` [N m] and ``mode`` (bit flags); states ``theta_l .. omega_m``; input
        ``r`` [rad] (constant); ``metrics`` as :meth:`metrics`.  So python-control's tools
        work on it, e.g. ``.to_pandas()`` gives a table with a ``time`` column and one column
        per signal.

        Examples
        --------
        >>> from gtsctl.simulation.simulator import simulate
        >>> df = simulate(t_eval=11).to_timeresponse().to_pandas()     # needs pandas
        >>> list(df.columns)[:3]
        ['time', 'r', 'theta_l']
        """
        from gtsctl.simulation.response import time_response

        return time_response(self.t, self.states, {"tau": self.tau, "q": self.q, "T_mesh": self.T_mesh,
                                                   "mode": self.mode}, r=self.r, scenario=self.scenario(),
                             sysname=f"{self.plant}_{self.controller}_loop", metrics=self.metrics())

    def to_pandas(self):
        """``to_timeresponse().to_pandas()``: columns time, r, theta_l .. omega_m, tau, q, T_mesh, mode."""
        return self.to_timeresponse().to_pandas()

    def plot(self, ax=None):
        """Load angle and r, torque and mode (mode names), titled with the scenario.

        Parameters
        ----------
        ax : Axes, sequence of up to 3 Axes, or None (a new figure)

        Returns
        -------
        control.ControlPlot
            See :func:`gtsctl.simulation.response.plot_response`.
        """
        return self.to_timeresponse().plot(ax=ax)

    def _repr_html_(self) -> str:
        ts = self.settling_time()
        return html_summary("Simulation", {
            "plant": self.plant + (f" ({self.friction} friction)" if self.plant == "physical" else ""),
            "controller / engine": f"{self.controller} / {self.engine}",
            "t [s]": f"{self.t[0]:.3g} .. {self.t[-1]:.3g} ({self.t.size} points)",
            "theta_l [rad]": f"{self.theta_l[0]:.6g} -> {self.theta_l[-1]:.6g} (r = {self.r:.6g})",
            "settling time (2 %)": "not settled" if ts is None else f"{ts:.3g} s",
            "max |tau| [N m]": f"{self.max_abs_tau():.4g}",
            "mode switches": self.switch_count})

    def __repr__(self) -> str:
        ts = self.settling_time()
        ts_text = "not settled" if ts is None else f"settles in {ts:.3g} s"
        return (
            f"SimulationResult(plant={self.plant!r}, controller={self.controller!r}, "
            f"engine={self.engine!r}, t=[{self.t[0]:.3g}, {self.t[-1]:.3g}] s ({self.t.size} points), "
            f"theta_l {self.theta_l[0]:.6g} -> {self.theta_l[-1]:.6g} rad (r = {self.r:.6g}), {ts_text}, "
            f"max|tau| = {self.max_abs_tau():.4g} N m, {self.switch_count} mode switches)"
        )
