"""Integrator alternatives for the fast path, timed side by side (the table of docs/fastpath.md).

Run from a checkout:  python benchmarks/candidates.py [--repeat 9] [--json]

Each candidate integrates the paper's closed loop with the compiled shared kernels and is
timed only if installed (CyRK, scikit-sundae are not dependencies of gtsctl); the rows
give the median wall time and max |theta_l - input_output_response|.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

import numpy as np

from gtsctl.errors import GtsctlNumericalError
from gtsctl.models.scenario import PAPER_REFERENCE as PAPER_R
from gtsctl.models.scenario import PAPER_T_FINAL, PAPER_X0
from gtsctl.simulation import fastpath
from gtsctl.simulation.bench import BENCH_ATOL, BENCH_POINTS, BENCH_RTOL, MIN_REPEAT, _timed
from gtsctl.simulation.fastpath import FastClosedLoop


def compare_candidates(repeat: int = MIN_REPEAT, rtol: float = BENCH_RTOL, atol: float = BENCH_ATOL,
                       n_points: int = BENCH_POINTS) -> list[dict]:
    """Time the integrator alternatives on the paper's scenario, each only if installed.

    Every candidate integrates the closed loop with the compiled shared kernels
    (:func:`compiled_rhs`) unless noted; ``max_abs_diff`` is against
    ``control.input_output_response`` at the same tolerances.  Rows: name, median_s,
    max_abs_diff [rad], nfev (where reported), note.
    """
    import control as ct
    from scipy.integrate import ode, solve_ivp

    loop = FastClosedLoop()
    t_eval = np.linspace(0.0, PAPER_T_FINAL, int(n_points))
    x0 = np.array(PAPER_X0, dtype=float)
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.hybrid.state_decided import STATE_DECIDED, LoopData

    K = compiled_rhs()
    rk = compile_model(STATE_DECIDED).run
    p = loop.params.vector()
    c = loop.config(PAPER_R)
    resp = ct.input_output_response(loop.system(), t_eval, PAPER_R, x0, solve_ivp_kwargs={"rtol": rtol, "atol": atol})
    theta_ref = np.asarray(resp.outputs[0])
    rows: list[dict] = []

    def add(name, fn, note=""):
        try:
            fn()
            times = []
            for _ in range(int(repeat)):
                t, (theta, nfev) = _timed(fn)
                times.append(t)
            rows.append({"name": name, "median_s": statistics.median(times),
                         "max_abs_diff": float(np.max(np.abs(theta - theta_ref))), "nfev": nfev, "note": note})
        except ImportError as exc:
            rows.append({"name": name, "median_s": None, "max_abs_diff": None, "nfev": None,
                         "note": f"not installed ({exc.name})"})
        except GtsctlNumericalError as exc:  # a candidate that fails is a result, not a crash
            rows.append({"name": name, "median_s": None, "max_abs_diff": None, "nfev": None,
                         "note": f"failed: {exc}"})

    def iop():
        r = ct.input_output_response(loop.system(), t_eval, PAPER_R, x0, solve_ivp_kwargs={"rtol": rtol, "atol": atol})
        return np.asarray(r.outputs[0]), None

    def plain_scipy():
        r = loop.simulate(x0, PAPER_R, t_eval=t_eval, rtol=rtol, atol=atol, backend="scipy", engine="ivp")
        return r.theta_l, r.nfev

    def fast():
        r = loop.simulate(x0, PAPER_R, t_eval=t_eval, rtol=rtol, atol=atol, engine="ivp")
        return r.theta_l, r.nfev

    def numba_rhs_solve_ivp():
        rhs = K.rhs
        sol = solve_ivp(lambda t, x: np.array(rhs(x, p, p, c)), (0.0, PAPER_T_FINAL), x0, t_eval=t_eval,
                        rtol=rtol, atol=atol)
        return sol.y[0], sol.nfev

    def numba_rhs_dopri5():
        rhs = K.rhs
        solver = ode(lambda t, x: np.array(rhs(x, p, p, c))).set_integrator("dopri5", rtol=rtol, atol=atol,
                                                                             nsteps=10**6)
        solver.set_initial_value(x0, 0.0)
        out = [x0[0]]
        for tk in t_eval[1:]:
            out.append(solver.integrate(tk)[0])
        return np.array(out), None

    def cyrk_nb():
        from CyRK import nbsolve_ivp

        sol = nbsolve_ivp(_cyrk_diffeq(), (0.0, PAPER_T_FINAL), x0, args=(p, c), rtol=rtol, atol=atol,
                          rk_method=1, t_eval=t_eval, warnings=False)
        if not sol.success:
            raise GtsctlNumericalError(f"CyRK failed: {sol.message}")
        return sol.y[0], None

    def cyrk_nb2():
        solve, addr = _cyrk2_solver()
        args = np.array(list(p) + list(c), dtype=float)
        y, ok = solve(addr, x0, t_eval, args, float(rtol), float(atol))
        if not ok:
            raise GtsctlNumericalError("CyRK nbsolve2_ivp failed")
        return y[0], None

    def states_only():  # the engine's run of the one-mode declaration (it samples the 9 outputs too)
        Y = rk(x0, t_eval, 0.0, PAPER_T_FINAL, LoopData(p, p, c), float(rtol), float(atol), np.inf,
               6 * fastpath.DEFAULT_MAX_STEPS + 2, 1000.0, 50, 1.7e308, False, np.zeros(3))[0]
        return Y[0], None

    def sundae_cvode():
        from sksundae.cvode import CVODE

        rhs = K.rhs

        def f(t, y, yp):
            yp[:] = rhs(y, p, p, c)

        solver = CVODE(f, method="Adams", rtol=rtol, atol=atol, max_num_steps=10**6)
        sol = solver.solve(t_eval, x0)
        if not sol.success:
            raise GtsctlNumericalError(f"CVODE failed: {sol.message}")
        return sol.y[:, 0], None

    add("control.input_output_response (interconnect)", iop, "baseline, scipy RK45")
    add("scipy solve_ivp RK45, plain-Python kernels", plain_scipy, "the fastpath fallback without numba")
    add("scipy solve_ivp RK45, numba RHS", numba_rhs_solve_ivp, "Python-level callback into compiled RHS")
    add("scipy ode dopri5 (Fortran), numba RHS", numba_rhs_dopri5, "Python-level callback")
    add("CyRK nbsolve_ivp RK45 (numba), numba RHS", cyrk_nb, "deprecated API; t_eval by linear interpolation")
    add("CyRK nbsolve2_ivp RK45 (C++), numba cfunc RHS", cyrk_nb2, "states only, called from numba")
    add("SUNDIALS CVODE Adams (scikit-sundae), numba RHS", sundae_cvode, "Python-level callback")
    add("gtsctl compiled engine, one-mode declaration", states_only, "the fast path's run without the front end")
    add("gtsctl fast path: FastClosedLoop.simulate", fast, "chosen; also 9 outputs per point")
    return rows


_RHS = None


def compiled_rhs():
    """``rhs`` (closed_loop_rhs) and ``pvec`` (the ParamVector of a row), compiled by the engine's
    cloning (:mod:`gtsctl.simulation.hybrid.compiled`) for the candidates that call the RHS alone."""
    global _RHS
    if _RHS is None:
        import types

        import numba

        from gtsctl.models.loop import closed_loop_rhs
        from gtsctl.simulation import compile as _compile
        from gtsctl.simulation.hybrid import compiled
        from gtsctl.simulation.hybrid.state_decided import param_row_vector

        copies = compiled._clone_graph([closed_loop_rhs, param_row_vector], {},
                                       wrap=lambda copy, fn: _compile.njit_copy(numba, copy, True),
                                       np_shim=_compile.numpy_shim(numba))
        _RHS = types.SimpleNamespace(rhs=copies[id(closed_loop_rhs)], pvec=copies[id(param_row_vector)])
    return _RHS


_CYRK_DIFFEQ = None


def _cyrk_diffeq():
    """The shared closed-loop RHS in CyRK's diffeq(t, y, p, c) -> dy form (compiled)."""
    global _CYRK_DIFFEQ
    if _CYRK_DIFFEQ is None:
        import numba

        rhs = compiled_rhs().rhs

        @numba.njit
        def diffeq(t, y, p, c):
            d = rhs(y, p, p, c)
            return np.array([d[0], d[1], d[2], d[3]])

        _CYRK_DIFFEQ = diffeq
    return _CYRK_DIFFEQ


