"""The FL closed loop as kernels: plant + feedback-linearizing law + outer loop (eqs. 21-31).

    z = T(x)                    (eq. 21, :func:`gtsctl.models.fl_law.fl_transform`)
    v = M r - k z               (eq. 29, :func:`gtsctl.models.fl_law.outer_loop_input`)
    tau = fl_torque(x, v)       (eq. 23 corrected, with the optional limit |tau| <= tau_max)
    x' = plant_rhs(x, tau)      (:mod:`gtsctl.models.dynamics`: smooth, hybrid4 or physical)

``c`` is a :class:`gtsctl.models.contracts.LoopConfig` (r, k1..k4, M, tau_max,
plant and friction codes of :mod:`gtsctl.models.registry`, v_stick); ``p`` the plant's and ``pd``
the design model's :class:`~gtsctl.params.ParamVector`.  Scalar kernels, numpy only: the
state-decided declaration (:mod:`gtsctl.simulation.hybrid.state_decided`) is their field and
outputs, compiled with the engine by :mod:`gtsctl.simulation.hybrid.compiled`.
"""

from __future__ import annotations

import numpy as np

from gtsctl.models.dynamics import hybrid4_out, hybrid4_rhs, physical_out, physical_rhs, smooth_out, smooth_rhs
from gtsctl.models.fl_law import fl_torque, fl_transform, outer_loop_input
from gtsctl.models.registry import OUTPUT_NAMES, PLANT_HYBRID4, PLANT_SMOOTH

__all__ = ["fl_feedback_torque", "closed_loop_rhs", "closed_loop_outputs", "OUTPUT_NAMES",
           "linear_controller_buffer", "linear_controller_output", "linear_controller_field"]



def fl_feedback_torque(x, pd, c):
    """(tau, status): outer loop v = -k z + M r (eq. 29) fed to the FL law (eq. 23 corr.).

    ``pd`` are the parameters of the smooth model the law is designed on.  The kernel of
    the *FL feedback* (law + outer loop; ``docs/vocabulary.md``), the compiled twin of
    :class:`gtsctl.simulation.events.FLFeedback`.

    Parameters
    ----------
    x : sequence of 4 floats
        State [rad, rad/s, rad, rad/s].
    pd : ParamVector
        The design model's parameters.
    c : LoopConfig
        Gains, reference, torque limit.

    Returns
    -------
    tau : float
        [N m].
    status : int
        FL_OK, FL_SATURATED or FL_SINGULAR.

    See Also
    --------
    gtsctl.models.fl_law.fl_torque

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> c = FastClosedLoop("smooth").config(2.0)                # poles -3, r = 2 rad
    >>> p = TABLE1.vector()
    >>> fl_feedback_torque((2.0, 0.0, 10.0, 0.0), p, c)[1]      # FL_OK at rest on r
    0
    """
    z1, z2, z3, z4 = fl_transform(x, pd)
    return fl_torque(x, outer_loop_input(z1, z2, z3, z4, c.k1, c.k2, c.k3, c.k4, c.M, c.r), pd, c.tau_max)


def closed_loop_rhs(x, p, pd, c):
    """x' of the closed loop: the plant (parameters ``p``) selected by ``c.plant``, driven
    by the FL torque designed on ``pd``.

    Parameters
    ----------
    x : sequence of 4 floats
        State [rad, rad/s, rad, rad/s].
    p : ParamVector
        The plant's parameters.
    pd : ParamVector
        The design model's parameters.
    c : LoopConfig
        Gains, reference, torque limit, plant and friction codes.

    Returns
    -------
    tuple of 4 floats
        x' [rad/s, rad/s^2, rad/s, rad/s^2].

    See Also
    --------
    fl_feedback_torque, gtsctl.simulation.fastpath.FastClosedLoop

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> c = FastClosedLoop("smooth").config(2.0)                # poles -3, r = 2 rad
    >>> p = TABLE1.vector()
    >>> closed_loop_rhs((2.0, 0.5, 10.0, 1.0), p, p, c)[0]      # theta_l' = omega_l
    0.5
    """
    tau, status = fl_feedback_torque(x, pd, c)
    if c.plant == PLANT_SMOOTH:
        return smooth_rhs(x, tau, p)
    if c.plant == PLANT_HYBRID4:
        return hybrid4_rhs(x, tau, p)
    return physical_rhs(x, tau, p, c.friction, c.v_stick)


