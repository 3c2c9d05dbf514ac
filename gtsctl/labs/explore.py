"""Interactive figures of the labs: change a value, re-simulate, redraw.

Longer than 500 lines: the numpydoc sections and examples of its eight explorers (the code
is under 400 lines).

An explorer owns one matplotlib figure with named lines.  :meth:`Explorer.update` takes new
control values, recomputes through the library (``gtsctl.FastClosedLoop``, event-exact on the
compiled engine, for the FL loops; the linearization and describing-function modules
elsewhere) and replaces the lines' data;
:meth:`Explorer.widget` wraps it in ipywidgets controls that call ``update`` on change.
Tests drive ``update`` headless and compare the lines' data before and after
(``tests/test_labs_explore.py``); ``benchmarks/lab_latency.py`` times change-to-redrawn-figure.

The machinery (controls, blitted redraw) is :mod:`gtsctl.labs.figure`.

Examples
--------
>>> ex = BacklashExplorer()
>>> before = ex.line_data("Ts").copy()
>>> _ = ex.update(rho=5.0)
>>> bool((ex.line_data("Ts") != before).any())
True
"""

from __future__ import annotations

import collections
import concurrent.futures
import dataclasses
import math
import threading
import time

import numpy as np

from gtsctl.labs.figure import Control, Explorer, envelope
from gtsctl.params import TABLE1, GearboxParams

__all__ = [
    "Control",
    "Explorer",
    "BacklashExplorer",
    "FrictionExplorer",
    "PoleExplorer",
    "GapExplorer",
    "StiffnessExplorer",
    "PIDExplorer",
    "RobustnessExplorer",
    "PlanExplorer",
]


def _q_grid(params: GearboxParams, n: int = 801) -> np.ndarray:
    span = 6.0 * max(params.alpha_r, params.alpha_l)
    return np.linspace(-span, span, n)


class BacklashExplorer(Explorer):
    """Lab 1: the dead zone Dead(q) (eq. 2) against the smooth Ts(q) (eq. 12), for rho and the gap.

    Controls: ``rho`` [1/(N m)], ``gap`` (a factor on alpha_r and alpha_l of ``params``).

    Parameters
    ----------
    params : GearboxParams
        The gearbox (default Table 1).
    **values
        Initial control values by name (see ``controls``); an unknown name is a TypeError.
        ``scale=`` sets the picture's pixels per CSS pixel (:class:`~gtsctl.labs.figure.Explorer`).

    See Also
    --------
    gtsctl.models.backlash.dead_zone, gtsctl.models.backlash.smooth_dead_zone

    Examples
    --------
    The bound is the closed form ln 2 / rho (|Ts - Dead| <= ln 2 / rho, docs/errata.md):

    >>> ex = BacklashExplorer().update(rho=5.0)
    >>> round(ex.info["bound"], 6), bool(ex.info["max_error"] <= ex.info["bound"])
    (0.138629, True)
    >>> ex.close()
    """

    controls = (Control("rho", TABLE1.rho, 1.0, 1000.0, 0.05, description="rho [1/(N m)]", log=True),
                Control("gap", 1.0, 0.2, 3.0, 0.1, description="gap factor"))

    def __init__(self, params: GearboxParams = TABLE1, **values):
        self.params = params
        super().__init__(**values)

    # explicit legend places: loc="best" searches the lines' vertices on every blit (~10 ms)
    def _layout(self):
        ax1, ax2 = self.fig.subplots(1, 2)
        (self.lines["Dead"],) = ax1.plot([], [], "k-", lw=1.5, label="Dead(q), eq. 2")
        (self.lines["Ts"],) = ax1.plot([], [], "C1--", label="Ts(q), eq. 12")
        ax1.set_xlabel("q [rad]")
        ax1.set_ylabel("mesh torque [N m]")
        ax1.legend(fontsize="small", loc="upper left")
        (self.lines["error"],) = ax2.plot([], [], "C3-", label="Ts - Dead")
        (self.lines["bound"],) = ax2.plot([], [], "0.5", ls=":", label="ln(2)/rho")
        ax2.set_xlabel("q [rad]")
        ax2.set_ylabel("Ts - Dead [N m]")
        ax2.legend(fontsize="small", loc="center right")

    def compute(self, rho, gap):
        from gtsctl.models.backlash import dead_zone, smooth_dead_zone

        p = self.params.replace(rho=float(rho), alpha_r=self.params.alpha_r * gap, alpha_l=self.params.alpha_l * gap)
        q = _q_grid(p)
        d = dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l)
        ts = smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
        err = ts - d
        self.info = {"max_error": float(np.max(np.abs(err))), "bound": math.log(2.0) / p.rho}
        return ({"Dead": (q, d), "Ts": (q, ts), "error": (q, err),
                 "bound": (q[[0, -1]], [self.info["bound"]] * 2)},
                f"rho = {p.rho:.3g} 1/(N m): max |Ts - Dead| = {self.info['max_error']:.3g} N m "
                f"(bound ln2/rho = {self.info['bound']:.3g})")


