"""Benchmark of the event-exact engine on one plant: the ways to simulate it, side by side.

Scenario: the paper's (Table 1, FL law with poles -3, x0 = [2, 0.5, 10, 1], r = 2, 10 s)
on the chosen plant and friction.  Timed in one process, medians of ``repeat`` runs after
one untimed warm-up, the compiled runs interleaved:

* ``iop``: ``control.input_output_response`` on the state-decided interconnect
  (:meth:`FastClosedLoop.system`) -- what the switches look like to a plain solver;
* ``events_scipy``: the hybrid engine's scipy back end (``solve_ivp`` RK45 per segment);
* ``events_fast``: the compiled back end (the same declaration, compiled RK45);
* ``ivp_fast``: the compiled state-decided loop (``FastClosedLoop.simulate(engine='ivp')``).

``events_ratio = events_scipy / events_fast`` (goal >= 100 on hybrid4 and Stribeck) and
``events_vs_ivp = events_fast / ivp_fast`` (goal <= 3) measure the two promises;
``events_max_abs_diff`` is max |x_scipy - x_fast| over the grid and the states.  A batch of
random initial states (event-exact, :func:`~gtsctl.simulation.batch.run_batch`) gives the
per-run cost of a Monte Carlo study.
"""

from __future__ import annotations

import statistics
import time
import warnings

import numpy as np

from gtsctl.errors import GtsctlInputError
from gtsctl.models.scenario import PAPER_REFERENCE, PAPER_T_FINAL, PAPER_X0
from gtsctl.params import TABLE1

__all__ = ["EVENTS_BATCH", "run_events_bench", "random_gap_states"]

EVENTS_BATCH = 1000
"""Runs of the event-exact batch."""
SEED = 20261215