def closed_loop_outputs(x, p, pd, c):
    """(tau, fl_status, q, T_mesh, mode, z1, z2, z3, z4) of the closed loop at state x.

    Parameters
    ----------
    x : sequence of 4 floats
        State [rad, rad/s, rad, rad/s].
    p : ParamVector
        The plant's parameters.
    pd : ParamVector
        The design model's parameters.
    c : LoopConfig
        Gains, reference, torque limit, plant and friction codes.

    Returns
    -------
    tuple of 9 floats
        In :data:`OUTPUT_NAMES` order.

    See Also
    --------
    closed_loop_rhs

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> c = FastClosedLoop("smooth").config(2.0)                # poles -3, r = 2 rad
    >>> p = TABLE1.vector()
    >>> dict(zip(OUTPUT_NAMES, closed_loop_outputs((2.0, 0.5, 10.0, 1.0), p, p, c)))["z2"]
    0.5
    """
    z1, z2, z3, z4 = fl_transform(x, pd)
    tau, status = fl_torque(x, outer_loop_input(z1, z2, z3, z4, c.k1, c.k2, c.k3, c.k4, c.M, c.r), pd, c.tau_max)
    if c.plant == PLANT_SMOOTH:
        q, T, mode = smooth_out(x, tau, p)
    elif c.plant == PLANT_HYBRID4:
        q, T, mode = hybrid4_out(x, tau, p)
    else:
        q, T, mode = physical_out(x, tau, p, c.friction, c.v_stick)
    return tau, float(status), q, T, float(mode), z1, z2, z3, z4



def linear_controller_buffer(A, B, C, D):
    """The flat float64 buffer of a linear controller (A, B, C, D) that the kernels read.

    A (n_c, n_c), B (n_c, 5), C (1, n_c), D (1, 5), row-major one after the other: one array
    instead of four (the compiled engine passes one array pointer, not four, at every call).

    Parameters
    ----------
    A, B, C, D : array_like
        The matrices, shapes (n_c, n_c), (n_c, 5), (1, n_c), (1, 5).

    Returns
    -------
    ndarray, shape (n_c^2 + 6 n_c + 5,)

    See Also
    --------
    linear_controller_output, linear_controller_field

    Examples
    --------
    >>> linear_controller_buffer([[0.0]], [[1.0, -1.0, 0, 0, 0]], [[0.2]], [[1.0, -1.0, 0, 0, 0]]).tolist()
    [0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.2, 1.0, -1.0, 0.0, 0.0, 0.0]
    """
    return np.concatenate([np.asarray(m, dtype=float).ravel() for m in (A, B, C, D)])