class FrictionExplorer(Explorer):
    """Lab 1: Stribeck friction (eq. 3) and its two tangent lines (eqs. 4-7), for F_s and v_s.

    Controls: ``F_s`` [N m], ``v_s`` [rad/s]; the two lines are fitted by
    :func:`gtsctl.params.two_line_from_stribeck` (tangent at 0+ and at 10 v_s).

    Parameters
    ----------
    params : GearboxParams
        The gearbox (default Table 1).
    **values
        Initial control values by name (see ``controls``); an unknown name is a TypeError.
        ``scale=`` sets the picture's pixels per CSS pixel (:class:`~gtsctl.labs.figure.Explorer`).

    See Also
    --------
    gtsctl.models.friction.stribeck_friction, gtsctl.params.two_line_from_stribeck

    Examples
    --------
    The lines meet at v_sw = (a1 - a2)/(b2 - b1) (eq. 7 as corrected in docs/errata.md):

    >>> ex = FrictionExplorer().update(F_s=2.0)
    >>> i = ex.info
    >>> bool(abs(i["v_sw"] - (i["a1"] - i["a2"]) / (i["b2"] - i["b1"])) < 1e-12)
    True
    >>> ex.close()
    """

    controls = (Control("F_s", TABLE1.F_s, 0.6, 3.0, 0.05, description="F_s [N m]"),
                Control("v_s", TABLE1.v_s, 0.05, 1.5, 0.01, description="v_s [rad/s]"))

    def __init__(self, params: GearboxParams = TABLE1, **values):
        self.params = params
        super().__init__(**values)

    def _layout(self):
        ax = self.fig.subplots()
        (self.lines["stribeck"],) = ax.plot([], [], "k-", label="Stribeck, eq. 3")
        (self.lines["d1"],) = ax.plot([], [], "C0--", label="line d1 (eq. 4)")
        (self.lines["d2"],) = ax.plot([], [], "C1--", label="line d2 (eq. 5)")
        (self.lines["v_sw"],) = ax.plot([], [], "C3o", label="v_sw (eq. 6)")
        ax.set_xlabel("omega_m [rad/s]")
        ax.set_ylabel("friction torque [N m]")
        ax.legend(fontsize="small", loc="lower left")

    def compute(self, F_s, v_s):
        from gtsctl.models.friction import stribeck_curve
        from gtsctl.params import two_line_from_stribeck

        p = self.params
        F_s = max(float(F_s), p.F_c * 1.001)
        tl = two_line_from_stribeck(p.F_c, F_s, p.F_v, float(v_s), 10.0 * float(v_s))
        v = np.linspace(1e-6, 5.0 * max(v_s, tl.v_sw), 400)
        self.info = {"a1": tl.a1, "b1": tl.b1, "a2": tl.a2, "b2": tl.b2, "v_sw": tl.v_sw}
        vsw = tl.v_sw
        return ({"stribeck": (v, stribeck_curve(v, p.F_c, F_s, p.F_v, float(v_s))),
                 "d1": (v, tl.a1 + tl.b1 * v), "d2": (v, tl.a2 + tl.b2 * v),
                 "v_sw": ([vsw], [tl.a1 + tl.b1 * vsw])},
                f"d1: {tl.a1:.3g} + ({tl.b1:.3g}) v,  d2: {tl.a2:.3g} + {tl.b2:.3g} v,  v_sw = {vsw:.3g} rad/s")


class PoleExplorer(Explorer):
    """Lab 2: the FL loop on the smooth model with all four poles at ``-pole`` (fast path).

    Re-simulated by :class:`gtsctl.FastClosedLoop` (event-exact, compiled).

    Parameters
    ----------
    params : GearboxParams
        The gearbox (default Table 1).
    t_final : float
        Simulated time [s].
    **values
        Initial control values by name (see ``controls``); an unknown name is a TypeError.
        ``scale=`` sets the picture's pixels per CSS pixel (:class:`~gtsctl.labs.figure.Explorer`).

    See Also
    --------
    gtsctl.design_outer_loop, gtsctl.FastClosedLoop

    Examples
    --------
    All poles at -3 is the paper's design: settling (2 %) in 3.26 s (README, paper scenario):

    >>> ex = PoleExplorer()
    >>> round(ex.info["settling_time"], 2)
    3.26
    >>> ex.close()
    """

    controls = (Control("pole", 3.0, 0.5, 10.0, 0.1, description="-pole [1/s]"),)
    figsize = (8.0, 4.5)

    def __init__(self, params: GearboxParams = TABLE1, t_final: float = 10.0, **values):
        self.params, self.t_final = params, float(t_final)
        super().__init__(**values)

    def _layout(self):
        ax1, ax2 = self.fig.subplots(2, 1, sharex=True)
        (self.lines["theta_l"],) = ax1.plot([], [], label="theta_l")
        ax1.axhline(2.0, color="0.6", ls="--", lw=0.8)
        ax1.set_ylabel("theta_l [rad]")
        (self.lines["tau"],) = ax2.plot([], [], "C1")
        ax2.set_ylabel("tau [N m]")
        ax2.set_xlabel("t [s]")

    def compute(self, pole):
        import gtsctl
        from gtsctl.simulation.metrics import settling_time

        loop = gtsctl.FastClosedLoop("smooth", params=self.params, poles=-float(pole))
        t = np.linspace(0.0, self.t_final, 501)
        res = loop.simulate(t_eval=t)
        ts = settling_time(t, res.theta_l, 2.0)
        peak = int(np.argmax(np.abs(res.tau)))
        self.info = {"settling_time": ts, "peak_torque": float(abs(res.tau[peak])), "peak_time": float(t[peak])}
        return ({"theta_l": (t, res.theta_l), "tau": (t, res.tau)},
                f"poles at -{pole:g}: settles (2 %) in {ts if ts is None else round(ts, 2)} s, max |tau| = {self.info['peak_torque']:.3g} N m")


