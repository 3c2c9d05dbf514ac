"""One time-response type for every gtsctl time result: :class:`GtsResponse`.

Each time result -- :class:`~gtsctl.simulation.result.SimulationResult`,
:class:`~gtsctl.simulation.fastpath.FastResult`,
:class:`~gtsctl.simulation.events.EventSimResult`,
:class:`~gtsctl.limit_cycles.detection.LoopSimulation` and
:class:`~gtsctl.simulation.batch.BatchResult` (one trace per run) -- converts with
``.to_timeresponse()`` to a :class:`GtsResponse`, a ``control.TimeResponseData`` with

* states ``theta_l, omega_l, theta_m, omega_m`` [rad, rad/s] (eq. 16), then the
  controller's states where there are any (``z``, the PID integral [rad s]);
* outputs: the same four, then ``tau`` [N m], ``q`` [rad], ``mode`` (bit flags of
  :mod:`gtsctl.models.dynamics`) and whatever else the engine records (``T_mesh``,
  ``fl_status``, ``z1..z4`` of eq. 21);
* input ``r`` [rad], the constant reference (none for a constant-torque run);
* ``metrics``: ``settling_time`` [s] (2 % band, None if not settled), ``steady_state_error``
  r - theta_l(t_end) [rad], ``switches`` (mode changes), ``events`` (engine events; None
  where there is no event record), arrays of one value per trace for a batch.

So python-control's tools apply (``.to_pandas()``, ``ct.time_response_plot``), and every
result's ``.to_pandas()`` and ``.plot()`` are these ones.  :meth:`GtsResponse.plot` draws the
load angle against r, the torque and the mode (tick labels are mode names), titled with the
scenario, and returns a ``control.ControlPlot``.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import control as ct
import numpy as np

from gtsctl.models.dynamics import describe_mode
from gtsctl.models.registry import STATE_NAMES  # the plant states of every time response (eq. 16)

__all__ = ["STATE_NAMES", "GtsResponse", "time_response", "plot_response", "sampled_switches"]


_UNITS = {"theta_l": "[rad]", "omega_l": "[rad/s]", "theta_m": "[rad]", "omega_m": "[rad/s]", "tau": "[N m]",
          "q": "[rad]", "T_mesh": "[N m]", "z": "[rad s]"}


class GtsResponse(ct.TimeResponseData):
    """A gtsctl time response: ``control.TimeResponseData`` plus ``metrics`` and ``scenario``.

    Build it with :func:`time_response` (or a result's ``.to_timeresponse()``).

    Attributes
    ----------
    metrics : dict
        ``settling_time`` [s] or None, ``steady_state_error`` [rad] or None, ``switches``,
        ``events`` (None without an event record), plus result-specific entries.
    scenario : str
        One line naming the plant, friction, controller and reference (the plot title).

    See Also
    --------
    time_response : builds one from arrays.
    control.TimeResponseData : the parent class (``to_pandas``, ``time_response_plot``).

    Examples
    --------
    >>> resp = time_response([0.0, 1.0], [[0, 1], [0, 0], [0, 10], [0, 0]], {}, r=1.0,
    ...                      metrics={"switch_count": 0}, scenario="a ramp")
    >>> isinstance(resp, ct.TimeResponseData), resp.metrics["switch_count"], resp.scenario
    (True, 0, 'a ramp')
    """

    def __init__(self, *args, metrics: Mapping | None = None, scenario: str = "", **kwargs):
        super().__init__(*args, **kwargs)
        self.metrics = dict(metrics or {})
        self.scenario = scenario

    def plot(self, ax=None, signals: Sequence[str] | None = None) -> ct.ControlPlot:
        """Load angle and r, torque, mode against time (see :func:`plot_response`)."""
        return plot_response(self, ax=ax, signals=signals)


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
    gtsctl.simulation.result.SimulationResult.switch_count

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
                  metrics: Mapping | None = None, trace_labels: Sequence[str] | None = None) -> GtsResponse:
    """A :class:`GtsResponse` from arrays, shared by every result's ``.to_timeresponse()``.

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
    trace_labels : sequence of str, optional
        Names of the traces (default ``run 0 .. run N-1``) when ``states`` is 3-D.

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
    if multi:
        n_tr = x.shape[1]
        kw |= {"multi_trace": True,
               "trace_labels": list(trace_labels) if trace_labels is not None else [f"run {i}" for i in range(n_tr)]}
    return GtsResponse(t, y, states=x, output_labels=out_names, state_labels=names, issiso=False, title=scenario,
                       sysname=sysname, metrics=metrics, scenario=scenario, plot_inputs=False, **kw)


def _panels(resp: GtsResponse, signals) -> list[str]:
    if signals is not None:
        missing = [s for s in signals if s not in resp.output_labels]
        if missing:
            raise ValueError(f"signals {missing} not in this response; it has {resp.output_labels}")
        return list(signals)
    return [s for s in ("theta_l", "tau", "mode") if s in resp.output_labels]


def plot_response(resp: GtsResponse, ax=None, signals: Sequence[str] | None = None) -> ct.ControlPlot:
    """Plot a :class:`GtsResponse`: one panel per signal, every trace overlaid.

    Parameters
    ----------
    resp : GtsResponse
    ax : matplotlib Axes, sequence of Axes, or None
        None: a new figure with one stacked panel per signal (shared time axis).  One Axes:
        the first signal only.  A sequence: its first ``len(ax)`` signals.
    signals : sequence of str, optional
        Output names, one panel each (default ``theta_l, tau, mode``, those present).
        ``theta_l`` is drawn with the reference r (dashed); ``mode`` as steps with the
        mode names of :func:`gtsctl.models.dynamics.describe_mode` as tick labels.

    Returns
    -------
    control.ControlPlot
        ``.lines`` (one list of lines per panel), ``.axes`` (column of panels),
        ``.figure``; the scenario is the first panel's title.

    See Also
    --------
    GtsResponse.plot, control.time_response_plot : python-control's plot of every signal.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> resp = time_response([0.0, 1.0, 2.0], [[0, 1, 1], [0, 0, 0], [0, 10, 10], [0, 0, 0]],
    ...                      {"tau": [1.0, 0.0, 0.0], "mode": [0, 1, 1]}, r=1.0, scenario="demo")
    >>> cplt = plot_response(resp)
    >>> cplt.axes.shape, cplt.axes[0, 0].get_title()
    ((3, 1), 'demo')
    >>> [t.get_text() for t in cplt.axes[2, 0].get_yticklabels()]    # describe_mode(0), (1)
    ['backlash, low speed', 'contact, low speed']
    >>> matplotlib.pyplot.close("all")
    """
    import matplotlib.pyplot as plt

    names = _panels(resp, signals)
    if ax is None:
        ratios = [2 if s == "mode" else 3 for s in names]
        fig, axs = plt.subplots(len(names), 1, sharex=True, squeeze=False, figsize=(7, 2.2 * len(names) + 0.6),
                                height_ratios=ratios, layout="constrained")
        axes = list(axs[:, 0])
    else:
        axes = list(np.ravel(ax)) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
        names = names[:len(axes)]
        axes = axes[:len(names)]
        fig = axes[0].figure
    y = resp.y if resp.ntraces else resp.y[:, None, :]
    t = resp.time
    lines = np.empty((len(axes), 1), dtype=object)
    for k, (a, name) in enumerate(zip(axes, names)):
        i = resp.output_labels.index(name)
        drawn = []
        for j in range(y.shape[1]):
            label = resp.trace_labels[j] if resp.ntraces and resp.ntraces <= 8 else None
            if name == "mode":
                drawn += a.step(t, y[i, j], where="post", label=label)
            else:
                drawn += a.plot(t, y[i, j], lw=0.9 if y.shape[1] > 1 else 1.5, label=label)
        if name == "mode":
            codes = sorted({int(m) for m in np.unique(y[i][np.isfinite(y[i])])})
            a.set_yticks(codes, [describe_mode(m) for m in codes], fontsize="small")
            a.set_ylabel("mode")
        else:
            a.set_ylabel(f"{name} {_UNITS.get(name, '')}".strip())
        if name == "theta_l" and resp.ninputs:
            for rv in np.unique(resp.u[0][..., 0]):
                drawn.append(a.axhline(rv, color="k", ls="--", lw=0.8, label=f"r = {rv:g} rad"))
        lines[k, 0] = drawn
    axes[0].set_title(resp.scenario, fontsize="medium")
    legend = None
    if "theta_l" in names[:1] and (resp.ninputs or (resp.ntraces and resp.ntraces <= 8)):
        legend = np.empty((len(axes), 1), dtype=object)
        legend[0, 0] = axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("t [s]")
    return ct.ControlPlot(lines, np.array(axes, dtype=object).reshape(-1, 1), fig, legend=legend)
