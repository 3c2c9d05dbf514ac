"""The fit's speed: the event-exact engine against python-control's input_output_response (issue 20, item 6).

Run:  python benchmarks/identify_speed.py [--t-final 20] [--short 1.0]

1. The issue's case: 8 parameters (``default_free('physical', 'stribeck')``) fitted to a
   20 s chirp record at 1 kHz (a synthetic Table 1 rig with J_l, alpha_r, alpha_l, F_s
   changed), warm (the engine compiled and cached first), with gtsctl.identify.fit_record:
   wall time, simulations, time per simulation.
2. One simulation of the same record by ``control.input_output_response`` on
   :func:`gtsctl.systems.plants.physical_plant` (Stribeck with its Karnopp band; solve_ivp
   RK45 at rtol 1e-6, its default tolerances would be looser still; the input interpolated
   linearly between the samples, as python-control does): the time per simulation, and the
   ratio to the engine's.  The projected python-control fit is that time times the engine
   fit's simulation count (the same least-squares path).
3. Side by side, complete: the same two-parameter fit (alpha_r, alpha_l) of a ``--short`` s
   record with either simulator inside scipy least_squares, forward-difference Jacobian (the
   gap's start Table 1, the other parameters the rig's): wall times and estimates.

Prints a markdown table with the machine's load average.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def _ct_simulate(sys_, t, tau, p, x0):
    import control as ct

    return ct.input_output_response(sys_, T=t, U=tau, X0=x0, params=p.to_dict(), solve_ivp_method="RK45",
                                    solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-9}).states


def _ct_fit(rec, start, free, x0):
    """least_squares over (alpha_r, alpha_l) with python-control as the simulator (forward differences)."""
    from scipy.optimize import least_squares

    from gtsctl.systems.plants import physical_plant

    sys_ = physical_plant(start, friction="stribeck")
    y = np.concatenate([rec.measured["theta_l"], rec.measured["theta_m"]])
    w = 1.0 / np.array([np.std(rec.measured["theta_l"]), np.std(rec.measured["theta_m"])])
    s0 = np.array([getattr(start, n) for n in free])
    count = [0]

    def fun(u):
        p = start.replace(**{n: float(v * s) for n, v, s in zip(free, u, s0)})
        count[0] += 1
        X = _ct_simulate(sys_, rec.t, rec.tau, p, x0)
        return np.concatenate([w[0] * (X[0] - rec.measured["theta_l"]), w[1] * (X[2] - rec.measured["theta_m"])])

    # difference step 1e-3: solve_ivp at rtol 1e-6 makes a 1e-6 step's difference noise
    sol = least_squares(fun, np.ones(len(free)), jac="2-point", diff_step=1e-3, bounds=(0.1, 10.0), max_nfev=60)
    return sol.x * s0, count[0], y


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=20.0)
    ap.add_argument("--short", type=float, default=1.0)
    args = ap.parse_args()
    from gtsctl.identify import excitation, fit_record, synthesize
    from gtsctl.params import TABLE1
    from gtsctl.systems.plants import physical_plant

    load0 = os.getloadavg()
    truth = TABLE1.replace(J_l=0.45, alpha_r=0.0012, alpha_l=0.0025, F_s=1.6)
    rec = synthesize(*excitation("chirp", t_final=args.t_final), truth, rng=np.random.default_rng(0))
    fit_record(synthesize(*excitation("chirp", t_final=0.2), truth), free=("alpha_r",))  # warm: compile / load cache
    t0 = time.perf_counter()
    res = fit_record(rec)
    fit_s = time.perf_counter() - t0
    sims = res.evaluations[1]
    per_sim = fit_s / sims
    sys_ = physical_plant(TABLE1, friction="stribeck")
    t0 = time.perf_counter()
    _ct_simulate(sys_, rec.t, rec.tau, TABLE1, np.zeros(4))
    ct_sim = time.perf_counter() - t0
    short = synthesize(*excitation("chirp", t_final=args.short), truth, rng=np.random.default_rng(1))
    start = truth.replace(alpha_r=TABLE1.alpha_r, alpha_l=TABLE1.alpha_l)  # the gap unknown, the rest known
    t0 = time.perf_counter()
    eng = fit_record(short, free=("alpha_r", "alpha_l"), start=start)
    eng_short = time.perf_counter() - t0
    t0 = time.perf_counter()
    ct_est, ct_count, _ = _ct_fit(short, start, ("alpha_r", "alpha_l"), np.zeros(4))
    ct_short = time.perf_counter() - t0
    load1 = os.getloadavg()
    print(f"machine: 2 cores, load average {load0[0]:.2f} at start, {load1[0]:.2f} at end\n")
    print("| what | gtsctl engine | python-control input_output_response | ratio |")
    print("|---|---|---|---|")
    print(f"| one simulation of the {args.t_final:g} s record | {1e3 * per_sim:.0f} ms (fit average) | "
          f"{ct_sim:.2f} s | {ct_sim / per_sim:.0f}x |")
    print(f"| 8-parameter fit, {args.t_final:g} s record | {fit_s:.1f} s ({sims} simulations) | "
          f"{ct_sim * sims:.0f} s projected ({sims} x one simulation) | {ct_sim * sims / fit_s:.0f}x |")
    print(f"| 2-parameter fit, {args.short:g} s record, complete | {eng_short:.2f} s ({eng.evaluations[1]} simulations)"
          f" | {ct_short:.1f} s ({ct_count} simulations) | {ct_short / eng_short:.0f}x |")
    print(f"\nestimates (alpha_r, alpha_l) [mrad], truth (1.2, 2.5): engine "
          f"({1e3 * eng.estimate[0]:.4f}, {1e3 * eng.estimate[1]:.4f}), python-control "
          f"({1e3 * ct_est[0]:.4f}, {1e3 * ct_est[1]:.4f})")
    print(f"8-parameter fit: alpha_r {1e3 * res.params.alpha_r:.4f}, alpha_l {1e3 * res.params.alpha_l:.4f} mrad; "
          f"residual RMS theta_m {res.rms['theta_m']:.2e} rad")


if __name__ == "__main__":
    main()
