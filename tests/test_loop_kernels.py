"""The FL closed loop's kernels (gtsctl/models/loop.py) against references that are not their composition.

* the exact linearization (eqs. 21-27): on the smooth plant with the law designed on it, the
  FL coordinates obey z' = (z2, z3, z4, v) with v = M r - k z (eq. 29), checked by central
  differences of z along the kernel's field, gains by hand from (s + 3)^4 (eq. 31);
* the other plants and a design mismatch: the plant's own right-hand side driven by the torque of
  eq. 23 at v computed by hand;
* the outputs: q = theta_m - k_g theta_l by hand, z from the design parameters, the torque limit;
* the linear controller: numpy's matrix products A xc + B u and C xc + D u, read from its flat buffer.

Plain Python, no numba: these are the tests the mutation run (tools/mutation.py) uses for loop.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtsctl.models.dynamics import hybrid4_rhs, physical_rhs, smooth_rhs
from gtsctl.models.fl_law import FL_OK, FL_SATURATED, fl_torque, fl_transform
from gtsctl.models.loop import (OUTPUT_NAMES, closed_loop_outputs, closed_loop_rhs, fl_feedback_torque,
                                linear_controller_buffer, linear_controller_field, linear_controller_output)
from gtsctl.models.registry import FRICTION_CODES, PLANT_CODES
from gtsctl.params import TABLE1
from gtsctl.simulation.hybrid.state_decided import LoopConfig

K = (81.0, 108.0, 54.0, 12.0)  # (s + 3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81: k1..k4 on z1..z4 (eq. 31)
M = 81.0
R = 2.0


def _config(plant="smooth", friction="viscous", tau_max=math.inf, r=R):
    return LoopConfig(r, *K, M, tau_max, PLANT_CODES[plant], FRICTION_CODES[friction], 1e-6)


def _v(z, r=R):
    return M * r - sum(k * zi for k, zi in zip(K, z))


def _states(rng, n=20, gap=True):
    """Random states near the paper run; q inside or across the gap."""
    out = []
    for _ in range(n):
        theta_l = rng.uniform(0.0, 3.0)
        q = rng.uniform(-3e-3, 3e-3) if gap else rng.uniform(-0.1, 0.1)
        out.append((theta_l, rng.uniform(-1.0, 1.0), TABLE1.k_g * theta_l + q, rng.uniform(-5.0, 5.0)))
    return out


def test_the_smooth_loop_is_exactly_linear_in_z(rng):
    p = TABLE1.vector()
    c = _config("smooth")
    h = 1e-6
    for x in _states(rng, gap=False):
        f = np.array(closed_loop_rhs(x, p, p, c))
        xp, xm = np.array(x) + h * f, np.array(x) - h * f
        dz = (np.array(fl_transform(tuple(xp), p)) - np.array(fl_transform(tuple(xm), p))) / (2 * h)
        z = fl_transform(x, p)
        want = np.array([z[1], z[2], z[3], _v(z)])
        assert np.allclose(dz, want, rtol=1e-5, atol=1e-5 * (1.0 + np.abs(want).max())), (x, dz, want)


@pytest.mark.parametrize("plant, friction", [("hybrid4", "two-line"), ("physical", "viscous"),
                                             ("physical", "stribeck"), ("smooth", "two-line")])
def test_each_plant_is_driven_by_the_fl_torque_of_the_design_model(plant, friction, rng):
    p, pd = TABLE1.replace(J_l=0.6, c_l=0.15).vector(), TABLE1.vector()  # a mismatch: the law sees Table 1
    c = _config(plant, friction)
    for x in _states(rng):
        tau, status = fl_torque(x, _v(fl_transform(x, pd)), pd, math.inf)
        assert fl_feedback_torque(x, pd, c) == (tau, status)
        if plant == "smooth":
            want = smooth_rhs(x, tau, p)
        elif plant == "hybrid4":
            want = hybrid4_rhs(x, tau, p)
        else:
            want = physical_rhs(x, tau, p, FRICTION_CODES[friction], 1e-6)
        assert closed_loop_rhs(x, p, pd, c) == want
        matched = closed_loop_rhs(x, pd, pd, c)
        assert matched != want  # the plant's parameters, not the design's, drive the plant


def test_the_outputs_are_the_torque_q_and_the_design_models_z(rng):
    p, pd = TABLE1.replace(J_l=0.6, k_g=5.5).vector(), TABLE1.vector()
    for plant in ("smooth", "hybrid4", "physical"):
        c = _config(plant)
        for x in _states(rng, 5):
            out = dict(zip(OUTPUT_NAMES, closed_loop_outputs(x, p, pd, c)))
            assert list(out) == ["tau", "fl_status", "q", "T_mesh", "mode", "z1", "z2", "z3", "z4"]
            tau, status = fl_feedback_torque(x, pd, c)
            assert (out["tau"], out["fl_status"]) == (tau, float(status))
            assert out["q"] == pytest.approx(x[2] - 5.5 * x[0], abs=1e-15)  # the plant's k_g
            assert [out[f"z{i}"] for i in range(1, 5)] == list(fl_transform(x, pd))
            assert out["z1"] == x[0] and out["z2"] == x[1]  # z1 = theta_l, z2 = omega_l (eq. 21)


@pytest.mark.parametrize("plant, friction", [("smooth", "two-line"), ("hybrid4", "two-line"), ("physical", "viscous"),
                                             ("physical", "stribeck")])
def test_the_mesh_torque_and_mode_are_the_plants_own_at_the_loops_torque(plant, friction, rng):
    # T_mesh and mode from the plant's own output function, fed the loop's torque, friction law and
    # Karnopp band; the states include the motor at rest (omega_m = 0), where a Stribeck motor sticks
    # or breaks away depending on the torque, and q on both flanks and inside the gap
    from gtsctl.models.dynamics import hybrid4_out, physical_out, smooth_out

    p = TABLE1.vector()
    c = _config(plant, friction)
    states = _states(rng, 10) + [(1.0, 0.0, 5.0 + 0.5e-3, 0.0), (1.9, 0.0, 9.5 + 1.5e-3, 0.0), (0.2, 0.0, 1.0 - 3e-3, 0.0)]
    for x in states:
        tau, _ = fl_feedback_torque(x, p, c)
        if plant == "smooth":
            want = smooth_out(x, tau, p)
        elif plant == "hybrid4":
            want = hybrid4_out(x, tau, p)
        else:
            want = physical_out(x, tau, p, FRICTION_CODES[friction], 1e-6)
        out = dict(zip(OUTPUT_NAMES, closed_loop_outputs(x, p, p, c)))
        assert (out["q"], out["T_mesh"], out["mode"]) == (want[0], want[1], float(want[2])), x
    if plant == "physical":  # on a flank the mesh torque is eq. 2's, by hand: k_r (q - alpha_r)
        x = (1.0, 0.0, 5.0 + 3e-3, 0.0)
        T = dict(zip(OUTPUT_NAMES, closed_loop_outputs(x, p, p, c)))["T_mesh"]
        assert T == pytest.approx(TABLE1.k_r * (3e-3 - TABLE1.alpha_r), rel=1e-9)


def test_a_stuck_motor_reads_the_loops_torque():
    # omega_m = 0, Stribeck, Karnopp band 1e-6: the mode says stuck when |tau - T| <= F_s and slipping
    # above; the same state under two torque limits gives the two answers (physical_out by hand limits)
    from gtsctl.models.dynamics import physical_out

    p = TABLE1.vector()
    x = (0.0, 0.0, 0.0, 0.0)  # q = 0: inside the gap, T = 0; the unlimited law asks 1.95 N m (> F_s)
    modes = set()
    for tau_max in (0.5, 10.0):
        c = _config("physical", "stribeck", tau_max=tau_max)
        tau, _ = fl_feedback_torque(x, p, c)
        out = dict(zip(OUTPUT_NAMES, closed_loop_outputs(x, p, p, c)))
        assert out["mode"] == float(physical_out(x, tau, p, FRICTION_CODES["stribeck"], 1e-6)[2])
        modes.add(out["mode"])
    assert len(modes) == 2  # 0.5 N m < F_s = 1.5 holds the motor; the unlimited law breaks it away


def test_the_torque_limit_saturates_and_says_so():
    p = TABLE1.vector()
    x = (0.0, 0.0, 0.0, 0.0)  # far from r = 2: the law asks for more than 0.5 N m
    free = fl_feedback_torque(x, p, _config())
    limited = fl_feedback_torque(x, p, _config(tau_max=0.5))
    assert free[1] == FL_OK and abs(free[0]) > 0.5
    assert limited == (math.copysign(0.5, free[0]), FL_SATURATED)
    assert closed_loop_rhs(x, p, p, _config(tau_max=0.5)) == smooth_rhs(x, limited[0], p)


def test_the_reference_enters_through_m_r():
    p = TABLE1.vector()
    x = (1.0, 0.2, 5.0, 1.0)
    z = fl_transform(x, p)
    for r in (0.0, 1.0, 2.5):
        assert fl_feedback_torque(x, p, _config(r=r)) == fl_torque(x, _v(z, r), p, math.inf)


@pytest.mark.parametrize("n_c", [0, 1, 3])
def test_the_linear_controller_is_numpys_matrix_product(n_c, rng):
    A, B = rng.normal(size=(n_c, n_c)), rng.normal(size=(n_c, 5))
    C, D = rng.normal(size=(1, n_c)), rng.normal(size=(1, 5))
    xc, u = rng.normal(size=n_c), rng.normal(size=5)
    # the kernels read the flat buffer from an offset: three NaN in front, so a wrong offset shows
    L = np.concatenate([np.full(3, np.nan), linear_controller_buffer(A, B, C, D), np.full(2, np.nan)])
    y = linear_controller_output(xc, *u, L, 3)
    assert y == pytest.approx(float((C @ xc + D @ u)[0]), rel=1e-13, abs=1e-13)
    out = np.full(n_c, np.nan)
    assert linear_controller_field(xc, *u, L, 3, out) is None
    np.testing.assert_allclose(out, A @ xc + B @ u, rtol=1e-13, atol=1e-13)


def test_the_controller_buffer_is_float64_whatever_the_matrices():
    # integer matrices (a hand-written PI: A = 0, B = [1, -1, 0, 0, 0], C = 1, D = [2, -2, 0, 0, 0]) give
    # one float64 buffer, row-major A, B, C, D: the compiled engine has one type for it
    buf = linear_controller_buffer([[0]], [[1, -1, 0, 0, 0]], [[1]], [[2, -2, 0, 0, 0]])
    assert buf.dtype == np.float64
    assert buf.tolist() == [0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 2.0, -2.0, 0.0, 0.0, 0.0]
