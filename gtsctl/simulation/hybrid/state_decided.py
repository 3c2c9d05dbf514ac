"""The state-decided closed loop (``engine='ivp'``) as a declaration: one mode, no guards.

``engine='ivp'`` integrates the right-hand side of :mod:`gtsctl.models.loop` (plant + FL law
+ outer loop, eqs. 21-31), which decides its switches from the state at each evaluation, as
``control.input_output_response`` does.  Declared here as a :class:`HybridModel` with one
mode and no guards, it runs on the same engine as the event-exact declarations
(:mod:`gtsctl.simulation.hybrid.engine`, compiled by
:func:`~gtsctl.simulation.hybrid.compiled.compile_model`, or on scipy by
:func:`~gtsctl.simulation.hybrid.scipy_backend.run_scipy`): with no guard there is no event,
so a run is one segment of the engine's RK45, the integrator that the compiled fast path had
as a separate loop before (issue 18, item 4).

The data ``d`` of the kernels is a :class:`LoopData`: the plant's and the design model's
:class:`~gtsctl.params.ParamVector` and a :class:`LoopConfig` (reference, gains, torque limit,
plant and friction codes, Karnopp band).  The outputs are the rows of
:func:`gtsctl.models.loop.closed_loop_outputs` (:data:`gtsctl.models.registry.OUTPUT_NAMES`).
"""

from __future__ import annotations

import math

import numpy as np

from gtsctl.models.contracts import LoopConfig, LoopData
from gtsctl.models.loop import closed_loop_outputs, closed_loop_rhs
from gtsctl.models.registry import OUTPUT_NAMES
from gtsctl.params import FIELDS, ParamVector
from gtsctl.simulation.hybrid.engine import engine_run
from gtsctl.simulation.hybrid.model import HybridModel

__all__ = ["LoopConfig", "LoopData", "STATE_DECIDED", "loop_data"]


def loop_data(loop, r: float, p=None, pd=None) -> LoopData:
    """The :class:`LoopData` of ``loop`` (a FastClosedLoop) at reference ``r`` [rad].

    Parameters
    ----------
    loop : FastClosedLoop
        Plant kind, outer-loop design, torque limit, friction.
    r : float
        Step reference [rad].
    p, pd : ParamVector, optional
        Plant and design parameters (default: the loop's).

    Returns
    -------
    LoopData

    See Also
    --------
    STATE_DECIDED : the declaration that reads it.

    Examples
    --------
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> loop_data(FastClosedLoop("hybrid4"), 2.0).c.plant     # PLANT_CODES['hybrid4']
    1
    """
    return LoopData(loop.params.vector() if p is None else p, loop.design_params.vector() if pd is None else pd,
                    loop.config(r))


# ---- the declaration's kernels (numpy and math only; compiled with the engine)
def loop_initial(x, d):
    """(status 0, mode 0, x1..x4): the one mode fits every state."""
    return 0, 0, x[0], x[1], x[2], x[3]


def loop_field(t, x, mode, d):
    """x' of the closed loop (:func:`gtsctl.models.loop.closed_loop_rhs`), autonomous."""
    return closed_loop_rhs((x[0], x[1], x[2], x[3]), d.p, d.pd, d.c)


def loop_cfield(t, x, mode, d, out):
    """No controller states (the state has the plant's 4 only)."""
    return None


def loop_direction(i, mode, d):
    """No guard is ever active."""
    return 0


def loop_guard(i, t, x, mode, d):
    """No guard (never read: no direction is active)."""
    return 0.0


def loop_transition(i, t, x, mode, d):
    """No transition (never applied: no guard fires)."""
    return mode, x[0], x[1], x[2], x[3]


def loop_code(mode, d):
    """The one public code (the state-decided mode is the output row ``mode``)."""
    return 0


def loop_outputs(t, x, mode, d):
    """The rows of :data:`gtsctl.models.registry.OUTPUT_NAMES` (:func:`~gtsctl.models.loop.closed_loop_outputs`)."""
    return closed_loop_outputs((x[0], x[1], x[2], x[3]), d.p, d.pd, d.c)


def param_row_vector(row):
    """The ParamVector of a parameter row (FIELDS order) -- numba cannot star-unpack arrays."""
    return ParamVector(row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8],
                       row[9], row[10], row[11], row[12], row[13], row[14], row[15], row[16], row[17])


def _loop_many(X0, t_eval, PM, PD, R, c, rtol, atol, max_nfev, state_limit, ctl):
    """Serial batch: run k from X0[k] with plant parameters PM[k], design parameters PD[k] (rows in
    FIELDS order) and reference R[k].  Returns (Ys, OUTs, INFOs), INFOs the engine's 12 INFO slots."""
    N = X0.shape[0]
    nt = t_eval.shape[0]
    Ys = np.empty((N, X0.shape[1], nt))
    OUTs = np.empty((N, 9, nt))
    INFOs = np.zeros((N, 12))
    for k in range(N):
        ck = LoopConfig(R[k], c.k1, c.k2, c.k3, c.k4, c.M, c.tau_max, c.plant, c.friction, c.v_stick)
        d = LoopData(param_row_vector(PM[k]), param_row_vector(PD[k]), ck)
        Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS = engine_run(X0[k], t_eval, t_eval[0], t_eval[nt - 1], d, rtol,
                                                               atol, math.inf, max_nfev, 1000.0, 50, state_limit,
                                                               False, ctl)
        for i in range(Y.shape[0]):  # loops, not slice assignments: no formatted shape error to compile
            for j in range(nt):
                Ys[k, i, j] = Y[i, j]
        for i in range(OUT.shape[0]):
            for j in range(nt):
                OUTs[k, i, j] = OUT[i, j]
        for i in range(12):
            INFOs[k, i] = INFO[i]
    return Ys, OUTs, INFOs


STATE_DECIDED = HybridModel(
    name="state-decided closed loop", initial=loop_initial, field=loop_field, cfield=loop_cfield,
    direction=loop_direction, guard=loop_guard, transition=loop_transition, code=loop_code, outputs=loop_outputs,
    guard_names=(), output_names=OUTPUT_NAMES, mode_name=lambda mode: "state-decided", many=_loop_many)
"""The declaration of ``engine='ivp'``: one mode, no guards, the field and outputs of
:mod:`gtsctl.models.loop` (``d`` a :class:`LoopData`)."""

assert len(FIELDS) == 18, "update param_row_vector when ParamVector changes"