class GapExplorer(Explorer):
    """Lab 3: the paper's scenario on hybrid4 and the smooth model for a gap factor (event-driven).

    Re-simulated by :class:`gtsctl.FastClosedLoop` (engine 'events', the compiled hybrid
    engine: exact switch counts and the impact).

    Parameters
    ----------
    params : GearboxParams
        The gearbox (default Table 1).
    t_eval : int
        Output times of each run, on [0, 10] s (was ``points``).
    **values
        Initial control values by name (see ``controls``); an unknown name is a TypeError.
        ``scale=`` sets the picture's pixels per CSS pixel (:class:`~gtsctl.labs.figure.Explorer`).

    See Also
    --------
    gtsctl.FastClosedLoop, gtsctl.simulate

    Examples
    --------
    At Table 1's gap (factor 1) the switch counts are the README's: hybrid4 4, smooth 3:

    >>> ex = GapExplorer()
    >>> ex.info["hybrid4_switches"], ex.info["smooth_switches"]
    (4, 3)
    >>> ex.close()
    """

    controls = (Control("gap", 1.0, 0.25, 4.0, 0.25, description="gap factor"),)
    figsize = (8.0, 4.5)
    #: settings kept (lines, title, info), the most recently used: going back to one re-simulates nothing
    RUNS = 32

    def __init__(self, params: GearboxParams = TABLE1, t_eval: int = 301, **values):
        self.params, self.t_eval = params, int(t_eval)
        self._runs: collections.OrderedDict = collections.OrderedDict()
        super().__init__(**values)

    def _layout(self):
        ax1, ax2 = self.fig.subplots(2, 1, sharex=True)
        (self.lines["hybrid4"],) = ax1.plot([], [], label="hybrid4 (events)")
        (self.lines["smooth"],) = ax1.plot([], [], "C2--", label="smooth")
        ax1.set_ylabel("theta_l [rad]")
        ax1.legend(fontsize="small", loc="upper right")
        (self.lines["q"],) = ax2.plot([], [], "C1", label="q of hybrid4")
        (self.lines["gap_r"],) = ax2.plot([], [], "0.5", ls=":")
        (self.lines["gap_l"],) = ax2.plot([], [], "0.5", ls=":")
        ax2.set_ylabel("q [rad]")
        ax2.set_xlabel("t [s]")

    def compute(self, gap):
        import gtsctl

        p = self.params.replace(alpha_r=self.params.alpha_r * gap, alpha_l=self.params.alpha_l * gap)
        t = np.linspace(0.0, 10.0, self.t_eval)
        h = gtsctl.FastClosedLoop("hybrid4", params=p).simulate(t_eval=t)
        s = gtsctl.FastClosedLoop("smooth", params=p).simulate(t_eval=t)
        self.info = {"hybrid4_switches": h.switch_count, "smooth_switches": s.switch_count,
                     "hybrid4_error": float(2.0 - h.theta_l[-1])}
        return ({"hybrid4": (t, h.theta_l), "smooth": (t, s.theta_l), "q": (t, h.outputs["q"]),
                 "gap_r": (t[[0, -1]], [p.alpha_r] * 2), "gap_l": (t[[0, -1]], [-p.alpha_l] * 2)},
                f"gap x{gap:g}: hybrid4 {self.info['hybrid4_switches']} switches, "
                f"smooth {self.info['smooth_switches']}; hybrid4 error {self.info['hybrid4_error']:.2e} rad")


