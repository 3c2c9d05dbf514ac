"""Experiment design: excitations, synthetic measured records, the intervals to expect.

:func:`excitation` writes a torque for the rig (a chirp, a PRBS or steps) sampled at the
drive's rate; :func:`synthesize` turns it into the record a rig would give, from any
parameter set, with the sensors of a real one: encoder quantization (counts per revolution)
and torque noise (the drive's ripple about the command, which the torque sensor records), at
the sample rate.  :func:`expected_intervals` says, before any
measurement, how well a planned input determines each parameter: the covariance
sigma^2 (J^T J)^-1 at the nominal parameters, sigma the encoders' quantization noise
(step / sqrt(12)).

The default excitation (a chirp of 3 N m, twice Table 1's breakaway F_s = 1.5 N m, from
0.5 to 8 Hz) reverses the motor every half period, so q crosses the gap both ways, and its
speeds span both sides of v_sw.
"""

from __future__ import annotations

import math

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.identify.record import MEASURED, Record, record_from_arrays
from gtsctl.params import TABLE1, GearboxParams

__all__ = ["KINDS", "DEFAULT_COUNTS", "DEFAULT_TORQUE_NOISE", "excitation", "synthesize", "expected_intervals"]

KINDS = ("chirp", "prbs", "steps")
DEFAULT_COUNTS = 2 ** 16
"""Encoder counts per revolution (a 16-bit encoder: steps of 2 pi / 65536 = 9.6e-5 rad)."""
DEFAULT_TORQUE_NOISE = 0.005
"""Standard deviation of the torque sensor's noise [N m] (about 0.2 % of a 3 N m excitation)."""


