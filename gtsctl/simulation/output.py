"""CSV export and plots of a simulation result."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.models.dynamics import describe_mode

__all__ = ["CSV_COLUMNS", "write_csv", "plot_result"]

CSV_COLUMNS = ("t", "theta_l", "omega_l", "theta_m", "omega_m", "tau", "mode")
"""Columns of :func:`write_csv`."""


def write_csv(result, path: str | Path) -> Path:
    """Write a :class:`~gtsctl.simulation.result.SimulationResult` as columns ``t, theta_l, omega_l, theta_m, omega_m, tau, mode`` to ``path``.

    Raises
    ------
    GtsctlInputError
        If the file cannot be written (the message names the path).
    """
    path = Path(path)
    rows = np.column_stack([result.t, result.states.T, result.tau, result.mode])
    try:
        with path.open("w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh)
            writer.writerow(CSV_COLUMNS)
            for row in rows:
                writer.writerow([repr(float(v)) for v in row[:-1]] + [int(row[-1])])
    except OSError as exc:
        raise GtsctlInputError(f"cannot write CSV file {str(path)!r}: {exc.strerror}") from None
    return path


def plot_result(result, ax=None):
    """Plot a :class:`~gtsctl.simulation.result.SimulationResult`: the load angle and the reference; with ``ax=None`` also torque and mode.

    Parameters
    ----------
    ax : matplotlib Axes, sequence of 3 Axes, or None
        One Axes: the load angle only.  Three Axes (or None: a new figure with three
        stacked panels): load angle and reference, motor torque, mode.

    Returns
    -------
    list of Axes
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7), height_ratios=[3, 2, 1])
        axes = list(axes)
    elif isinstance(ax, (list, tuple, np.ndarray)):
        axes = list(ax)
    else:
        axes = [ax]
    a0 = axes[0]
    a0.plot(result.t, result.theta_l, label=r"$\theta_l$")
    a0.axhline(result.r, color="k", ls="--", lw=0.8, label="r")
    a0.set_ylabel("load angle [rad]")
    friction = f", {result.friction} friction" if result.plant == "physical" else ""
    a0.set_title(f"{result.plant} plant{friction}, controller {result.controller}, method {result.method}, "
                 f"r = {result.r:g} rad")
    a0.legend(loc="best")
    if len(axes) >= 2:
        axes[1].plot(result.t, result.tau)
        axes[1].set_ylabel(r"$\tau$ [N m]")
    if len(axes) >= 3:
        axes[2].step(result.t, result.mode, where="post")
        codes = sorted({int(m) for m in np.unique(result.mode)})
        axes[2].set_yticks(codes, [describe_mode(m) for m in codes], fontsize="small")
        axes[2].set_ylabel("mode")
    axes[-1].set_xlabel("t [s]")
    return axes
