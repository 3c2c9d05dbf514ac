"""A measured torque record as the plant's input: :class:`TabulatedInput`.

The record tau(t_k) drives the plant open loop, interpolated by a zero-order hold or
linearly.  It is a declaration element of :mod:`gtsctl.models.hybrid_gts`, not a special
case of the engine: the controller kind ``CTRL_TABLE`` reads the table from the data
(``GtsData.tab``), the mode integer carries the sample interval k (``MODE_STRIDE``), and
each sample instant t_{k+1} is the guard ``G_SAMPLE`` (g = t - t_{k+1}, direction +1) whose
transition keeps the state and moves to interval k + 1.  So every sample instant is a knot
of the solution: no step straddles a jump of the held torque (or a kink of the linear one),
and the result is the exact flow of each interval to the integrator's tolerance.

The sample events count against the engine's chatter rule (at most ``event_burst``
events in any window of ``event_burst / max_event_rate`` s): a 1 kHz record alone fires 50
events in 50 ms, the default limit.  :meth:`TabulatedInput.event_limits` raises the burst by
the most sample instants any such window holds, and keeps the window: the plant's own events
keep the allowance they had.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.validation import choice

__all__ = ["HOLDS", "TabulatedInput"]

HOLDS = ("zoh", "linear")
"""How the torque between samples is taken: held (zero-order hold) or the line to the next sample."""


@dataclasses.dataclass(frozen=True)
class TabulatedInput:
    """A tabulated motor torque tau(t) [N m], zero-order hold or linear between the samples.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample instants [s], finite, strictly increasing, n >= 1.
    tau : array_like, shape (n,)
        Torque at each instant [N m], finite.
    hold : {'zoh', 'linear'}
        'zoh': tau_k on [t_k, t_{k+1}); 'linear': the line from tau_k to tau_{k+1}.  After
        the last sample the last value is held; before the first there is no torque defined.

    Raises
    ------
    GtsctlInputError
        Shapes, non-finite values, times not strictly increasing, an unknown ``hold``.

    See Also
    --------
    gtsctl.simulation.events.simulate_events : ``controller=TabulatedInput(...)``.
    gtsctl.simulation.batch.run_batch : ``controller=TabulatedInput(...)``: many parameter sets, one record.
    gtsctl.models.hybrid_gts.table_torque : the kernel that evaluates it.

    Examples
    --------
    >>> inp = TabulatedInput([0.0, 0.1, 0.2], [1.0, 2.0, 0.0], hold="linear")
    >>> inp.torque([0.05, 0.15, 0.3]).round(12).tolist()   # halfway up, halfway down, the last value held
    [1.5, 1.0, 0.0]
    >>> TabulatedInput([0.0, 0.1, 0.2], [1.0, 2.0, 0.0]).torque([0.05, 0.1]).tolist()   # zero-order hold
    [1.0, 2.0]
    >>> TabulatedInput([0.0, 0.1, 0.1], [1.0, 2.0, 0.0])
    Traceback (most recent call last):
    ...
    gtsctl.errors.GtsctlInputError: TabulatedInput: t must be strictly increasing (t[2] = 0.1 s after t[1] = 0.1 s)
    """

    t: np.ndarray
    tau: np.ndarray
    hold: str = "zoh"

    def __post_init__(self) -> None:
        choice("hold", self.hold, HOLDS)
        try:
            t = np.array(self.t, dtype=float).ravel()
            tau = np.array(self.tau, dtype=float).ravel()
        except (TypeError, ValueError):
            raise GtsctlInputError("TabulatedInput: t and tau must be numbers") from None
        if t.size < 1 or t.size != tau.size:
            raise GtsctlInputError(f"TabulatedInput: t has {t.size} values and tau {tau.size}; give as many, at least 1")
        if not np.all(np.isfinite(t)):
            raise GtsctlInputError(f"TabulatedInput: t[{int(np.flatnonzero(~np.isfinite(t))[0])}] is not finite")
        if not np.all(np.isfinite(tau)):
            i = int(np.flatnonzero(~np.isfinite(tau))[0])
            raise GtsctlInputError(f"TabulatedInput: tau[{i}] = {float(tau[i])!r} is not finite")
        bad = np.flatnonzero(np.diff(t) <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise GtsctlInputError(f"TabulatedInput: t must be strictly increasing (t[{i}] = {t[i]:g} s after "
                                   f"t[{i - 1}] = {t[i - 1]:g} s)")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "tau", tau)

    @property
    def slopes(self) -> np.ndarray:
        """Slope of each interval [N m/s]: 0 for the zero-order hold and after the last sample."""
        s = np.zeros(self.t.size)
        if self.hold == "linear" and self.t.size > 1:
            s[:-1] = np.diff(self.tau) / np.diff(self.t)
        return s

    def torque(self, t) -> np.ndarray:
        """The interpolated torque at times ``t`` [s] (>= t[0]), as the engine applies it [N m]."""
        tt = np.asarray(t, dtype=float)
        k = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, self.t.size - 1)
        return self.tau[k] + self.slopes[k] * (tt - self.t[k])

    def table(self, t0: float = 0.0) -> np.ndarray:
        """Rows (t_k [s], tau_k [N m], s_k [N m/s]) from the run's start t0 on (``GtsData.tab``).

        The interval holding t0 becomes the first row, starting at t0 with the value there
        (the same line): the run starts in interval 0, and its sample events are the later rows.

        Raises
        ------
        GtsctlInputError
            If the record starts after t0 (no torque is known there).
        """
        if t0 < self.t[0]:
            raise GtsctlInputError(f"TabulatedInput starts at t = {self.t[0]:g} s, after the run's start t0 = {t0:g} s")
        k = int(np.searchsorted(self.t, t0, side="right") - 1)
        tab = np.column_stack([self.t, self.tau, self.slopes])[k:].copy()
        tab[0, 1] = self.tau[k] + self.slopes[k] * (t0 - self.t[k])
        tab[0, 0] = t0
        return np.ascontiguousarray(tab)

    def event_limits(self, max_event_rate: float, event_burst: int, t0: float = 0.0) -> tuple[float, int]:
        """The chatter rule (rate, burst) with room for the sample events, in the same window.

        The window w = event_burst / max_event_rate is kept; the burst grows by the most
        sample instants any closed window of length w holds, so the plant's own events keep
        their allowance of ``event_burst`` per window.

        Parameters
        ----------
        max_event_rate : float
            The rule's rate without the record [1/s].
        event_burst : int
            Its burst.
        t0 : float
            The run's start [s] (the instants after it fire).

        Returns
        -------
        (float, int)
            max_event_rate [1/s] and event_burst for the run with this input.

        Examples
        --------
        A 1 kHz record: a 50 ms window holds 51 instants (both ends), so 50 + 51 = 101 per 50 ms:

        >>> inp = TabulatedInput(np.arange(2001) * 1e-3, np.zeros(2001))
        >>> inp.event_limits(1000.0, 50)
        (2020.0, 101)
        """
        times = self.table(t0)[1:, 0]
        window = event_burst / max_event_rate
        n_w = 0
        if times.size:
            n_w = int(np.max(np.searchsorted(times, times + window * (1.0 + 1e-12), side="right") - np.arange(times.size)))
        burst = int(event_burst) + n_w
        return float(burst / window) if math.isfinite(window) and window > 0 else float(max_event_rate), burst

    def __repr__(self) -> str:
        return (f"TabulatedInput({self.t.size} samples on [{self.t[0]:g}, {self.t[-1]:g}] s, hold={self.hold!r}, "
                f"|tau| <= {np.max(np.abs(self.tau)):.4g} N m)")