def excitation(kind: str = "chirp", t_final: float = 20.0, tau_max: float = 3.0, rate: float = 1000.0,
               seed: int = 0, f0: float = 0.5, f1: float = 8.0) -> tuple[np.ndarray, np.ndarray]:
    """A torque excitation sampled at ``rate``: (t [s], tau [N m]).

    Parameters
    ----------
    kind : {'chirp', 'prbs', 'steps'}
        'chirp': tau_max sin(2 pi (f0 t + (f1 - f0) t^2 / (2 t_final))); 'prbs': +-tau_max,
        switching at random multiples of 50 ms (seeded); 'steps': tau_max times 1, -1, 0.5,
        -0.5, 0.75, -0.75, 0.25, -0.25, each for t_final / 8.
    t_final : float
        Length [s].
    tau_max : float
        Amplitude [N m].
    rate : float
        Sample rate [Hz].
    seed : int
        Seed of the PRBS.
    f0, f1 : float
        Chirp start and end frequencies [Hz].

    Returns
    -------
    t, tau : ndarray

    See Also
    --------
    synthesize, expected_intervals

    Examples
    --------
    >>> t, tau = excitation("steps", t_final=0.8, tau_max=2.0, rate=10.0)
    >>> tau.tolist()
    [2.0, -2.0, 1.0, -1.0, 1.5, -1.5, 0.5, -0.5, -0.5]
    """
    if kind not in KINDS:
        raise GtsctlInputError(f"kind = {kind!r}; choose one of {', '.join(KINDS)}")
    for name, v in (("t_final", t_final), ("tau_max", tau_max), ("rate", rate)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise GtsctlInputError(f"{name} = {v!r} must be a finite number > 0")
    n = int(round(t_final * rate)) + 1
    t = np.arange(n) / rate
    if kind == "chirp":
        tau = tau_max * np.sin(2 * np.pi * (f0 * t + (f1 - f0) * t ** 2 / (2 * t_final)))
    elif kind == "prbs":
        rng = np.random.default_rng(seed)
        dwell = max(1, int(round(0.05 * rate)))
        levels = np.where(rng.random(n // dwell + 1) < 0.5, -1.0, 1.0)
        tau = tau_max * levels[np.arange(n) // dwell]
    else:
        pattern = np.array([1, -1, 0.5, -0.5, 0.75, -0.75, 0.25, -0.25])
        tau = tau_max * pattern[np.minimum((np.arange(n) * 8) // max(n - 1, 1), 7)]
    return t, tau


def synthesize(t, tau, params: GearboxParams = TABLE1, *, plant: str = "physical", friction: str | None = "stribeck",
               counts: int = DEFAULT_COUNTS, torque_noise: float = DEFAULT_TORQUE_NOISE, rng=None,
               x0=(0.0, 0.0, 0.0, 0.0), hold: str = "zoh") -> Record:
    """The record a rig with ``params`` would give for the command (t, tau): quantized encoders, noisy torque.

    The drive applies tau + N(0, torque_noise^2) at each sample (zero-order hold), and the
    torque sensor records what was applied; the angles theta_l, theta_m are quantized to
    2 pi / ``counts``.  (A noisy torque *reading* of a clean torque is another experiment: an
    output-error fit then integrates the reading's noise through the free motor and is biased;
    on a 5 s chirp, 0.005 N m of reading noise left a theta_m residual RMS of 8.6e-4 rad, 30x
    the quantization, and alpha_r 23 % low.)

    Parameters
    ----------
    t, tau : array_like
        The excitation (:func:`excitation`).
    params : GearboxParams
        The rig's true parameters.
    plant, friction : str
        The rig's model.
    counts : int
        Encoder counts per revolution.
    torque_noise : float
        Torque sensor noise (standard deviation) [N m].
    rng : numpy.random.Generator, optional
        Source of the noise (default a generator seeded 0).
    x0 : sequence of 4 floats
        The rig's initial state (at rest in the gap by default).
    hold : {'zoh', 'linear'}
        How the drive applies the torque between samples.

    Returns
    -------
    Record
        Measured theta_l and theta_m.

    Raises
    ------
    GtsctlNumericalError
        The rig's run failed.

    See Also
    --------
    excitation, gtsctl.identify.fit.fit_record

    Examples
    --------
    >>> rec = synthesize(*excitation("prbs", t_final=0.2), counts=4096)
    >>> step = 2 * np.pi / 4096                    # the angles are whole encoder counts
    >>> bool(np.allclose(rec.measured["theta_m"] / step, np.round(rec.measured["theta_m"] / step)))
    True
    """
    from gtsctl.identify.fit import simulate_record

    rng = np.random.default_rng(0) if rng is None else rng
    t = np.asarray(t, dtype=float)
    applied = np.asarray(tau, dtype=float) + torque_noise * rng.standard_normal(t.size)
    drive = record_from_arrays(t, applied, theta_l=np.zeros(t.size), theta_m=np.zeros(t.size))
    res = simulate_record(drive, [params], plant=plant, friction=friction, hold=hold, x0=np.asarray(x0, float))
    if res.status[0] != 0:
        from gtsctl.errors import GtsctlNumericalError

        raise GtsctlNumericalError(f"the synthetic rig's run failed: {res.messages[0]}")
    step = 2 * np.pi / int(counts)
    theta_l = np.round(res.x[0, 0] / step) * step
    theta_m = np.round(res.x[0, 2] / step) * step
    return record_from_arrays(t, applied, source="synthetic", theta_l=theta_l, theta_m=theta_m)


def expected_intervals(t, tau, params: GearboxParams = TABLE1, *, plant: str = "physical",
                       friction: str | None = "stribeck", free=None, counts: int = DEFAULT_COUNTS,
                       outputs=("theta_l", "theta_m"), hold: str = "zoh") -> dict:
    """The 95 % half-width to expect for each free parameter from a planned input, before measuring.

    The covariance sigma^2 (J^T J)^-1 of a fit at the nominal parameters, with sigma the
    encoders' quantization noise 2 pi / counts / sqrt(12) on each measured angle (speeds, if
    listed, get the same sigma per sample: a crude stand-in).

    Parameters
    ----------
    t, tau : array_like
        The planned excitation.
    params : GearboxParams
        The nominal parameters (your best guess; default Table 1).
    plant, friction, free, hold
        As :func:`~gtsctl.identify.fit.fit_record`.
    counts : int
        Encoder counts per revolution.
    outputs : sequence of str
        The signals that will be measured.

    Returns
    -------
    dict of str -> dict
        Per free parameter: ``nominal``, ``stderr``, ``ci95_halfwidth``, ``relative`` (half-width / nominal);
        ``inf`` for a parameter the plan does not determine (a part of it in the Jacobian's null
        space, e.g. every parameter of a plan that never moves the motor).

    See Also
    --------
    excitation, gtsctl.identify.result.FitResult : the intervals a fit reports after measuring.

    Examples
    --------
    A PRBS of 0.5 s determines the gap to better than 5 % (Table 1, 16-bit encoders):

    >>> e = expected_intervals(*excitation("prbs", t_final=0.5), free=("alpha_r", "alpha_l"))
    >>> all(v["relative"] < 0.05 for v in e.values())
    True
    """
    from gtsctl.identify.fit import FitProblem, default_free, simulate_record

    free = tuple(default_free(plant, friction) if free is None else free)
    t = np.asarray(t, dtype=float)
    bad = [o for o in outputs if o not in MEASURED]
    if bad:
        raise GtsctlInputError(f"output {bad[0]!r} is not a measured signal ({', '.join(MEASURED)})")
    zero = record_from_arrays(t, tau, **{o: np.zeros(t.size) for o in outputs})
    res = simulate_record(zero, [params], plant=plant, friction=friction, hold=hold, x0=np.zeros(4))
    rows = {name: MEASURED.index(name) for name in outputs}
    nominal = record_from_arrays(t, tau, **{o: res.x[0, rows[o]] for o in outputs})
    sigma = 2 * np.pi / int(counts) / math.sqrt(12.0)
    s0 = np.array([getattr(params, n) for n in free])
    scale = np.where(s0 != 0, np.abs(s0), 1.0)
    problem = FitProblem(nominal, plant, friction, hold, params, free, scale, np.full(len(outputs), 1.0 / sigma),
                       np.zeros(4))
    J = problem.jac(s0 / scale) / scale
    cov = np.linalg.pinv(J.T @ J, hermitian=True)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    # a parameter with a part in the Jacobian's null space is not determined by the plan: pinv would
    # give it a finite (even zero) error, e.g. 0 for a plan that never moves the motor
    _, sv, vt = np.linalg.svd(J * scale, full_matrices=True)
    rank = int(np.sum(sv > sv.max(initial=0.0) * 1e-10)) if sv.size else 0
    open_ = np.any(np.abs(vt[rank:]) > 1e-6, axis=0) if rank < len(free) else np.zeros(len(free), bool)
    se = np.where(open_, np.inf, se)
    return {name: {"nominal": float(s0[i]), "stderr": float(se[i]), "ci95_halfwidth": float(1.96 * se[i]),
                   "relative": float(1.96 * se[i] / abs(s0[i])) if s0[i] else math.inf}
            for i, name in enumerate(free)}
