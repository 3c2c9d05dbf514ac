"""Tests of gtsctl.systems.closed_loop: the blocks, the wiring, and the linear-chain identity.

The identity that cannot be fudged (issue 3, point 4): on the smooth plant, with the FL
law designed on the same parameters, the closed-loop load angle equals the response of
the linear chain (28)+(29) started from z(0) = T(x0).  The chain is simulated by
python-control's ``forced_response`` of ``design.closed_loop()`` (an LTI system, matrix
exponential), which itself is checked against a hand-derived closed form below.
"""

import math
import warnings

import control as ct
import numpy as np
import pytest
from conftest import upstream_bug

from gtsctl.systems.closed_loop import (
    CLOSED_LOOP_OUTPUTS,
    OPEN_LOOP_OUTPUTS,
    build_closed_loop,
    fl_blocks,
    fl_law_system,
    outer_loop,
)
from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.models.fl_law import FL_OK, FL_SATURATED, fl_torque, fl_transform
from gtsctl.systems.plants import smooth_plant

PAPER_X0 = np.array([2.0, 0.5, 10.0, 1.0])
TIGHT = {"rtol": 1e-10, "atol": 1e-12}


def _chain_error(params, x0, r, poles, t_final=10.0, n=1001):
    """max |theta_l(t) - z1_chain(t)| [rad] and max |z(t) - z_chain(t)| over the run."""
    T = np.linspace(0.0, t_final, n)
    cl = build_closed_loop("smooth", params=params, poles=poles)
    res = ct.input_output_response(cl, T, r, x0, solve_ivp_method="RK45", solve_ivp_kwargs=TIGHT)
    assert res.success
    z0 = np.array(fl_transform(x0, params.vector()))
    lin = ct.forced_response(design_outer_loop(poles).closed_loop(), T, np.full(n, float(r)), X0=z0)
    y = dict(zip(cl.output_labels, res.outputs))
    err_theta = np.max(np.abs(y["theta_l"] - lin.outputs))
    err_z = np.max(np.abs(np.vstack([y[f"z{i}"] for i in range(1, 5)]) - lin.states), axis=1)
    return err_theta, err_z, y


# --------------------------------------------------------------------------------------
# python-control behaviour the module relies on (documented in its notes)
# --------------------------------------------------------------------------------------
def test_python_control_needs_a_fourth_subsystem_for_the_fl_chain(params):
    """interconnect does len(syslist)+1 Jacobi passes; x -> z -> v -> tau needs 4 + 1."""
    plant, fl, outer = smooth_plant(params), fl_law_system(params), outer_loop(design_outer_loop(-3))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unused outputs
        three = ct.interconnect([plant, fl, outer], inputs=["r"], outputs=["theta_l"])
    cl = build_closed_loop("smooth", params=params)
    assert np.all(np.isfinite(cl.dynamics(0.0, PAPER_X0, [2.0])))
    try:
        three.dynamics(0.0, PAPER_X0, [2.0])
        loop_error = ""
    except RuntimeError as exc:
        loop_error = str(exc)
    upstream_bug("algebraic loop" in loop_error, "interconnect resolves a 4-deep static chain with 3 subsystems")


def test_interconnect_merges_params_so_fl_block_keeps_its_own(params):
    """A subsystem params dict would be overwritten by interconnect's merged dict."""
    a = ct.nlsys(lambda t, x, u, p: -p["c"] * x, None, states=1, inputs=1, outputs=1, name="a", params={"c": 1.0})
    b = ct.nlsys(lambda t, x, u, p: -p["c"] * x, None, states=1, inputs=1, outputs=1, name="b", params={"c": 5.0})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # b is deliberately left unconnected
        merged = ct.interconnect([a, b], inplist=["a.u[0]"], outlist=["a.y[0]"])
    merged._update_params({})
    # ours: the plant keeps J_l = 0.7 while the FL law is designed on Table 1
    plant_params = params.replace(J_l=0.7)
    cl = build_closed_loop("smooth", params=plant_params, design_params=params)
    cl._update_params({})
    assert cl.syslist[0]._current_params["J_l"] == 0.7
    # python-control 0.10.2: a silently gets b's value
    upstream_bug(a._current_params["c"] == 5.0, "interconnect keeps each subsystem's own params")


