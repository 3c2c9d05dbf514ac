"""A measured record: loading a CSV, checking it, writing one.

A record is the time t [s], the motor torque tau [N m] that drove the gearbox, and at least
one measured signal: the encoder angles theta_m, theta_l [rad] and, optionally, the speeds
omega_m, omega_l [rad/s].  The default column names are the toolkit's own signal names;
other names are mapped (``columns={'tau': 'torque_Nm'}``).  A record that cannot be fitted
(a missing column, a time that does not increase, a NaN, too few samples) is refused with
one line naming the value.
"""

from __future__ import annotations

import csv
import dataclasses
import io
from pathlib import Path
from typing import Mapping

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.simulation.tabulated import TabulatedInput

__all__ = ["SIGNALS", "MEASURED", "MIN_SAMPLES", "Record", "load_record", "record_from_arrays"]

SIGNALS = ("t", "tau", "theta_l", "omega_l", "theta_m", "omega_m")
"""Column names a record may have (the toolkit's signal names): t and tau, then the measured ones."""
MEASURED = ("theta_l", "omega_l", "theta_m", "omega_m")
"""The measurable signals, in state order (x1..x4 of the plant)."""
MIN_SAMPLES = 20
"""Fewest samples a record may have (a fit needs many more residuals than free parameters)."""


@dataclasses.dataclass(frozen=True)
class Record:
    """A measured record on one time grid.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times [s], starting at 0 (a record's own start is kept in ``t_offset``).
    tau : ndarray, shape (n,)
        Motor torque at each sample [N m].
    measured : dict of str -> ndarray, shape (n,)
        The measured signals present, among :data:`MEASURED` [rad, rad/s].
    t_offset : float
        The first time of the file [s] (subtracted from ``t``).
    source : str
        Where it came from (a file name), for messages.

    See Also
    --------
    load_record, record_from_arrays

    Examples
    --------
    >>> rec = record_from_arrays(np.arange(20) * 1e-3 + 5.0, np.ones(20), theta_m=np.zeros(20))
    >>> float(rec.t[0]), rec.t_offset, rec.outputs, rec.n
    (0.0, 5.0, ('theta_m',), 20)
    """

    t: np.ndarray
    tau: np.ndarray
    measured: dict
    t_offset: float = 0.0
    source: str = "record"

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def outputs(self) -> tuple:
        """Names of the measured signals, in state order."""
        return tuple(name for name in MEASURED if name in self.measured)

    def input(self, hold: str = "zoh") -> TabulatedInput:
        """The torque as the plant's input (:class:`~gtsctl.simulation.tabulated.TabulatedInput`)."""
        return TabulatedInput(self.t, self.tau, hold=hold)

    def x0(self) -> np.ndarray:
        """The initial state from the first sample: measured angles and speeds, 0 where not measured."""
        return np.array([float(self.measured[name][0]) if name in self.measured else 0.0 for name in MEASURED])


