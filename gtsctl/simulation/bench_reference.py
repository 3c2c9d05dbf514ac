"""The yardstick of ``gtsctl bench``: the smooth-plant FL closed loop written out by hand.

The benchmark reports fast / reference: what running the shared kernels of
:mod:`gtsctl.models` costs against hand code, with the integrator held fixed.  This is the
one place where the model equations are typed a second time, on purpose (the
``tests/test_layout.py`` one-definition check names it as its only exception).
"""

from __future__ import annotations

import hashlib
import marshal
import math
import types

import numpy as np

from gtsctl.simulation import rk45

__all__ = ["reference_kernels"]


# --------------------------------------------------------------------------------------
# INDEPENDENT REFERENCE: the smooth-plant closed loop written out by hand.
# Deliberately NOT using gtsctl.models.dynamics / gtsctl.models.fl_law: this is the check on them.
# Derivation (smooth model, eqs. 12-27 as corrected in docs/errata.md):
#   q = x3 - k_g x1, q' = x4 - k_g x2, u1 = rho k_r (q - alpha_r), u2 = -rho k_l (q + alpha_l)
#   Ts = (softplus(u1) - softplus(u2))/rho, Ts' = k_r s(u1) + k_l s(u2),
#   Ts'' = rho (k_r^2 s(u1)(1 - s(u1)) - k_l^2 s(u2)(1 - s(u2))), s = logistic
#   B = J_m + J_l/k_g^2 (Ts != 0), F = a_i sign(x4) + b_i x4 (i = 1 iff |x4| <= v_sw)
#   theta_l'' = (-c_l x2 + k_g Ts)/J_l, theta_l''' = -(c_l/J_l) theta_l'' + (k_g/J_l) Ts' q'
#   theta_l'''' = -(c_l/J_l) theta_l''' + (k_g/J_l)(Ts'' q'^2 + Ts' (x4' - k_g theta_l''))
#   with x4' = (tau - F)/B: theta_l'''' = Lf4 + Lg tau, Lg = k_g Ts'/(J_l B)
#   tau = (v - Lf4)/Lg, v = -k.(theta_l, theta_l', theta_l'', theta_l''') + M r.
# --------------------------------------------------------------------------------------
def _ref_softplus(u):
    return max(u, 0.0) + math.log1p(math.exp(-abs(u)))


def _ref_logistic(u):
    if u >= 0.0:
        return 1.0 / (1.0 + math.exp(-u))
    e = math.exp(u)
    return e / (1.0 + e)


def _reference_loop(x, p, c):
    """Hand-written smooth-plant FL closed loop (no torque limit).

    Returns (dx1, dx2, dx3, dx4, tau, theta_l'', theta_l''').
    """
    x1, x2, x3, x4 = x[0], x[1], x[2], x[3]
    kg, Jl, Jm, cl, rho = p.k_g, p.J_l, p.J_m, p.c_l, p.rho
    q = x3 - kg * x1
    qd = x4 - kg * x2
    u1 = rho * p.k_r * (q - p.alpha_r)
    u2 = -rho * p.k_l * (q + p.alpha_l)
    Ts = (_ref_softplus(u1) - _ref_softplus(u2)) / rho
    s1 = _ref_logistic(u1)
    s2 = _ref_logistic(u2)
    Ts1 = p.k_r * s1 + p.k_l * s2
    Ts2 = rho * (p.k_r * p.k_r * s1 * (1.0 - s1) - p.k_l * p.k_l * s2 * (1.0 - s2))
    B = Jm + Jl / (kg * kg) if Ts != 0.0 else Jm
    sgn = 1.0 if x4 > 0.0 else (-1.0 if x4 < 0.0 else 0.0)
    if abs(x4) <= (p.a1 - p.a2) / (p.b2 - p.b1):
        F = p.a1 * sgn + p.b1 * x4
    else:
        F = p.a2 * sgn + p.b2 * x4
    th2 = (-cl * x2 + kg * Ts) / Jl
    th3 = -(cl / Jl) * th2 + (kg / Jl) * Ts1 * qd
    Lf4 = -(cl / Jl) * th3 + (kg / Jl) * (Ts2 * qd * qd + Ts1 * (-F / B - kg * th2))
    Lg = kg * Ts1 / (Jl * B)
    v = -(c.k1 * x1 + c.k2 * x2 + c.k3 * th2 + c.k4 * th3) + c.M * c.r
    tau = (v - Lf4) / Lg
    return x2, th2, x4, (tau - F) / B, tau, th2, th3


def _reference_eval(y, p, pd, c, out):
    """The integrator's RHS hook: out[:] = x' of the reference; False if not finite."""
    d0, d1, d2, d3, _, _, _ = _reference_loop(y, p, c)
    out[0] = d0
    out[1] = d1
    out[2] = d2
    out[3] = d3
    return math.isfinite(d0) and math.isfinite(d1) and math.isfinite(d2) and math.isfinite(d3)