# --------------------------------------------------------------------------------------
# blocks
# --------------------------------------------------------------------------------------
def test_outer_loop_is_eq29_with_paper_gains():
    # eq. 31: poles at -3 -> k = [81, 108, 54, 12], M = 81 (eq. 30); exact integers
    outer = outer_loop(design_outer_loop(-3))
    assert outer.input_labels == ["z1", "z2", "z3", "z4", "r"]
    np.testing.assert_array_equal(outer.D, [[-81.0, -108.0, -54.0, -12.0, 81.0]])
    z, r = np.array([0.1, -0.2, 0.3, 0.5]), 2.0
    v = outer.output(0, [], np.append(z, r))
    assert v[0] == pytest.approx(-(81 * 0.1 - 108 * 0.2 + 54 * 0.3 + 12 * 0.5) + 81 * 2.0, rel=1e-14)


def test_fl_block_matches_the_kernels(params, pvec, rng):
    fl = fl_law_system(params)
    for _ in range(5):
        x = rng.normal(size=4) * [1.0, 1.0, 5.0, 2.0]
        v = rng.normal() * 10
        y = fl.output(0.0, [], np.append(x, v))
        tau, status = fl_torque(x, v, pvec, math.inf)
        assert status == FL_OK
        np.testing.assert_allclose(y, [tau, *fl_transform(x, pvec), 0.0], rtol=0, atol=0)  # same code path


def test_fl_block_singular_raises_and_limit_saturates(params):
    # rho = 1e7: inside the gap (q = 0) rho k (q - alpha) ~ -3000 and Ts' = k_r s1 + k_l s2
    # underflows to exactly 0 (e^-3000 = 0 in double) -> Lg Lf^3 h = 0: singular.
    stiff = params.replace(rho=1e7)
    x = [2.0, 0.0, 10.0, 0.0]  # q = 10 - 5*2 = 0, in the gap
    with pytest.raises(GtsctlNumericalError, match="singular"):
        fl_law_system(stiff).output(0.0, [], x + [1.0])
    y = fl_law_system(stiff, tau_max=5.0).output(0.0, [], x + [1.0])
    assert y[0] == 5.0 and y[-1] == FL_SATURATED  # sign of v - Lf4h = 1 > 0 here (Lf4h = 0)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), "x"])
def test_bad_tau_max(params, bad):
    with pytest.raises(GtsctlInputError, match="tau_max"):
        fl_law_system(params, tau_max=bad)


# --------------------------------------------------------------------------------------
# wiring
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("plant", ["smooth", "hybrid4", "physical"])
def test_every_plant_can_be_closed(params, plant):
    cl = build_closed_loop(plant, params=params)
    assert cl.input_labels == ["r"]
    assert cl.output_labels == CLOSED_LOOP_OUTPUTS
    assert cl.nstates == 4
    y = cl._out(0.0, PAPER_X0, np.array([2.0]))
    # the tau output equals the FL law at x0 with v = -k z(x0) + M r, computed by hand here
    d = design_outer_loop(-3)
    z0 = np.array(fl_transform(PAPER_X0, params.vector()))
    v = -d.k @ z0 + d.M * 2.0
    tau, _ = fl_torque(PAPER_X0, v, params.vector(), math.inf)
    out = dict(zip(CLOSED_LOOP_OUTPUTS, y))
    assert out["tau"] == pytest.approx(tau, rel=1e-12)
    np.testing.assert_allclose([out[f"z{i}"] for i in range(1, 5)], z0, rtol=1e-14)


def test_open_loop_applies_the_constant_torque(params):
    cl = build_closed_loop("smooth", params=params, controller="none", open_loop_torque=0.7)
    assert cl.output_labels == OPEN_LOOP_OUTPUTS
    out = dict(zip(OPEN_LOOP_OUTPUTS, cl._out(0.0, PAPER_X0, np.array([2.0]))))
    assert out["tau"] == 0.7
    # the motor row sees exactly tau = 0.7: compare with the plant alone
    np.testing.assert_array_equal(cl._rhs(0.0, PAPER_X0, np.array([2.0])),
                                  smooth_plant(params)._rhs(0.0, PAPER_X0, np.array([0.7])))