def record_from_arrays(t, tau, source: str = "record", **measured) -> Record:
    """A checked :class:`Record` from arrays (the checks of :func:`load_record`).

    Parameters
    ----------
    t, tau : array_like, shape (n,)
        Times [s] and torque [N m].
    source : str
        Name for messages.
    **measured : array_like, shape (n,)
        theta_l, omega_l, theta_m, omega_m (at least one).

    Returns
    -------
    Record

    Raises
    ------
    GtsctlInputError
        An unknown signal, no measured signal, lengths that differ, a NaN, a time that does
        not increase, fewer than :data:`MIN_SAMPLES` samples.

    See Also
    --------
    load_record

    Examples
    --------
    >>> record_from_arrays([0.0, 1.0], [0.0, 0.0], theta_m=[0.0, 0.0])
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: record: 2 samples is too short (at least 20)
    """
    unknown = sorted(set(measured) - set(MEASURED))
    if unknown:
        raise GtsctlInputError(f"{source}: unknown signal {unknown[0]!r}; measured signals are {', '.join(MEASURED)}")
    if not measured:
        raise GtsctlInputError(f"{source}: no measured signal; give at least one of {', '.join(MEASURED)}")
    cols = {"t": t, "tau": tau, **measured}
    arrays = {}
    for name, values in cols.items():
        try:
            a = np.array(values, dtype=float).ravel()
        except (TypeError, ValueError):
            raise GtsctlInputError(f"{source}: column {name!r} is not numbers") from None
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise GtsctlInputError(f"{source}: column {name!r} row {int(bad[0]) + 1} is {float(a[bad[0]])!r}, not a finite number")
        arrays[name] = a
    n = arrays["t"].size
    for name, a in arrays.items():
        if a.size != n:
            raise GtsctlInputError(f"{source}: column {name!r} has {a.size} values, t has {n}")
    if n < MIN_SAMPLES:
        raise GtsctlInputError(f"{source}: {n} samples is too short (at least {MIN_SAMPLES})")
    t = arrays.pop("t")
    step = np.flatnonzero(np.diff(t) <= 0.0)
    if step.size:
        i = int(step[0]) + 1
        raise GtsctlInputError(f"{source}: time does not increase at row {i + 1} (t = {t[i]:g} s after {t[i - 1]:g} s)")
    tau = arrays.pop("tau")
    return Record(t=t - t[0], tau=tau, measured=arrays, t_offset=float(t[0]), source=source)


def load_record(path: str | Path, columns: Mapping[str, str] | None = None) -> Record:
    """Read a measured record from a CSV file with a header row.

    Parameters
    ----------
    path : str or Path
        The CSV file (comma-separated, one header row of column names).
    columns : mapping of str to str, optional
        Toolkit signal name -> the file's column name, for the names that differ (e.g.
        ``{'tau': 'torque', 'theta_m': 'enc_motor'}``); the others are looked up by
        their own names (:data:`SIGNALS`).  Columns of other names are ignored.

    Returns
    -------
    Record

    Raises
    ------
    GtsctlInputError
        The file cannot be read, a mapped or required column (t, tau) is missing, a value
        is not a number, or the checks of :func:`record_from_arrays` fail.

    See Also
    --------
    record_from_arrays, gtsctl.identify.fit.fit_record

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "rig.csv"
    >>> rows = "\\n".join(f"{k * 0.001},{0.5},{k * 1e-4}" for k in range(30))
    >>> _ = path.write_text("time,torque,theta_m\\n" + rows + "\\n")
    >>> rec = load_record(path, columns={"t": "time", "tau": "torque"})
    >>> rec.n, rec.outputs
    (30, ('theta_m',))
    >>> load_record(path)
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: rig.csv: no column 't' (columns: time, torque, theta_m; map one with t=NAME)
    """
    columns = dict(columns or {})
    bad = sorted(set(columns) - set(SIGNALS))
    if bad:
        raise GtsctlInputError(f"column mapping {bad[0]!r}: not a signal name (use {', '.join(SIGNALS)})")
    p = Path(path)
    name = p.name
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise GtsctlInputError(f"{path}: cannot read the record ({getattr(exc, 'strerror', None) or exc})") from None
    rows = [row for row in csv.reader(io.StringIO(text)) if any(c.strip() for c in row)]
    if not rows:
        raise GtsctlInputError(f"{name}: the file is empty")
    header = [h.strip() for h in rows[0]]
    index = {h: i for i, h in enumerate(header)}
    data = {}
    for sig in SIGNALS:
        col = columns.get(sig, sig)
        if col not in index:
            if sig in ("t", "tau") or sig in columns:
                raise GtsctlInputError(f"{name}: no column {col!r} (columns: {', '.join(header)}; map one with "
                                       f"{sig}=NAME)")
            continue
        j = index[col]
        values = []
        for r, row in enumerate(rows[1:], start=1):  # data rows, 1-based (as record_from_arrays counts)
            try:
                values.append(float(row[j]))
            except (IndexError, ValueError):
                raise GtsctlInputError(f"{name}: row {r} column {col!r} is {row[j] if j < len(row) else ''!r}, "
                                       "not a number") from None
        data[sig] = values
    t, tau = data.pop("t"), data.pop("tau")
    return record_from_arrays(t, tau, source=name, **data)