def random_gap_states(n: int, rng: np.random.Generator, params=TABLE1) -> np.ndarray:
    """n initial states with the teeth inside the gap (q in [-alpha_l, alpha_r], as hybrid4 requires).

    theta_l ~ U(1, 3) rad, omega_l ~ U(-1, 1) rad/s, omega_m ~ U(-2, 2) rad/s, and
    q = theta_m - k_g theta_l ~ U(-0.99 alpha_l, 0.99 alpha_r).

    Parameters
    ----------
    n : int
        Number of states.
    rng : numpy.random.Generator
        The random source (seed it for a repeatable batch).
    params : GearboxParams
        Its ``k_g`` and half-gaps ``alpha_r, alpha_l`` [rad] (default Table 1).

    Returns
    -------
    ndarray, shape (n, 4)
        Rows ``theta_l, omega_l, theta_m, omega_m`` [rad, rad/s, rad, rad/s].

    See Also
    --------
    run_events_bench : its batch starts from these.
    gtsctl.simulation.batch.run_batch : runs them.

    Examples
    --------
    >>> import numpy as np
    >>> from gtsctl.params import TABLE1
    >>> X = random_gap_states(1000, np.random.default_rng(0))
    >>> q = X[:, 2] - TABLE1.k_g * X[:, 0]
    >>> X.shape, bool(np.all((-0.99 * 0.002 <= q) & (q <= 0.99 * 0.001)))   # Table 1: alpha_l 2 mrad, alpha_r 1 mrad
    ((1000, 4), True)
    >>> bool(np.all((1.0 <= X[:, 0]) & (X[:, 0] <= 3.0)))
    True
    """
    th_l = rng.uniform(1.0, 3.0, n)
    q = rng.uniform(-0.99 * params.alpha_l, 0.99 * params.alpha_r, n)
    return np.column_stack([th_l, rng.uniform(-1.0, 1.0, n), params.k_g * th_l + q, rng.uniform(-2.0, 2.0, n)])


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def run_events_bench(plant: str = "hybrid4", friction: str | None = None, repeat: int = 5, rtol: float = 1e-8,
                     atol: float = 1e-10, n_points: int = 1001, batch: int = EVENTS_BATCH) -> dict:
    """Time the paper's scenario on ``plant`` four ways (see the module notes); a JSON-ready dict.

    Parameters
    ----------
    plant : {'hybrid4', 'physical', 'smooth'}
        The plant under the FL law (poles -3, r = 2 rad, 10 s).
    friction : str, optional
        Friction of the physical plant ('viscous' default, 'stribeck', 'two-line'); the other
        plants take the two-line model of eq. 7.
    repeat : int
        Timed runs of each way (>= 5), after one untimed warm-up.
    rtol, atol : float
        Tolerances of every way.
    n_points : int
        Output grid on [0, 10] s.
    batch : int
        Runs of the event-exact batch from :func:`random_gap_states` (seeded); 0 skips it.

    Returns
    -------
    dict
        Medians ``iop_s``, ``events_scipy_s``, ``events_fast_s``, ``ivp_fast_s`` [s]; the ratios
        ``events_ratio``, ``events_vs_ivp``, ``iop_vs_events_fast``; ``events_max_abs_diff``
        (scipy against compiled back end); both back ends' ``switch_count_*``;
        ``theta_l_final`` [rad] of three ways; every run in ``runs``; with a batch
        ``events_batch_*`` (per-run time [s], runs ok, mean switch count).

    Raises
    ------
    GtsctlInputError
        Bad plant/friction or repeat < 5.

    See Also
    --------
    gtsctl.simulation.bench.run_bench : the smooth-plant benchmark (fast path against python-control).
    gtsctl.simulation.events.simulate_events : the engine call timed.

    Examples
    --------
    The smallest real run (11 output points, loose tolerances, no batch); it shows structure,
    not speed: the two back ends run one declaration, so they see the same switches and
    the same trajectory (``tests/test_engine_agreement.py``: within 1e-7).

    >>> d = run_events_bench("smooth", repeat=5, rtol=1e-3, atol=1e-5, n_points=11, batch=0)   # ~1 s: the 5 repeats are the minimum
    >>> d["switch_count_scipy"] == d["switch_count_fast"], d["events_ratio"] > 0, len(d["runs"]["events_fast_s"])
    (True, True, 5)
    >>> bool(d["events_max_abs_diff"] < 1e-4)
    True
    """
    import control as ct

    from gtsctl.models.scenario import PAPER_POLES
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.events import fl_feedback, simulate_events
    from gtsctl.simulation.fastpath import FastClosedLoop

    if int(repeat) != repeat or repeat < 5:
        raise GtsctlInputError(f"repeat = {repeat!r} must be an integer >= 5")
    if plant != "physical" and friction not in (None, "two-line"):
        raise GtsctlInputError(f"friction = {friction!r} applies to the physical plant only")
    fr = friction or ("viscous" if plant == "physical" else "two-line")
    loop = FastClosedLoop(plant=plant, friction=fr if plant == "physical" else "viscous")
    t_eval = np.linspace(0.0, PAPER_T_FINAL, int(n_points))
    x0 = np.array(PAPER_X0)
    law = fl_feedback(PAPER_POLES, PAPER_REFERENCE, params=TABLE1)
    sys_ = loop.system()
    ev_fr = fr if plant == "physical" else None

    def iop():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return ct.input_output_response(sys_, t_eval, PAPER_REFERENCE, x0,
                                            solve_ivp_kwargs={"rtol": rtol, "atol": atol})

    def events_scipy():
        return simulate_events(plant, law, x0, PAPER_T_FINAL, params=TABLE1, friction=ev_fr, t_eval=t_eval,
                               method="RK45", rtol=rtol, atol=atol, backend="scipy")

    def events_fast():
        return simulate_events(plant, law, x0, PAPER_T_FINAL, params=TABLE1, friction=ev_fr, t_eval=t_eval,
                               method="RK45", rtol=rtol, atol=atol, backend="numba")

    def ivp_fast():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the bench knows ivp misses the switches: that is the point
            return loop.simulate(x0, PAPER_REFERENCE, t_eval=t_eval, rtol=rtol, atol=atol, engine="ivp")

    out = {name: fn() for name, fn in (("iop", iop), ("events_scipy", events_scipy), ("events_fast", events_fast),
                                        ("ivp_fast", ivp_fast))}  # warm-up (compiles)
    times = {name: [] for name in out}
    for _ in range(int(repeat)):
        for name, fn in (("iop", iop), ("events_scipy", events_scipy)):
            t, out[name] = _timed(fn)
            times[name].append(t)
    for i in range(int(repeat)):
        pair = (("events_fast", events_fast), ("ivp_fast", ivp_fast))
        for name, fn in (pair if i % 2 == 0 else pair[::-1]):
            t, out[name] = _timed(fn)
            times[name].append(t)
    med = {name: statistics.median(v) for name, v in times.items()}
    a, b = out["events_scipy"], out["events_fast"]
    theta_iop = np.asarray(out["iop"].outputs[list(out["iop"].output_labels).index("theta_l")])
    d = {
        "plant": plant, "friction": fr, "rtol": float(rtol), "atol": float(atol), "n_points": int(n_points),
        "iop_s": med["iop"], "events_scipy_s": med["events_scipy"], "events_fast_s": med["events_fast"],
        "ivp_fast_s": med["ivp_fast"],
        "events_ratio": med["events_scipy"] / med["events_fast"],
        "events_vs_ivp": med["events_fast"] / med["ivp_fast"],
        "iop_vs_events_fast": med["iop"] / med["events_fast"],
        "events_max_abs_diff": float(np.max(np.abs(a.x - b.x))),
        "switch_count_scipy": a.switch_count, "switch_count_fast": b.switch_count,
        "theta_l_final": {"events": float(b.x[0, -1]), "iop": float(theta_iop[-1]),
                          "ivp_fast": float(out["ivp_fast"].theta_l[-1])},
        "runs": {f"{name}_s": list(v) for name, v in times.items()},
    }
    if batch:
        X0 = random_gap_states(int(batch), np.random.default_rng(SEED))
        run_batch(loop, x0=X0[:2], t_eval=t_eval, rtol=rtol, atol=atol)  # warm-up (compiles the batch loop)
        bt, res = _timed(lambda: run_batch(loop, x0=X0, t_eval=t_eval, rtol=rtol, atol=atol))
        d.update({"events_batch_n": int(batch), "events_batch_per_run_s": bt / int(batch),
                  "events_batch_ok": int(np.count_nonzero(res.ok)),
                  "events_batch_switches_mean": float(np.mean(res.switch_count))})
    return d