@pytest.mark.parametrize("kwargs, word", [
    ({"plant": "rigid"}, "plant"),
    ({"controller": "pid"}, "controller"),
    ({"plant": "smooth", "friction": "stribeck"}, "friction"),
    ({"plant": "physical", "friction": "coulomb"}, "friction"),
    ({"poles": [-1, -2]}, "poles"),
    ({"params": {"J_m": 1}}, "params"),
])
def test_bad_build_arguments(kwargs, word):
    with pytest.raises(GtsctlInputError, match=word):
        build_closed_loop(**kwargs)


def test_user_built_loop_with_own_outer_loop_equals_the_built_in_loop(params):
    """plant + the two FL blocks + a user's own ct.ss outer loop, joined by signal names with
    ct.interconnect and run by ct.input_output_response, gives the built-in loop's answer
    (same equations, same solver: agreement to the solver tolerance, 1e-8 rad)."""
    d = design_outer_loop(-3)
    user_outer = ct.ss([], [], [], [list(-d.k) + [d.M]], inputs=["z1", "z2", "z3", "z4", "r"],
                       outputs=["v"], name="my_outer")
    fl_z, fl = fl_blocks(params)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "algebraic loop", no "unused output" noise with outlist given
        mine = ct.interconnect([smooth_plant(params), fl_z, fl, user_outer], inputs=["r"],
                               outputs=["theta_l", "tau", "fl_status", "q", "T_mesh", "mode", "omega_l",
                                        "theta_m", "omega_m", "z1", "z2", "z3", "z4"])
    T = np.linspace(0.0, 10.0, 201)
    kw = {"solve_ivp_kwargs": {"rtol": 1e-10, "atol": 1e-12}}
    a = ct.input_output_response(mine, T, 2.0, X0=PAPER_X0, **kw)
    b = ct.input_output_response(build_closed_loop("smooth", params=params), T, 2.0, X0=PAPER_X0, **kw)
    ya, yb = dict(zip(mine.output_labels, a.outputs)), dict(zip(b.output_labels, b.outputs))
    np.testing.assert_allclose(ya["theta_l"], yb["theta_l"], atol=1e-8)
    np.testing.assert_allclose(ya["tau"], yb["tau"], atol=1e-6)
    assert abs(ya["theta_l"][-1] - 2.0) < 1e-6  # and it tracks r (the linear chain settles by 10 s)


# --------------------------------------------------------------------------------------
# the linear-chain identity
# --------------------------------------------------------------------------------------
def test_forced_response_of_chain_matches_hand_closed_form():
    """Independent check of what the identity compares against.

    Poles all at -3: e = z1 - r obeys (D + 3)^4 e = 0, so e(t) = e^{-3t} (c0 + c1 t + c2 t^2
    + c3 t^3).  Matching e(0), e'(0), e''(0), e'''(0) (= z(0) - [r, 0, 0, 0]) gives, by
    the Leibniz rule, the lower-triangular system L c = e with
    L[n, k] = C(n, k) k! (-3)^(n-k).  Tolerance 1e-10 rad (matrix exponential vs closed
    form, both near machine precision).
    """
    z0, r = np.array([2.0, 0.5, -1.3, 4.0]), 2.0
    e = z0 - [r, 0, 0, 0]
    # d^n/dt^n [e^{-3t} t^k] at 0 = C(n,k) k! (-3)^(n-k) for n >= k
    L = np.array([[math.comb(n, k) * math.factorial(k) * (-3.0) ** (n - k) if n >= k else 0.0
                   for k in range(4)] for n in range(4)])
    c = np.linalg.solve(L, e)
    T = np.linspace(0, 6, 301)
    closed = r + np.exp(-3 * T) * (c[0] + c[1] * T + c[2] * T**2 + c[3] * T**3)
    lin = ct.forced_response(design_outer_loop(-3).closed_loop(), T, np.full(T.size, r), X0=z0)
    np.testing.assert_allclose(lin.outputs, closed, rtol=0, atol=1e-10)


