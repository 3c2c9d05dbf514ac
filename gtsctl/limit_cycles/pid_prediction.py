"""Harmonic-balance prediction of the backlash limit cycle of a :class:`~gtsctl.limit_cycles.pid_loop.PIDLoop`.

The general solver is :func:`gtsctl.limit_cycles.harmonic_balance.harmonic_balance`; this
module sets it up for the PID loop: the amplitude grid of the mesh angle q, the dual-input
dead zone with the dc balance, and the continuation to nonlinear motor friction.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.optimize

from gtsctl.limit_cycles.harmonic_balance import (HarmonicBalanceResult, PredictedCycle, harmonic_balance,
                                                  loeb_determinant)
from gtsctl.limit_cycles.pid_loop import PIDLoop
from gtsctl.validation import instance

__all__ = ["default_amplitudes", "predict_pid_loop"]


def default_amplitudes(loop) -> np.ndarray:
    """Amplitude grid for the mesh angle q of a loop: from just above the gap to 1e4 gaps [rad].

    Parameters
    ----------
    loop : PIDLoop
        Its gap ``alpha_r, alpha_l`` sets the grid.

    Returns
    -------
    ndarray, shape (1500,)
        Geometric grid [rad].

    See Also
    --------
    predict_pid_loop : its default amplitude grid.

    Examples
    --------
    >>> from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop
    >>> from gtsctl.params import TABLE1
    >>> A = default_amplitudes(PIDLoop(TABLE1, PIDGains(1.0, 0.2, 0.02)))
    >>> A.size, bool(A[0] > TABLE1.alpha_l), round(float(A[-1] / A[0]))   # from just above the gap 0.002 rad, 4 decades
    (1500, True, 10000)
    """
    p = loop.params
    gap = max(p.alpha_r, p.alpha_l, 1e-6)
    return np.geomspace(gap * (1 + 1e-6), gap * 1e4, 1500)


def predict_pid_loop(loop, amplitudes=None, omegas=None, tol: float = 1e-8) -> HarmonicBalanceResult:
    """Predicted limit cycles of the mesh angle ``q`` of a :class:`~gtsctl.limit_cycles.pid_loop.PIDLoop`.

    Viscous motor friction: plain harmonic balance of ``G`` (:func:`gtsctl.limit_cycles.pid_loop.linear_part`)
    with the dead zone (dual input, dc balance ``M_0 = 0``: no steady load).
    Nonlinear friction: each viscous cycle is continued to the friction model by
    solving ``(A, omega, c_eq)`` together (see module notes); ``extra`` holds ``c_eq``
    [N m s/rad] and the motor-speed amplitude ``A_w`` [rad/s].  The Loeb test is then
    applied with ``c_eq`` frozen (the friction's own amplitude dependence is ignored).

    Parameters
    ----------
    loop : PIDLoop
        The loop (plant parameters, gains, friction).
    amplitudes : array_like, optional
        Amplitude grid of q [rad] (default :func:`default_amplitudes`: just above the gap to
        1e4 gaps).
    omegas : array_like, optional
        Frequency grid [rad/s] (default ``logspace(-3, 3, 2000)``).
    tol : float
        Largest accepted ``|1 + G N|``.

    Returns
    -------
    HarmonicBalanceResult

    See Also
    --------
    gtsctl.limit_cycles.detection.simulate_pid_loop, gtsctl.limit_cycles.detection.compare

    Examples
    --------
    >>> from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop
    >>> from gtsctl.params import TABLE1
    >>> sym = TABLE1.replace(alpha_r=0.05, alpha_l=0.05, k_r=0.3, k_l=0.3)
    >>> cycle = predict_pid_loop(PIDLoop(sym, PIDGains(1.0, 0.2, 0.02))).cycles[0]
    >>> round(cycle.amplitude, 4), round(cycle.omega, 3), cycle.stable   # README limit-cycle table, row 1
    (0.1479, 2.917, True)
    """
    instance("loop", loop, PIDLoop)
    amps = default_amplitudes(loop) if amplitudes is None else amplitudes
    F = loop.dead_zone_df()
    Ff = loop.friction_df()
    if Ff is None:
        lp = loop.linear_part()
        return harmonic_balance(lp, F, amps, omegas, mean_target=0.0, integrator=True, tol=tol)

    # affine family G(s; c): A_gap depends affinely on the viscous motor friction c
    lp0, lp1 = loop.linear_part(c_m=0.0), loop.linear_part(c_m=1.0)
    A0, dA = np.asarray(lp0.G_ss.A), np.asarray(lp1.G_ss.A) - np.asarray(lp0.G_ss.A)
    Bm, Cq, Cw = np.asarray(lp0.G_ss.B), np.asarray(lp0.G_ss.C), np.asarray(lp0.T_w.C)
    eye = np.eye(A0.shape[0])

    def G_c(s, c):
        x = np.linalg.solve(s * eye - (A0 + c * dA), Bm)
        return complex((Cq @ x)[0, 0]), complex((-Cw @ x)[0, 0])

    def G_scan(c):
        """G(s; c) of q on an array of s in one batched solve (the seed's 2000-point Nyquist scan:
        per point it was half of a stick-slip prediction); per point where some s is a pole."""
        M = A0 + c * dA

        def G(s):
            s_arr = np.asarray(s, dtype=complex)
            try:
                x = np.linalg.solve(s_arr.reshape(-1, 1, 1) * eye - M, np.broadcast_to(Bm, (s_arr.size,) + Bm.shape))
                g = (Cq @ x)[:, 0, 0]
            except np.linalg.LinAlgError:
                g = np.array([G_c(si, c)[0] for si in s_arr.ravel()])
            return complex(g[0]) if s_arr.ndim == 0 else g.reshape(s_arr.shape)

        G.takes_arrays = True  # read by harmonic_balance for its grid
        return G

    def N_A(A):
        return F.dual_input(A, F.bias_for_mean(A, 0.0))[0]

    # March each viscous cycle branch along c (warm-started roots in (ln A, ln omega)) and
    # look for a sign change of h(c) = c - N_f(A_w(c)); then solve (A, omega, c) together.
    c_ref = float(Ff.describing_function(1e3 * loop.params.v_sw))  # ~ the friction slope at high speed
    c_grid = np.geomspace(0.5 * max(c_ref, 1e-3), 1e4, 60)
    seed_res = harmonic_balance(G_scan(c_grid[0]), F, amps, omegas, integrator=True, tol=tol)
    cycles, rejected = [], list(seed_res.rejected)

    def hb2(y, c):
        A, om = math.exp(y[0]), math.exp(y[1])
        v = 1.0 + G_c(1j * om, c)[0] * N_A(A)
        return [v.real, v.imag]

    def h(A, om, c):
        return c - float(Ff.describing_function(abs(G_c(1j * om, c)[1]) * N_A(A) * A))

    def eqs(y):
        A, om, c = math.exp(y[0]), math.exp(y[1]), y[2]
        return hb2(y[:2], c) + [h(A, om, c)]

    for cyc in seed_res.cycles:
        y = np.array([math.log(cyc.amplitude), math.log(cyc.omega)])
        prev = None
        for c in c_grid:
            sol = scipy.optimize.root(hb2, y, args=(c,), method="hybr", options={"xtol": 1e-12})
            if not sol.success or math.hypot(*hb2(sol.x, c)) > 1e-6:
                rejected.append((math.exp(y[0]), math.exp(y[1]), math.nan, f"cycle branch lost at c_eq = {c:.4g}"))
                break
            y = sol.x
            hv = h(math.exp(y[0]), math.exp(y[1]), c)
            if prev is not None and np.sign(hv) != np.sign(prev[1]):
                lam = prev[1] / (prev[1] - hv)
                y0 = prev[0] + lam * (np.append(y, c) - prev[0])
                try:
                    sol3 = scipy.optimize.root(eqs, y0, method="hybr", options={"xtol": 1e-13})
                except (ValueError, OverflowError) as exc:
                    rejected.append((math.exp(y0[0]), math.exp(y0[1]), math.nan, f"friction balance failed: {exc}"))
                    prev = (np.append(y, c), hv)
                    continue
                A, om, cc = math.exp(sol3.x[0]), math.exp(sol3.x[1]), float(sol3.x[2])
                r = eqs(sol3.x)
                res = math.hypot(r[0], r[1])
                if not (sol3.success and res <= tol and abs(r[2]) <= tol * max(1.0, abs(cc))):
                    rejected.append((A, om, res, "friction balance did not converge"))
                elif A >= amps[0]:
                    P = lambda a, w, cc=cc: 1.0 + G_c(1j * w, cc)[0] * N_A(a)  # noqa: E731
                    det = loeb_determinant(P, A, om)
                    B = F.bias_for_mean(A, 0.0)
                    A_w = abs(G_c(1j * om, cc)[1]) * N_A(A) * A
                    cycles.append(PredictedCycle(amplitude=A, omega=om, bias=B, stable=det > 0, residual=res,
                                                 dc_residual=abs(F.mean_output(A, B)), loeb=det,
                                                 N=complex(N_A(A)), extra={"c_eq": cc, "omega_m_amplitude": A_w}))
            prev = (np.append(y, c), hv)
    c_final = cycles[0].extra["c_eq"] if cycles else c_grid[0]
    return HarmonicBalanceResult(cycles=cycles, rejected=rejected, G=lambda s: G_c(s, c_final)[0],
                                 N=seed_res.N, amplitudes=seed_res.amplitudes, omegas=seed_res.omegas)
