"""CSV export and plots of a simulation result."""

from __future__ import annotations

import contextlib
import csv
import os
import tempfile
from pathlib import Path
from typing import TextIO

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.models.dynamics import describe_mode

__all__ = ["CSV_COLUMNS", "write_csv", "plot_result"]

CSV_COLUMNS = ("t", "theta_l", "omega_l", "theta_m", "omega_m", "tau", "mode")
"""Columns of :func:`write_csv`."""


def write_csv(result, path: str | Path | TextIO) -> Path | TextIO:
    """Write a :class:`~gtsctl.simulation.result.SimulationResult` as columns ``t, theta_l, omega_l, theta_m, omega_m, tau, mode``.

    Parameters
    ----------
    result : SimulationResult
    path : str, Path or text stream
        A file name: written atomically (a temporary file in the same folder replaces
        ``path`` once complete; on any error or interrupt ``path`` is left as it was).
        A text stream (``sys.stdout``, an open file): written to it.

    Raises
    ------
    GtsctlInputError
        If the file cannot be written (the message names the path).
    """
    if hasattr(path, "write"):
        _write_rows(result, path)
        return path
    path = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as fh:
            _write_rows(result, fh)
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise GtsctlInputError(f"cannot write CSV file {str(path)!r}: {exc.strerror or exc}") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return path


def _write_rows(result, fh: TextIO) -> None:
    rows = np.column_stack([result.t, result.states.T, result.tau, result.mode])
    writer = csv.writer(fh)
    writer.writerow(CSV_COLUMNS)
    for row in rows:
        writer.writerow([repr(float(v)) for v in row[:-1]] + [int(row[-1])])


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
