"""Argument checks of the public entry points (issue 10, part 7): numpy scalars are numbers,
bools and strings are not, arrays of the wrong shape are refused, and every message names the
argument.  gtsctl.validation holds the checks; each entry point is tried here once."""

from __future__ import annotations

import numpy as np
import pytest

from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop, linear_part
from gtsctl.params import TABLE1, GearboxParams
from gtsctl.limit_cycles.detection import simulate_pid_loop
from gtsctl.simulation.fastpath import FastClosedLoop
from gtsctl.simulation.simulator import simulate
from gtsctl.validation import integer, real_scalar, real_vector


# ---- the checks -------------------------------------------------------------------------------

@pytest.mark.parametrize("value", [np.float32(0.5), np.float64(0.5), np.int64(2), 3, 0.25])
def test_real_scalar_accepts_numpy_and_python_numbers(value):
    assert real_scalar("x", value) == float(value)


@pytest.mark.parametrize("value, words", [
    (True, "x = True is not a number"), (np.bool_(False), "is not a number"), ("10", "x = '10' is not a number"),
    (None, "is not a number"), (1 + 0j, "is not a number"), (float("nan"), "must be finite"),
    (10**400, "401 digits"),
])
def test_real_scalar_refuses(value, words):
    with pytest.raises(GtsctlInputError, match=words):
        real_scalar("x", value)


def test_real_scalar_inf_only_where_allowed():
    assert real_scalar("tau_max", float("inf"), positive=True, allow_inf=True) == float("inf")
    with pytest.raises(GtsctlInputError, match="must be finite"):
        real_scalar("r", float("inf"))
    with pytest.raises(GtsctlInputError, match="must be > 0"):
        real_scalar("t_final", 0.0, positive=True)


@pytest.mark.parametrize("value, words", [
    (["1", "0", "0", "0"], "real numbers"), ([[1, 0], [0, 0]], "shape"), ([1, 2, 3], "4 numbers"),
    ([True, 0, 0, 0], r"x0\[0\] = True"), ("1,0,0,0", "must be 4 numbers"),
])
def test_real_vector_refuses(value, words):
    with pytest.raises(GtsctlInputError, match=words):
        real_vector("x0", value, 4)


def test_integer():
    assert integer("points", np.int64(11), minimum=2) == 11
    for bad in (True, 11.0, "11"):
        with pytest.raises(GtsctlInputError, match="points"):
            integer("points", bad, minimum=2)


# ---- the entry points ----------------------------------------------------------------------------

def test_gearbox_params_numpy_scalars_and_bools():
    p = GearboxParams(J_m=np.float32(0.01), k_g=np.int64(5))
    assert p.J_m == float(np.float32(0.01)) and p.k_g == 5.0 and type(p.k_g) is float
    for bad in (True, np.bool_(True)):
        with pytest.raises(GtsctlInputError, match="J_m"):
            GearboxParams(J_m=bad)


def test_gearbox_params_huge_integer_is_one_line():
    with pytest.raises(GtsctlInputError, match=r"J_m = an integer of 401 digits is out of range") as info:
        GearboxParams(J_m=10**400)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("kwargs, name", [
    ({"t_final": "10"}, "t_final"), ({"t_final": True}, "t_final"), ({"r": "2"}, "r"),
    ({"x0": ["2", "0.5", "10", "1"]}, "x0"), ({"t_eval": 11.0}, "t_eval"), ({"tau_max": "1"}, "tau_max"),
    ({"open_loop_torque": "1", "controller": "none"}, "open_loop_torque"), ({"params": {"J_m": 1}}, "params"),
])
def test_simulate_refuses_non_numbers(kwargs, name):
    with pytest.raises(GtsctlInputError, match=rf"^{name} = "):
        simulate(**kwargs)


def test_simulate_accepts_numpy_scalars():
    res = simulate(t_final=np.float64(0.5), t_eval=np.int64(3), r=np.float32(2.0), x0=np.array([2, 0.5, 10, 1]))
    assert res.t.tolist() == [0.0, 0.25, 0.5]


