"""Make ``pid_cycles.json``: the PID loop's viscous limit cycles by a converged scipy DOP853 event run.

Reference for ``tests/test_engine_controllers.py::test_pid_viscous_cycles``.  How it is made:
``simulate_pid_loop(..., backend='scipy', method='DOP853')`` -- the physical plant's declaration
integrated by scipy's ``solve_ivp`` DOP853 (not the compiled RK45 under test), with scipy's own
event location of the dead-zone corners (viscous friction: no sticking) -- over 100 s, the
cycle measured by ``detect_cycle`` on the default 40 000-sample grid.  Run at rtol 1e-10 /
atol 1e-12 and at rtol 1e-12 / atol 1e-14; the script refuses to write unless the two agree to
1e-9 relative (measured: 1e-13 on A and omega, 1e-12 of A on the mean), and stores the
rtol 1e-12 values.  About 35 s on the 2-core machine.

Run: ``PYTHONPATH=. python tests/references/pid_cycles.py`` (rewrites the json next to it).
"""

import json
import pathlib


def make():
    from gtsctl.limit_cycles.detection import simulate_pid_loop
    from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop
    from gtsctl.params import TABLE1

    gains = PIDGains(1.0, 0.2, 0.02)
    cases = {"symmetric": TABLE1.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05), "table1": TABLE1}
    out = {}
    for name, params in cases.items():
        runs = []
        for rtol, atol in [(1e-10, 1e-12), (1e-12, 1e-14)]:
            sim = simulate_pid_loop(PIDLoop(params, gains, r=1.0), t_final=100.0, backend="scipy",
                                    method="DOP853", rtol=rtol, atol=atol)
            assert sim.detection.status == "cycle", sim.detection
            runs.append(sim.cycle)
        lo, hi = runs
        A = hi.amplitude
        assert abs(lo.amplitude - A) <= 1e-9 * A and abs(lo.omega - hi.omega) <= 1e-9 * hi.omega
        assert abs(lo.mean - hi.mean) <= 1e-9 * A, "not converged"
        out[name] = {"amplitude": A, "omega": hi.omega, "mean": hi.mean,
                     "rtol_1e-10_minus_1e-12": [lo.amplitude - A, lo.omega - hi.omega, lo.mean - hi.mean]}
    return out


if __name__ == "__main__":
    data = {"made_by": "tests/references/pid_cycles.py: simulate_pid_loop(backend='scipy', method='DOP853', "
                       "rtol=1e-12, atol=1e-14), t_final 100 s; converged: rtol 1e-10 agrees to 1e-9 relative",
            "cases": make()}
    path = pathlib.Path(__file__).with_name("pid_cycles.json")
    path.write_text(json.dumps(data, indent=1) + "\n")
    print(path.read_text())