class StiffnessExplorer(Explorer):
    """Lab 4: Bode magnitude of theta_l/tau of the physical plant in contact, for the flank stiffness.

    The contact linearization of :func:`gtsctl.linearization.gap_contact.gap_vs_contact` with
    k_r = k_l = ``stiffness`` [N m/rad]; the rigid pair (hybrid4) for comparison.

    Parameters
    ----------
    params : GearboxParams
        The gearbox (default Table 1).
    **values
        Initial control values by name (see ``controls``); an unknown name is a TypeError.
        ``scale=`` sets the picture's pixels per CSS pixel (:class:`~gtsctl.labs.figure.Explorer`).

    See Also
    --------
    gtsctl.linearization.gap_contact.gap_vs_contact

    Examples
    --------
    The undamped mesh frequency grows as the square root of the stiffness (closed form of a
    two-inertia spring, omega_n**2 proportional to k):

    >>> ex = StiffnessExplorer()
    >>> w1 = ex.update(stiffness=1.0).info["omega_n"]
    >>> w4 = ex.update(stiffness=4.0).info["omega_n"]
    >>> round(w4 / w1, 9)
    2.0
    >>> ex.close()
    """

    controls = (Control("stiffness", TABLE1.k_r, 0.05, 30.0, 0.05, description="k [N m/rad]", log=True),)

    def __init__(self, params: GearboxParams = TABLE1, **values):
        self.params = params
        self.omega = np.logspace(-2, 3, 300)
        super().__init__(**values)

    def _layout(self):
        ax = self.fig.subplots()
        (self.lines["contact"],) = ax.loglog([], [], label="physical, contact")
        (self.lines["rigid"],) = ax.loglog([], [], "k--", lw=0.8, label="hybrid4, rigid contact")
        ax.set_xlabel("omega [rad/s]")
        ax.set_ylabel("|theta_l/tau| [rad/(N m)]")
        ax.legend(fontsize="small", loc="lower left")
        ax.grid(True, which="both", alpha=0.3)

    def _mag(self, plant, params):
        from gtsctl.linearization.gap_contact import gap_vs_contact

        g = gap_vs_contact(plant, params).contact.transfer()
        return np.abs(np.asarray(g.tf(1j * self.omega)).reshape(-1))

    def compute(self, stiffness):
        k = float(stiffness)
        p = self.params.replace(k_r=k, k_l=k)
        self.info = {"omega_n": math.sqrt(k * (1.0 / p.J_m + p.k_g**2 / p.J_l))}
        if "rigid_mag" not in self.__dict__:
            self.rigid_mag = self._mag("hybrid4", self.params)
        return ({"contact": (self.omega, self._mag("physical", p)), "rigid": (self.omega, self.rigid_mag)},
                f"k = {k:.3g} N m/rad: undamped mesh frequency {self.info['omega_n']:.3g} rad/s")