def _reference_outputs(Y, p, c):
    """(tau, z1, z2, z3, z4) of the reference at every column of Y (4, n), as an array (5, n)."""
    out = np.empty((5, Y.shape[1]))
    for k in range(Y.shape[1]):
        d = _reference_loop((Y[0, k], Y[1, k], Y[2, k], Y[3, k]), p, c)
        out[0, k] = d[4]
        out[1, k] = Y[0, k]
        out[2, k] = Y[1, k]
        out[3, k] = d[5]
        out[4, k] = d[6]
    return out


def _reference_simulate(x0, t_eval, p, c, rtol, atol, max_steps):
    """Reference run: (states (4, n), outputs (5, n), status)."""
    Y, status, nfev, n_acc, n_rej, t_stop = _rk45(x0, t_eval, p, p, c, rtol, atol, max_steps)
    return Y, _reference_outputs(Y, p, c), status


_REFERENCE: types.SimpleNamespace | None = None
_rk45 = None  # in the compiled copies: the reference integrator (see reference_kernels)


def reference_kernels() -> types.SimpleNamespace:
    """The compiled independent reference: ``loop`` (x -> x', tau, z3, z4), ``integrate``
    and ``simulate(x0, t_eval, p, c, rtol, atol, max_steps) -> (Y, outputs, status)``.

    The integration loop is a copy of ``gtsctl.simulation.rk45._rk45`` (same RK45 code) whose
    right-hand-side hook is :func:`_reference_eval`; so fast/reference measures what the
    shared kernels cost against hand code, with the integrator held fixed.  Compiled once
    per process (numba, cached on disk under names hashed from the code).

    Returns
    -------
    types.SimpleNamespace
        ``loop(x, p, c)``: ``(dx1, dx2, dx3, dx4, tau, d2theta_l, d3theta_l)`` of the
        hand-written smooth-plant loop [rad/s, rad/s^2, rad/s, rad/s^2, N m, rad/s^2, rad/s^3];
        ``integrate``: the RK45 loop on it; ``simulate``: states (4, n), outputs
        (tau, z1..z4) (5, n) and the integrator status (0 ok).

    See Also
    --------
    gtsctl.models.loop.closed_loop_rhs : the shared kernel it checks.
    gtsctl.simulation.bench.run_bench : times the fast path against it.

    Examples
    --------
    At the paper's initial state the hand-written loop and the model kernels give the same
    derivative, computed independently (this file retypes the equations; the kernels are
    :mod:`gtsctl.models`): agreement to rounding.

    >>> import numpy as np
    >>> from gtsctl.models.loop import closed_loop_rhs
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> c, p = FastClosedLoop("smooth").config(2.0), TABLE1.vector()    # poles -3, r = 2 rad
    >>> x = np.array([2.0, 0.5, 10.0, 1.0])                              # the paper's x0
    >>> hand = np.array(reference_kernels().loop(x, p, c)[:4])
    >>> model = np.array(closed_loop_rhs(x, p, p, c))
    >>> bool(np.allclose(hand, model, rtol=1e-12, atol=0.0)), hand[[0, 2]].tolist()   # x1' = x2, x3' = x4
    (True, [0.5, 1.0])
    """
    global _REFERENCE
    if _REFERENCE is None:
        import numba

        h = hashlib.sha256()  # names the cache entries by the code they run (either file)
        for fn in (rk45._rk45, rk45._rms, _reference_eval, _reference_loop, _reference_outputs,
                   _reference_simulate, _ref_softplus, _ref_logistic):
            h.update(marshal.dumps(fn.__code__))
        tag = h.hexdigest()[:12]
        g = dict(globals())
        gi = dict(vars(rk45))

        def jit(fn, glb, inline="never"):
            copy = types.FunctionType(fn.__code__, glb, fn.__name__)
            copy.__qualname__ = f"{fn.__name__}_{tag}"
            return numba.njit(cache=True, inline=inline, error_model="numpy")(copy)

        g["_ref_softplus"] = jit(_ref_softplus, g, "always")
        g["_ref_logistic"] = jit(_ref_logistic, g, "always")
        g["_reference_loop"] = jit(_reference_loop, g, "always")
        gi["_eval_rhs"] = jit(_reference_eval, g)
        gi["_rms"] = jit(rk45._rms, gi)
        g["_rk45"] = jit(rk45._rk45, gi)
        g["_reference_outputs"] = jit(_reference_outputs, g)
        _REFERENCE = types.SimpleNamespace(loop=g["_reference_loop"], integrate=g["_rk45"],
                                           simulate=jit(_reference_simulate, g))
    return _REFERENCE