def linear_controller_output(xc, u0, u1, u2, u3, u4, L, o):
    """y = C xc + D u of a linear controller ``L = (A, B, C, D)`` with 5 inputs u0..u4.

    Inputs: the reference r [rad] and four signals (the plant state x1..x4, or the FL
    coordinates z1..z4 of eq. 21); the output is a torque [N m] or the outer-loop input v
    [rad/s^4] (eq. 29), as the loop says (``hybrid_gts.CTRL_LINEAR`` / ``CTRL_FL_LINEAR``).

    Parameters
    ----------
    xc : ndarray
        Controller state, shape (n_c,) (n_c = 0: a static gain).
    u0 : float
        The reference r [rad].
    u1, u2, u3, u4 : float
        theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s]; or z1..z4
        [rad, rad/s, rad/s^2, rad/s^3].
    L : ndarray
        Flat float64 buffer holding, from index ``o``, A (n_c, n_c), B (n_c, 5), C (1, n_c) and
        D (1, 5) row-major (:func:`linear_controller_buffer`; e.g. a ``control.StateSpace``
        realization of a PID).
    o : int
        Where the controller starts in ``L``.

    Returns
    -------
    float
        y [N m] or [rad/s^4].

    See Also
    --------
    linear_controller_field, gtsctl.models.hybrid_gts.gts_controller_torque

    Examples
    --------
    A PI controller tau = (r - theta_l) + 0.2 xc with xc' = r - theta_l, at r = 2 rad,
    theta_l = 1.5 rad, xc = 0.5 rad s:

    >>> import numpy as np
    >>> L = linear_controller_buffer([[0.0]], [[1.0, -1.0, 0, 0, 0]], [[0.2]], [[1.0, -1.0, 0, 0, 0]])
    >>> round(float(linear_controller_output(np.array([0.5]), 2.0, 1.5, 0.0, 7.5, 0.0, L, 0)), 12)   # 0.5 + 0.2 * 0.5
    0.6
    """
    n = xc.shape[0]
    c = o + n * n + 5 * n
    dd = c + n
    y = L[dd] * u0 + L[dd + 1] * u1 + L[dd + 2] * u2 + L[dd + 3] * u3 + L[dd + 4] * u4
    for j in range(n):
        y += L[c + j] * xc[j]
    return y


def linear_controller_field(xc, u0, u1, u2, u3, u4, L, o, out):
    """out[:] = A xc + B u, the controller states' derivatives (see :func:`linear_controller_output`).

    Parameters
    ----------
    xc : ndarray
        Controller state, shape (n_c,).
    u0 : float
        The reference r [rad].
    u1, u2, u3, u4 : float
        theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s]; or z1..z4
        [rad, rad/s, rad/s^2, rad/s^3].
    L : ndarray
        Flat buffer of (A, B, C, D) from index ``o`` (:func:`linear_controller_buffer`).
    o : int
        Where the controller starts in ``L``.
    out : ndarray
        Shape (n_c,), overwritten with xc' [controller-state units per s].

    Returns
    -------
    None
        The derivatives are written into ``out`` (no allocation inside the compiled engine).

    See Also
    --------
    linear_controller_output, gtsctl.models.hybrid_gts.gts_controller_field

    Examples
    --------
    The PI controller of :func:`linear_controller_output`: xc' = r - theta_l = 2 - 1.5.

    >>> import numpy as np
    >>> L = linear_controller_buffer([[0.0]], [[1.0, -1.0, 0, 0, 0]], [[0.2]], [[1.0, -1.0, 0, 0, 0]])
    >>> out = np.zeros(1)
    >>> linear_controller_field(np.array([0.5]), 2.0, 1.5, 0.0, 7.5, 0.0, L, 0, out)
    >>> out.tolist()
    [0.5]

    Two states (A = [[0, 1], [-4, 0]], an oscillator at 2 rad/s, no input): xc' = (xc2, -4 xc1).

    >>> A = np.array([[0.0, 1.0], [-4.0, 0.0]])
    >>> L2 = linear_controller_buffer(A, np.zeros((2, 5)), np.zeros((1, 2)), np.zeros((1, 5)))
    >>> out2 = np.zeros(2)
    >>> linear_controller_field(np.array([1.0, 3.0]), 0.0, 0.0, 0.0, 0.0, 0.0, L2, 0, out2)
    >>> out2.tolist()
    [3.0, -4.0]
    """
    n = xc.shape[0]
    b = o + n * n
    for i in range(n):
        bi = b + 5 * i
        acc = L[bi] * u0 + L[bi + 1] * u1 + L[bi + 2] * u2 + L[bi + 3] * u3 + L[bi + 4] * u4
        for j in range(n):
            acc += L[o + n * i + j] * xc[j]
        out[i] = acc