_CYRK2 = None


def _cyrk2_solver():
    """(solve, address): CyRK's C++ solver on a numba cfunc wrapping the shared closed-loop RHS.

    The cfunc gets the parameters and the loop configuration packed in one float array
    (18 ParamVector fields, then the 10 LoopConfig fields).
    """
    global _CYRK2
    if _CYRK2 is None:
        import numba
        from CyRK import nb_diffeq_addr, nbsolve2_ivp
        from numba import carray

        K = compiled_rhs()
        rhs, pvec, Config = K.rhs, K.pvec, fastpath.LoopConfig

        def diffeq(dy, t, y, args):
            a = carray(args, 28)
            yy = carray(y, 4)
            out = carray(dy, 4)
            pp = pvec(a[:18])
            cc = Config(a[18], a[19], a[20], a[21], a[22], a[23], a[24], int(a[25]), int(a[26]), a[27])
            d = rhs((yy[0], yy[1], yy[2], yy[3]), pp, pp, cc)
            out[0] = d[0]
            out[1] = d[1]
            out[2] = d[2]
            out[3] = d[3]

        @numba.njit
        def solve(addr, y0, t_eval, args, rtol, atol):
            sol = nbsolve2_ivp(addr, (t_eval[0], t_eval[-1]), y0, method="RK45", t_eval=t_eval, args=args,
                               rtol=rtol, atol=atol)
            y = sol.y.copy()
            ok = sol.success
            sol.free()
            return y, ok

        _CYRK2 = (solve, nb_diffeq_addr(diffeq))
    return _CYRK2


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=MIN_REPEAT)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = compare_candidates(repeat=args.repeat)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print("| candidate | median [ms] | max abs diff [rad] | note |")
    print("|---|---|---|---|")
    for r in rows:
        t = "-" if r["median_s"] is None else f"{1e3 * r['median_s']:.3f}"
        d = "-" if r["max_abs_diff"] is None else f"{r['max_abs_diff']:.2g}"
        print(f"| {r['name']} | {t} | {d} | {r['note']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