def test_chain_identity_paper_scenario(params):
    """Table 1, x0 = [2, 0.5, 10, 1], r = 2, poles -3, 10 s.  Tolerance 1e-6 rad (issue 3).

    Measured (RK45, rtol 1e-10, atol 1e-12): about 3e-12 rad on theta_l.
    """
    err, err_z, y = _chain_error(params, PAPER_X0, 2.0, -3)
    assert err < 1e-6, err
    assert np.all(err_z < 1e-6 * np.array([1, 1, 10, 100])), err_z  # z3, z4 are larger numbers
    # the run does cross both friction switches: |x4| = v_sw (from x4(0) = 1 > v_sw) and x4 = 0
    assert np.max(y["omega_m"]) > params.v_sw and np.min(y["omega_m"]) < 0.0
    assert np.max(np.abs(y["tau"])) < 10.0  # torque stays finite and moderate (Fig. 6 scale)


@pytest.mark.parametrize("x0, r, poles", [
    ([0.0, 0.0, 0.0, 0.0], 1.0, [-2.0, -3.0, -4.0, -5.0]),              # step from rest, distinct poles
    ([-0.5, 1.0, -2.0, -0.8], 0.3, [-2 + 1j, -2 - 1j, -4.0, -4.0]),     # complex pair + double pole
    ([1.0, -0.3, 5.5, 0.2], -1.0, [-1.5 + 2j, -1.5 - 2j, -3 + 0.5j, -3 - 0.5j]),  # two pairs
])
def test_chain_identity_other_cases(params, x0, r, poles):
    """Tolerance 1e-6 rad (issue 3); measured 2e-12 .. 2.3e-11 rad."""
    err, _, _ = _chain_error(params, np.array(x0), r, poles, t_final=8.0, n=401)
    assert err < 1e-6, err


def test_chain_identity_fails_under_mismatch(params):
    """The identity is a real check: with a plant that differs from the design it breaks."""
    T = np.linspace(0, 8, 401)
    plant_params = params.replace(J_l=0.6)  # 20 % heavier load than the design assumes
    cl = build_closed_loop("smooth", params=plant_params, design_params=params)
    res = ct.input_output_response(cl, T, 2.0, PAPER_X0, solve_ivp_kwargs=TIGHT)
    z0 = np.array(fl_transform(PAPER_X0, params.vector()))
    lin = ct.forced_response(design_outer_loop(-3).closed_loop(), T, np.full(T.size, 2.0), X0=z0)
    assert np.max(np.abs(res.outputs[0] - lin.outputs)) > 1e-3


def test_closed_loop_field_is_continuous_where_the_plant_jumps(params):
    """sign(x4) makes the plant's x4' jump by 2 a1 / B at x4 = 0 (= 3/0.03 = 100 rad/s^2 for
    Table 1); the FL torque jumps by exactly the opposite amount, so the closed-loop field is
    continuous.  Also at |x4| = v_sw, where the friction lines meet (eq. 6).
    """
    cl = build_closed_loop("smooth", params=params)
    plant = smooth_plant(params)
    u = np.array([2.0])
    B = params.J_m + params.J_l / params.k_g**2
    for x4 in (0.0, params.v_sw, -params.v_sw):
        for base in ([2.0, 0.5, 10.0], [1.9, -0.2, 9.6], [2.1, 0.05, 10.4]):
            lo, hi = np.array(base + [x4 - 1e-9]), np.array(base + [x4 + 1e-9])
            jump_cl = np.abs(cl._rhs(0, hi, u) - cl._rhs(0, lo, u))
            assert np.max(jump_cl) < 1e-5, (x4, jump_cl)
            if x4 == 0.0:
                jump_plant = abs(plant._rhs(0, hi, [0.0])[3] - plant._rhs(0, lo, [0.0])[3])
                assert jump_plant == pytest.approx(2 * params.a1 / B, rel=1e-6)