class PIDExplorer(Explorer):
    """Lab 5: the PID loop on the load angle (symmetric gap): simulated q(t) and the DF prediction.

    Controls: ``kp``, ``ki``, ``kd`` and the motor ``friction``.  Simulated by
    :func:`gtsctl.simulate_pid_loop` (:meth:`compute`, the first picture; for a long run its
    beginning, see Notes), predicted by :func:`gtsctl.predict_pid_loop` (:meth:`refine`, the
    second).

    Parameters
    ----------
    params : GearboxParams, optional
        The gearbox; default Table 1 with symmetric flanks at +-0.025 rad (alpha_r = alpha_l)
        and flank stiffness 0.3 N m/rad.
    t_final : float, optional
        Simulated time [s]; default ``T_FINAL`` by friction: 60 s viscous, 1000 s for the
        stick-slip frictions, whose cycle (period ~46 s) shows only after a long transient
        that looks settled at 60 s or 200 s.
    **values
        Initial control values by name (see ``controls``); an unknown name is a TypeError.
        ``scale=`` sets the picture's pixels per CSS pixel (:class:`~gtsctl.labs.figure.Explorer`).

    Notes
    -----
    The title says what the simulation found: a cycle (its A and omega), "settles (no
    cycle)", "diverged (unstable loop)" or "no cycle found in T s"; ``info["status"]`` is the
    detection status of :func:`gtsctl.simulate_pid_loop`.

    A stick-slip friction's change is slow (1000 s simulated, ~200 ms, and its prediction,
    ~30 ms), so the explorer keeps the last ``RUNS`` settings it computed (simulation and
    prediction, by gains and friction: going back to one shows it at once, in one picture)
    and, in the widget, computes the other frictions of the current gains in a background
    thread ``PREFETCH_DELAY`` s after a change's last picture (:meth:`prefetch`; the compiled
    engine releases the GIL), held back while a change computes.  A setting computed in the
    background is the one :meth:`compute` would have computed (the same calls on the same
    values).  A change that must simulate a run of at least ``2 * PREVIEW`` s (1000 s of
    stick-slip) shows its first ``PREVIEW`` s at once (simulated alone, ~10-20 ms: the same
    trajectory, on the axes of the whole run; ``info["status"]`` is 'simulating'), then the
    whole run with the prediction.

    See Also
    --------
    gtsctl.simulate_pid_loop, gtsctl.predict_pid_loop

    Examples
    --------
    With the flanks at +-0.05 rad (``alpha_r = alpha_l = 0.05``, the README limit-cycle table's
    first row) the prediction is the table's A = 0.1479 rad; the default gap (+-0.025 rad) gives
    half of it, since a dead zone's describing function depends on A/gap only:

    >>> from gtsctl.params import TABLE1
    >>> wide = PIDExplorer(TABLE1.replace(alpha_r=0.05, alpha_l=0.05, k_r=0.3, k_l=0.3), t_final=20.0)
    >>> round(wide.info["predicted"].amplitude, 4)
    0.1479
    >>> ex = PIDExplorer(t_final=20.0)
    >>> round(wide.info["predicted"].amplitude / ex.info["predicted"].amplitude, 6)
    2.0
    >>> wide.close(); ex.close()
    """

    controls = (Control("kp", 1.0, 0.1, 3.0, 0.1, description="Kp [N m/rad]"),
                Control("ki", 0.2, 0.0, 1.0, 0.05, description="Ki [N m/(rad s)]"),
                Control("kd", 0.02, 0.0, 0.2, 0.01, description="Kd [N m s/rad]"),
                Control("friction", "viscous", options=("viscous", "two-line", "stribeck"), description="friction"))
    figsize = (8.0, 3.5)
    continuous = False  # one change re-simulates the loop: on release only
    #: simulated time [s] and output samples per second, by friction
    T_FINAL = {"viscous": (60.0, 100.0), "two-line": (1000.0, 50.0), "stribeck": (1000.0, 50.0)}
    #: settings kept (simulation and prediction), the most recently used
    RUNS = 16
    #: seconds from a change's last picture to the background computing the other frictions
    PREFETCH_DELAY = 0.2
    #: seconds the background waits while a change computes, at most (a change that failed does not
    #: resume it: it starts then, so that no thread waits for ever, nor the interpreter's exit for it)
    PREFETCH_HOLD = 2.0
    #: seconds simulated for the first picture of a run at least twice as long that is not kept (a preview)
    PREVIEW = 100.0

    def __init__(self, params: GearboxParams | None = None, t_final: float | None = None, **values):
        self.params = TABLE1.replace(alpha_r=0.025, alpha_l=0.025, k_r=0.3, k_l=0.3) if params is None else params
        self.t_final = None if t_final is None else float(t_final)
        self._runs: collections.OrderedDict = collections.OrderedDict()  # (kp, ki, kd, friction) -> _PIDRun
        self._jobs: dict = {}  # (kp, ki, kd, friction) -> _Job queued or running in the background
        self._lock = threading.Lock()  # guards _runs and _jobs (the background thread writes them)
        self._pool = None
        self._run = None  # the run of the current values, or its key while its preview is shown
        self._previewing = False  # compute() returned a preview, refine() has not yet replaced it
        self._before_preview = None  # (axis limits, title) before the preview
        super().__init__(**values)

    def _layout(self):
        ax = self.fig.subplots()
        (self.lines["q"],) = ax.plot([], [], lw=0.8, label="q(t), simulated")
        (self.lines["predicted"],) = ax.plot([], [], "C3--", label="q0 + A sin: DF prediction")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("q [rad]")
        ax.legend(fontsize="small", loc="upper right")
        # not drawn (the blit draws visible artists only), but in the autoscaled limits (relim counts
        # it): it spans [0, t_final] under a preview, whose axes are then those of the whole run
        (self.lines["span"],) = ax.plot([], [], visible=False)

    def compute(self, kp, ki, kd, friction):
        key = (float(kp), float(ki), float(kd), friction)
        run = self._find(key)
        t_final = self._t_final(friction)
        if run is None and t_final >= 2.0 * self.PREVIEW:  # a long run: its first PREVIEW s at once
            self._run, self._previewing = key, True
            self.info = {"simulated": None, "predicted": None, "status": "simulating"}
            pre = self._simulate((*key[:3], friction), self.fig.axes[0].bbox.width * self.PREVIEW / t_final,
                                 t_final=self.PREVIEW)
            q0 = float(pre.line[1][0])
            return ({"q": pre.line, "predicted": (pre.tail[:0], pre.tail[:0]), "span": ([0.0, t_final], [q0, q0])},
                    f"{friction}: simulating {t_final:g} s (the first {self.PREVIEW:g} s shown) ...")
        self._previewing = False
        if run is None:
            run = self._new_run(key)
        self._run = run
        self.info = {"simulated": run.simulated, "predicted": run.predicted, "status": run.status}
        if run.predicted is not _PENDING:  # a setting computed before: the last picture at once
            return self._picture(run)
        self.info["predicted"] = None
        return ({"q": run.line, "predicted": (run.tail[:0], run.tail[:0]), "span": (run.tail[:0], run.tail[:0])},
                f"{run.text_sim}; predicting ...")

    def refine(self, **values):
        """After the first picture: the whole run if that was a preview, and the describing-function
        prediction (harmonic balance, 10-30 ms)."""
        run = self._run
        if isinstance(run, tuple):  # a preview was shown: the run itself now
            self._previewing = False
            run = self._find(run) or self._new_run(run)
            self._run = run
            self.info = {"simulated": run.simulated, "predicted": None, "status": run.status}
        elif run.predicted is not _PENDING:
            return None  # compute() drew it
        if run.predicted is _PENDING:
            self._predict(run)
        self.info["predicted"] = run.predicted
        return self._picture(run)

    def _apply(self, data, title) -> None:
        # the axis limits after a preview are those the run would have had without it: the limits
        # before the preview are put back first (Explorer._apply keeps or widens the previous ones)
        ax = self.fig.axes[0]
        if self._previewing and self._before_preview is None:
            self._before_preview = ((ax.get_xlim(), ax.get_ylim()), self.title)
        elif not self._previewing and self._before_preview is not None:
            (xlim, ylim), self.title = self._before_preview
            self._before_preview = None
            ax.set_xlim(xlim, auto=None)
            ax.set_ylim(ylim, auto=None)
        super()._apply(data, title)

    def prefetch(self) -> None:
        """Compute the other frictions of the current gains in a background thread (see Notes)."""
        gains = tuple(float(self.values[n]) for n in ("kp", "ki", "kd"))
        options = next(c for c in self.controls if c.name == "friction").options
        due = time.monotonic() + self.PREFETCH_DELAY
        columns = self.fig.axes[0].bbox.width
        with self._lock:
            for key, job in list(self._jobs.items()):
                if key[:3] != gains and not job.started:  # for gains left behind: dropped
                    job.dropped = True
                    job.future.cancel()
                    del self._jobs[key]
            for friction in options:
                key = (*gains, friction)
                if key in self._jobs:
                    self._jobs[key].due = due  # held back by a change (_find): may start again
                if friction == self.values["friction"] or key in self._runs or key in self._jobs:
                    continue
                if self._pool is None:
                    self._pool = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="gtsctl-prefetch")
                job = _Job(key, due, columns)
                self._jobs[key] = job
                job.future = self._pool.submit(self._background, job)

    def close(self) -> None:
        """Release the cached pictures and runs; background work not started is dropped."""
        super().close()
        with self._lock:
            for job in self._jobs.values():
                job.dropped = True
            self._jobs.clear()
            self._runs.clear()
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    # -- the runs ----------------------------------------------------------------------
    def _find(self, key):
        """The run of ``key`` if kept or under way in the background (waited for); else None, and the
        background's queued work is held back (this change computes)."""
        with self._lock:
            run = self._runs.get(key)
            if run is not None:
                self._runs.move_to_end(key)
                return run
            job = self._jobs.pop(key, None)
            if job is not None and not job.started:
                job.dropped = True  # not started: computed here, now
                job.future.cancel()
                job = None
            if job is None:  # held back while this change computes (prefetch() after it resumes them)
                hold = time.monotonic() + self.PREFETCH_HOLD
                for other in self._jobs.values():
                    other.due = max(other.due, hold)
        if job is not None:
            return job.future.result()  # running: the same computation, already under way
        return None

    def _new_run(self, key):
        run = self._simulate(key, self.fig.axes[0].bbox.width)
        self._keep(key, run)
        return run

    def _t_final(self, friction) -> float:
        return self.T_FINAL[friction][0] if self.t_final is None else self.t_final

    def _keep(self, key, run) -> None:
        with self._lock:
            self._runs[key] = run
            self._runs.move_to_end(key)
            while len(self._runs) > self.RUNS:
                self._runs.popitem(last=False)

    def _background(self, job):
        """One prefetched setting: simulated and predicted, kept; None when no longer wanted."""
        while True:
            with self._lock:
                gains = tuple(float(self.values[n]) for n in ("kp", "ki", "kd"))
                if job.dropped or job.key[:3] != gains:
                    if self._jobs.get(job.key) is job:
                        del self._jobs[job.key]
                    return None
                wait = job.due - time.monotonic()
                if wait <= 0.0:
                    job.started = True
                    break
            time.sleep(min(wait, 0.05))
        try:
            run = self._simulate(job.key, job.columns)
            self._predict(run)
        finally:
            with self._lock:
                if self._jobs.get(job.key) is job:
                    del self._jobs[job.key]
        if not job.dropped:
            self._keep(job.key, run)
        return run

    def _simulate(self, key, columns, t_final=None) -> "_PIDRun":
        """Simulate one setting (no figure or explorer state touched: the background calls it too);
        ``t_final`` [s] shortens it (a preview: the same samples per second)."""
        import gtsctl

        kp, ki, kd, friction = key
        loop = gtsctl.PIDLoop(self.params, gtsctl.PIDGains(kp, ki, kd), friction=friction, r=1.0)
        rate = self.T_FINAL[friction][1]
        t_final = self._t_final(friction) if t_final is None else t_final
        sim = gtsctl.simulate_pid_loop(loop, t_final=t_final, t_eval=int(math.ceil(t_final * rate)) + 1)
        cyc, status = sim.cycle, sim.detection.status
        if cyc:
            found = f"simulated A = {cyc.amplitude:.3g} rad, w = {cyc.omega:.3g} rad/s"
        elif status == "diverged":
            q = np.abs(np.asarray(sim.q, dtype=float))
            found = (f"simulated: diverged (unstable loop), |q| reaches {np.max(q[np.isfinite(q)], initial=0.0):.2g} rad "
                     f"by t = {sim.t[-1]:.3g} s")
        elif status == "equilibrium":
            found = "simulated: settles (no cycle)"
        else:
            found = f"simulated: no cycle found in {t_final:g} s"
        t = np.asarray(sim.t, dtype=float)
        # drawn from at most 4 samples per pixel column (50001 samples at 1000 s: 50 ms to draw at 2x)
        return _PIDRun(loop=loop, line=envelope(t, sim.q, columns), tail=t[t >= 0.75 * t[-1]],
                       text_sim=f"{friction}: {found}", simulated=cyc, status=status)

    @staticmethod
    def _predict(run) -> None:
        """The run's describing-function prediction, its stable cycle or None."""
        import gtsctl
        from gtsctl.errors import GtsctlError

        try:
            cycles = [c for c in gtsctl.predict_pid_loop(run.loop) if c.stable]
        except GtsctlError:
            cycles = []
        run.predicted = cycles[0] if cycles else None

    @staticmethod
    def _picture(run):
        best, tail = run.predicted, run.tail
        if best is not None:
            yp = best.bias + best.amplitude * np.sin(best.omega * (tail - tail[0]))
        else:
            tail, yp = tail[:0], tail[:0]
        text_pred = f"predicted A = {best.amplitude:.3g}, w = {best.omega:.3g}" if best else "predicted: no stable cycle"
        return {"q": run.line, "predicted": (tail, yp), "span": (tail[:0], tail[:0])}, f"{run.text_sim}; {text_pred}"


