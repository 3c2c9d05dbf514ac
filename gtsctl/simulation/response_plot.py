"""The plot of the one time result (:class:`~gtsctl.simulation.response.GtsResponse`): a ``control.ControlPlot``.

Computing and plotting are apart (STYLE.md 4): :mod:`gtsctl.simulation.response` holds the
result, this module draws it -- one panel per signal, every trace overlaid, the reference
dashed on the load angle, the mode as steps named by
:func:`gtsctl.models.dynamics.describe_mode`.  python-control and matplotlib are imported
only when a plot is drawn.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from gtsctl.models.dynamics import describe_mode

__all__ = ["plot_response"]

_UNITS = {"theta_l": "[rad]", "omega_l": "[rad/s]", "theta_m": "[rad]", "omega_m": "[rad/s]", "tau": "[N m]",
          "q": "[rad]", "T_mesh": "[N m]", "z": "[rad s]"}


def _panels(resp, signals) -> list[str]:
    if signals is not None:
        missing = [s for s in signals if s not in resp.output_labels]
        if missing:
            raise ValueError(f"signals {missing} not in this response; it has {resp.output_labels}")
        return list(signals)
    return [s for s in ("theta_l", "tau", "mode") if s in resp.output_labels]


def plot_response(resp, ax=None, signals: Sequence[str] | None = None):
    """Plot a :class:`GtsResponse`: one panel per signal, every trace overlaid.

    Parameters
    ----------
    resp : GtsResponse
        The time result (one trace, or several).
    ax : matplotlib Axes, sequence of Axes, or None
        None: a new figure with one stacked panel per signal (shared time axis).  One Axes:
        the first signal only.  A sequence: its first ``len(ax)`` signals.
    signals : sequence of str, optional
        Output names, one panel each (default ``theta_l, tau, mode``, those present; ``q``
        for a run with a cycle detection, the measured periods shaded).  ``theta_l`` is
        drawn with the reference r (dashed); ``mode`` as steps with the mode names of
        :func:`gtsctl.models.dynamics.describe_mode` as tick labels, the mode-changing
        events as grey lines.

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
    >>> from gtsctl.simulation.response import time_response
    >>> resp = time_response([0.0, 1.0, 2.0], [[0, 1, 1], [0, 0, 0], [0, 10, 10], [0, 0, 0]],
    ...                      {"tau": [1.0, 0.0, 0.0], "mode": [0, 1, 1]}, r=1.0, scenario="demo")
    >>> cplt = plot_response(resp)
    >>> cplt.axes.shape, cplt.axes[0, 0].get_title()
    ((3, 1), 'demo')
    >>> [t.get_text() for t in cplt.axes[2, 0].get_yticklabels()]    # describe_mode(0), (1)
    ['backlash, low speed', 'contact, low speed']
    >>> matplotlib.pyplot.close("all")
    """
    import control as ct
    import matplotlib.pyplot as plt

    if signals is None and resp.detection is not None:
        signals = ("q",)  # a PID loop: the cycle of q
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
    if "mode" in names and resp.events:  # mode-changing events as grey lines
        a = axes[names.index("mode")]
        for e in resp.events:
            if e.old_mode != e.new_mode:
                a.axvline(e.t, color="0.8", lw=0.5, zorder=0)
    if "q" in names and resp.cycle is not None:  # the periods measured, shaded; the cycle's mean
        a = axes[names.index("q")]
        a.axvspan(resp.cycle.t_start, resp.cycle.t_end, color="0.9", zorder=0)
        a.axhline(resp.cycle.mean, color="k", lw=0.5, ls=":")
    axes[0].set_title(resp.scenario, fontsize="medium")
    legend = None
    if "theta_l" in names[:1] and (resp.ninputs or (resp.ntraces and resp.ntraces <= 8)):
        legend = np.empty((len(axes), 1), dtype=object)
        legend[0, 0] = axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("t [s]")
    return ct.ControlPlot(lines, np.array(axes, dtype=object).reshape(-1, 1), fig, legend=legend)
