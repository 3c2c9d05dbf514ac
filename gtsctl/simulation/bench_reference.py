"""The yardstick of ``gtsctl bench``: the smooth-plant FL closed loop written out by hand.

The benchmark reports fast / reference: what running the shared kernels of
:mod:`gtsctl.models` costs against hand code, with the integrator held fixed: the hand-written
loop is a one-mode declaration without guards, as the state-decided fast path is
(:mod:`gtsctl.simulation.hybrid.state_decided`), run on the same compiled engine.  This is the
one place where the model equations are typed a second time, on purpose (the
``tests/test_layout.py`` one-definition check names it as its only exception).
"""

from __future__ import annotations

import math
import types

import numpy as np

from gtsctl.simulation.hybrid.model import HybridModel
from gtsctl.simulation.hybrid.state_decided import (loop_cfield, loop_code, loop_direction, loop_guard, loop_initial,
                                                    loop_transition)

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


def _reference_field(t, x, mode, d):
    """The declaration's field: x' of the hand-written loop; ``d = (p, c)``."""
    d0, d1, d2, d3, _, _, _ = _reference_loop((x[0], x[1], x[2], x[3]), d[0], d[1])
    return d0, d1, d2, d3


def _reference_outputs(t, x, mode, d):
    """The declaration's output row: (tau, z1, z2, z3, z4) of the hand-written loop."""
    v = _reference_loop((x[0], x[1], x[2], x[3]), d[0], d[1])
    return v[4], x[0], x[1], v[5], v[6]


REFERENCE = HybridModel(
    name="hand-written smooth loop", initial=loop_initial, field=_reference_field, cfield=loop_cfield,
    direction=loop_direction, guard=loop_guard, transition=loop_transition, code=loop_code,
    outputs=_reference_outputs, guard_names=(), output_names=("tau", "z1", "z2", "z3", "z4"),
    mode_name=lambda mode: "smooth")
"""The hand-written loop as a one-mode declaration without guards (``d = (p, c)``)."""

_REFERENCE: types.SimpleNamespace | None = None


def reference_kernels() -> types.SimpleNamespace:
    """The compiled independent reference: ``loop`` (x -> x', tau, z3, z4), ``integrate``
    and ``simulate(x0, t_eval, p, c, rtol, atol, max_steps) -> (Y, outputs, status)``.

    The hand-written loop is the declaration :data:`REFERENCE`, run by the engine compiled for
    it (:func:`~gtsctl.simulation.hybrid.compiled.compile_model`): the integrator of the fast
    path (one segment of the engine's RK45, no guard), so fast/reference measures what the
    shared kernels cost against hand code, with the integrator held fixed.  Compiled once
    per process (numba, cached on disk under names hashed from the code).

    Returns
    -------
    types.SimpleNamespace
        ``loop(x, p, c)``: ``(dx1, dx2, dx3, dx4, tau, d2theta_l, d3theta_l)`` of the
        hand-written smooth-plant loop [rad/s, rad/s^2, rad/s, rad/s^2, N m, rad/s^2, rad/s^3]
        (plain Python); ``integrate``: the compiled engine on it (``engine_run``'s arguments);
        ``simulate``: states (4, n), outputs (tau, z1..z4) (5, n) and the run's status (0 ok).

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
        from gtsctl.simulation.hybrid.compiled import compile_model

        run = compile_model(REFERENCE).run
        ctl = np.zeros(3)

        def simulate(x0, t_eval, p, c, rtol, atol, max_steps):
            Y, OUT, *_, INFO, _k = run(np.ascontiguousarray(x0, dtype=float), np.ascontiguousarray(t_eval, dtype=float),
                                       float(t_eval[0]), float(t_eval[-1]), (p, c), float(rtol), float(atol), math.inf,
                                       6 * int(max_steps) + 2, 1000.0, 50, 1.7976931348623157e308, False, ctl)
            return Y, OUT, int(INFO[0])

        _REFERENCE = types.SimpleNamespace(loop=_reference_loop, integrate=run, simulate=simulate)
    return _REFERENCE