_PENDING = object()  # a run's prediction not computed yet


@dataclasses.dataclass
class _PIDRun:
    """One setting of :class:`PIDExplorer`: its loop, the simulated picture, then the prediction."""

    loop: object
    line: tuple  # (t, q) envelope
    tail: np.ndarray  # the last quarter's t, where the prediction is drawn
    text_sim: str
    simulated: object
    status: str
    predicted: object = _PENDING  # the stable predicted cycle, or None


@dataclasses.dataclass(eq=False)
class _Job:
    """A setting the background computes for :meth:`PIDExplorer.prefetch`."""

    key: tuple
    due: float  # time.monotonic() at which it may start (pushed back while a change computes)
    columns: float  # the line's width in pixels
    started: bool = False
    dropped: bool = False
    future: object = None


class RobustnessExplorer(Explorer):
    """Lab 6: the paper's FL law (designed on the smooth Table 1 model) on a plant that differs.

    Controls: the plant, its motor friction, errors on J_l and on the gap [%], the design's rho.
    Event-driven (:class:`gtsctl.FastClosedLoop`, engine 'events'), so stiction and switch
    counts are exact.

    Parameters
    ----------
    params : GearboxParams
        The gearbox (default Table 1).
    t_eval : int
        Output times of each run, on [0, 10] s (was ``points``).
    **values
        Initial control values by name (see ``controls``); an unknown name is a TypeError.
        ``scale=`` sets the picture's pixels per CSS pixel (:class:`~gtsctl.labs.figure.Explorer`).

    See Also
    --------
    gtsctl.FastClosedLoop : the event-exact loop each change re-simulates

    Examples
    --------
    The paper's law on hybrid4 with no model error: 4 switches (README, paper scenario):

    >>> ex = RobustnessExplorer().update(plant="hybrid4", friction="viscous")
    >>> ex.info["switch_count"]
    4
    >>> ex.close()
    """

    controls = (Control("plant", "physical", options=("smooth", "hybrid4", "physical"), description="plant"),
                Control("friction", "viscous", options=("viscous", "stribeck", "two-line"), description="friction"),
                Control("J_l_error", 0.0, -20.0, 20.0, 5.0, description="J_l error [%]"),
                Control("gap_error", 0.0, -20.0, 20.0, 5.0, description="gap error [%]"),
                Control("rho", TABLE1.rho, 5.0, 200.0, 0.05, description="design rho", log=True))
    figsize = (8.0, 4.5)
    #: settings kept (lines, title, info), the most recently used: going back to one re-simulates nothing
    RUNS = 32

    def __init__(self, params: GearboxParams = TABLE1, t_eval: int = 301, **values):
        self.params, self.t_eval = params, int(t_eval)
        self._runs: collections.OrderedDict = collections.OrderedDict()
        super().__init__(**values)

    def _layout(self):
        ax1, ax2 = self.fig.subplots(2, 1, sharex=True)
        (self.lines["theta_l"],) = ax1.plot([], [], label="theta_l")
        ax1.axhline(2.0, color="0.6", ls="--", lw=0.8)
        ax1.set_ylabel("theta_l [rad]")
        (self.lines["tau"],) = ax2.plot([], [], "C1")
        ax2.set_ylabel("tau [N m]")
        ax2.set_xlabel("t [s]")

    def compute(self, plant, friction, J_l_error, gap_error, rho):
        fr = friction if plant == "physical" else "viscous"  # the friction of the physical plant only
        key = (plant, fr, float(J_l_error), float(gap_error), float(rho))
        kept = self._runs.get(key)
        if kept is None:
            kept = self._runs[key] = self._simulate(*key)
            while len(self._runs) > self.RUNS:
                self._runs.popitem(last=False)
        self._runs.move_to_end(key)
        data, title, info = kept
        self.info = dict(info)
        return data, title

    def _simulate(self, plant, fr, J_l_error, gap_error, rho):
        import gtsctl

        p = self.params
        g = 1.0 + gap_error / 100.0
        true = p.replace(J_l=p.J_l * (1.0 + J_l_error / 100.0), alpha_r=p.alpha_r * g, alpha_l=p.alpha_l * g)
        design = p.replace(rho=float(rho))
        t = np.linspace(0.0, 10.0, self.t_eval)
        res = gtsctl.FastClosedLoop(plant, params=true, design_params=design, friction=fr).simulate(t_eval=t)
        info = {"error": float(2.0 - res.theta_l[-1]), "switch_count": res.switch_count,
                "peak_torque": float(np.max(np.abs(res.tau)))}
        return ({"theta_l": (res.t, res.theta_l), "tau": (res.t, res.tau)},
                f"{plant}/{fr}: r - theta_l(10 s) = {info['error']:.3g} rad, "
                f"{info['switch_count']} switches, max |tau| = {info['peak_torque']:.3g} N m", info)

    def close(self) -> None:
        """Release the cached pictures and the settings kept."""
        super().close()
        self._runs.clear()