@pytest.mark.parametrize("poles, words", [
    (np.diag([-1.0, -2.0]), "shape"), ([[-1]], "shape"), (True, "True/False"), ([True, -1, -1, -1], "True/False"),
    ("-3", "not a string"), (None, "None"),
])
def test_design_outer_loop_refuses(poles, words):
    with pytest.raises(GtsctlInputError, match=words) as info:
        design_outer_loop(poles)
    assert "\n" not in str(info.value) and "array(" not in str(info.value)  # issue 21: a 2x2 array was two lines


# ---- issue 21: messages show plain numbers, never numpy reprs ------------------------------------
@pytest.mark.parametrize("call, shows", [
    (lambda: simulate(t_eval=np.int64(1)), "t_eval = 1 must"),                    # was np.int64(1)
    (lambda: simulate(t_final=np.float64(-1.0)), "t_final = -1.0 must"),          # was np.float64(-1.0)
    (lambda: simulate(tau_max=np.float32(-2.0)), "tau_max = -2.0 must"),
    (lambda: design_outer_loop(np.full((2, 2), -1.0)), "poles = [[-1.0, -1.0], [-1.0, -1.0]]: give 1 or 4"),
    (lambda: design_outer_loop(np.array([True, False, True, True])), "poles = [True, False, True, True]:"),
    (lambda: FastClosedLoop().simulate(x0=np.zeros(5)), "x0 = [0.0, 0.0, 0.0, 0.0, 0.0] must have 4"),  # was [np.float64(0.0), ...]
    (lambda: FastClosedLoop().simulate(x0=[np.array([1.0, 2.0]), 0, 0, 0]), "x0 = [[1.0, 2.0], 0, 0, 0] must be 4"),
    (lambda: simulate(x0=[np.array([1.0, 2.0]), 0, 0, 0]), "x0 = [[1.0, 2.0], 0, 0, 0] must be 4"),  # a raw ValueError
    (lambda: simulate_pid_loop(PIDLoop(TABLE1, PIDGains(1.0, 0.0, 0.0)), x0=np.array([np.nan, 0, 0, 0])),
     "x0 = [nan, 0.0, 0.0, 0.0] must be 4 or 5 finite"),                           # was [np.float64(nan), ...]
])
def test_messages_show_plain_numbers(call, shows):
    with pytest.raises(GtsctlInputError) as info:
        call()
    msg = str(info.value)
    assert shows in msg and "np." not in msg and "array(" not in msg and "\n" not in msg, msg


def test_shown_is_one_short_line():
    from gtsctl.validation import shown

    assert shown(np.arange(100)).endswith("15, ...]") and shown(np.arange(100)).startswith("[0, 1, 2")
    assert shown(np.full((40, 40), 1.5)).count("1.5") == 16 and "\n" not in shown(np.full((40, 40), 1.5))
    assert shown("x" * 500, 20) == "'" + "x" * 16 + "..."


def test_design_outer_loop_underflow_is_not_a_zero_pole():
    # (1e-100)^4 = 1e-400 underflows to 0: not "s = 0", the poles are not zero
    with pytest.raises(GtsctlNumericalError, match="underflow") as info:
        design_outer_loop(-1e-100)
    assert "s = 0" not in str(info.value)
    with pytest.raises(GtsctlInputError, match="s = 0"), pytest.warns(UserWarning, match="Re >= 0"):
        design_outer_loop([0.0, -1.0, -2.0, -3.0])


def test_design_outer_loop_numpy_scalars():
    # hand: (s + 3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81 (eq. 31), exact
    assert design_outer_loop(np.float32(-3.0)).k.tolist() == [81.0, 108.0, 54.0, 12.0]
    assert design_outer_loop(np.int64(-3)).k.tolist() == [81.0, 108.0, 54.0, 12.0]


def test_huge_pid_gain_names_the_gains_not_a_modelling_bug():
    with pytest.raises(GtsctlInputError, match=r"gains kp=1e\+300.*too large next to the mesh stiffness"):
        linear_part(TABLE1, PIDGains(1e300, 0.2, 0.02))
    assert linear_part(TABLE1, PIDGains(1.0, 0.2, 0.02)).rank1_residual < 1e-6  # the normal case still works
    PIDLoop(TABLE1, PIDGains(np.float64(1.0), np.int64(0), 0.02))  # numpy gains are numbers