class PlanExplorer(Explorer):
    """Lab 7: a planned excitation on the nominal rig, before any measurement: does it show the gap and the friction?

    Controls: the excitation's ``kind`` and its amplitude ``tau_max`` [N m]
    (:func:`gtsctl.identify.design.excitation`, ``t_final`` long).  Each change simulates the
    plan open loop on the nominal physical plant with Stribeck friction, from rest
    (:func:`gtsctl.identify.fit.simulate_record`, event-exact), and draws the mesh angle q
    against the gap and omega_m against the switching speed v_sw.

    Parameters
    ----------
    params : GearboxParams
        The nominal gearbox, the guess before measuring (default Table 1).
    t_final : float
        Length of the plan [s].
    **values
        Initial control values by name (see ``controls``); an unknown name is a TypeError.
        ``scale=`` sets the picture's pixels per CSS pixel (:class:`~gtsctl.labs.figure.Explorer`).

    See Also
    --------
    gtsctl.identify.design.expected_intervals : the intervals a plan promises.

    Examples
    --------
    The default chirp of 3 N m crosses the gap both ways and drives the motor beyond v_sw:

    >>> ex = PlanExplorer()
    >>> ex.info["right_flank"], ex.info["left_flank"], ex.info["max_speed"] > TABLE1.v_sw
    (True, True, True)
    >>> ex.update(tau_max=1.0).info["moves"]     # below the breakaway F_s = 1.5 N m
    False
    >>> ex.close()
    """

    controls = (Control("kind", "chirp", options=("chirp", "prbs", "steps"), description="excitation"),
                Control("tau_max", 3.0, 0.5, 5.0, 0.25, description="tau_max [N m]"))
    figsize = (8.0, 4.5)
    continuous = False  # one change simulates a 2 s record (2000 sample instants; 45 ms median, README): on release only

    def __init__(self, params: GearboxParams = TABLE1, t_final: float = 2.0, **values):
        self.params, self.t_final = params, float(t_final)
        super().__init__(**values)

    def _layout(self):
        ax1, ax2 = self.fig.subplots(2, 1, sharex=True)
        (self.lines["q"],) = ax1.plot([], [], lw=0.8, label="q")
        (self.lines["gap_r"],) = ax1.plot([], [], "0.5", ls=":", label="alpha_r, -alpha_l")
        (self.lines["gap_l"],) = ax1.plot([], [], "0.5", ls=":")
        ax1.set_ylabel("q [rad]")
        ax1.legend(fontsize="small", loc="upper right")
        (self.lines["omega_m"],) = ax2.plot([], [], "C1", lw=0.8, label="omega_m")
        (self.lines["v_sw"],) = ax2.plot([], [], "0.5", ls="--", label="+-v_sw")
        (self.lines["-v_sw"],) = ax2.plot([], [], "0.5", ls="--")
        ax2.set_ylabel("omega_m [rad/s]")
        ax2.set_xlabel("t [s]")
        ax2.legend(fontsize="small", loc="upper right")

    def compute(self, kind, tau_max):
        from gtsctl.identify.design import excitation
        from gtsctl.identify.fit import simulate_record
        from gtsctl.identify.record import record_from_arrays

        p = self.params
        t, tau = excitation(kind, t_final=self.t_final, tau_max=float(tau_max))
        res = simulate_record(record_from_arrays(t, tau, theta_m=np.zeros(t.size)), [p], plant="physical",
                              friction="stribeck", x0=np.zeros(4))
        q, w = res.outputs["q"][0], res.x[0, 3]
        self.info = {"right_flank": bool(np.max(q) > p.alpha_r), "left_flank": bool(np.min(q) < -p.alpha_l),
                     "max_speed": float(np.max(np.abs(w))), "moves": bool(np.max(np.abs(res.x[0, 2])) > 0.0)}
        ends = t[[0, -1]]
        flanks = " and ".join(n for n, hit in (("right", self.info["right_flank"]), ("left", self.info["left_flank"]))
                              if hit) or "neither"
        return ({"q": (t, q), "gap_r": (ends, [p.alpha_r] * 2), "gap_l": (ends, [-p.alpha_l] * 2),
                 "omega_m": (t, w), "v_sw": (ends, [p.v_sw] * 2), "-v_sw": (ends, [-p.v_sw] * 2)},
                f"{kind} of {float(tau_max):g} N m: q reaches {flanks} flank(s); max |omega_m| = "
                f"{self.info['max_speed']:.3g} rad/s (v_sw = {p.v_sw:.3g})")
