"""Every public entry point checks its arguments (issue 10, part 7): a wrong type raises a
TypeError (GtsctlTypeError, also a GtsctlInputError so the CLI answers with exit 2), a bad
value a GtsctlInputError (a ValueError), and each message names the argument.

One table per entry point: (call, expected exception, argument the message must name).
Every call fails in the argument checks, before any simulation starts, so the tables are
cheap.  The expected class is exact: a type error must not be a plain GtsctlInputError and a
value error must not be a GtsctlTypeError.
"""

from __future__ import annotations

import numpy as np
import pytest

import gtsctl
from gtsctl.errors import GtsctlInputError, GtsctlTypeError
from gtsctl.limit_cycles import describing as dfm
from gtsctl.limit_cycles.harmonic_balance import harmonic_balance
from gtsctl.params import TABLE1, GearboxParams, load_params
from gtsctl.simulation.batch import sample_params
from gtsctl.simulation.events import simulate_events
from gtsctl.sweep import run_sweep

T, V = GtsctlTypeError, GtsctlInputError  # wrong type / bad value


SPEC = {"study": {"kind": "closed-loop", "plant": "smooth", "t_final": 1.0, "points": 11},
        "parameters": {"gap": {"grid": [0.001, 0.002]}}}  # a valid two-point spec: the checks fail first


def _loop():
    return gtsctl.PIDLoop(TABLE1, gtsctl.PIDGains(1.0, 0.2, 0.02))


def _fast():
    return gtsctl.FastClosedLoop()


def _G():
    import control as ct

    return ct.tf([1.0], [1.0, 1.0, 1.0, 0.0])


CASES = {
    "GearboxParams": [
        (lambda: GearboxParams(J_m="0.01"), T, "J_m"),
        (lambda: GearboxParams(J_m=True), T, "J_m"),
        (lambda: GearboxParams(J_m=-1.0), V, "J_m"),
        (lambda: GearboxParams.from_dict([("J_m", 1.0)]), T, "values"),
        (lambda: TABLE1.replace(rho=0.0), V, "rho"),
    ],
    "load_params": [
        (lambda: load_params(3), T, "path"),
        (lambda: load_params(None, preset=1), T, "preset"),
        (lambda: load_params(None, preset="nope"), V, "preset"),
    ],
    "PIDGains": [
        (lambda: gtsctl.PIDGains("1", 0.2, 0.02), T, "kp"),
        (lambda: gtsctl.PIDGains(1.0, None, 0.02), T, "ki"),
        (lambda: gtsctl.PIDGains(1.0, 0.2, float("nan")), V, "kd"),
    ],
    "PIDLoop": [
        (lambda: gtsctl.PIDLoop({"J_m": 1}, gtsctl.PIDGains(1, 0, 0)), T, "params"),
        (lambda: gtsctl.PIDLoop(TABLE1, (1, 0, 0)), T, "gains"),
        (lambda: gtsctl.PIDLoop(TABLE1, gtsctl.PIDGains(1, 0, 0), friction=3), T, "friction"),
        (lambda: gtsctl.PIDLoop(TABLE1, gtsctl.PIDGains(1, 0, 0), friction="coulomb"), V, "friction"),
        (lambda: gtsctl.PIDLoop(TABLE1, gtsctl.PIDGains(1, 0, 0), r="1"), T, "r"),
        (lambda: gtsctl.PIDLoop(TABLE1, gtsctl.PIDGains(1, 0, 0), v_stick=-1.0), V, "v_stick"),
    ],
    "design_outer_loop": [
        (lambda: gtsctl.design_outer_loop("-3"), T, "poles"),
        (lambda: gtsctl.design_outer_loop(None), T, "poles"),
        (lambda: gtsctl.design_outer_loop(True), T, "poles"),
        (lambda: gtsctl.design_outer_loop([[-1.0, -2.0], [-3.0, -4.0]]), V, "poles"),
        (lambda: gtsctl.design_outer_loop([-1.0, -2.0]), V, "poles"),
    ],
    "physical_plant": [
        (lambda: gtsctl.physical_plant("table1"), T, "params"),
        (lambda: gtsctl.physical_plant(friction=None), T, "friction"),
        (lambda: gtsctl.physical_plant(friction="dry"), V, "friction"),
        (lambda: gtsctl.physical_plant(v_stick="0"), T, "v_stick"),
    ],
    "make_plant": [
        (lambda: gtsctl.make_plant(4), T, "plant"),
        (lambda: gtsctl.make_plant("rigid"), V, "plant"),
    ],
    "fl_law_system": [
        (lambda: gtsctl.fl_law_system(1), T, "params"),
        (lambda: gtsctl.fl_law_system(TABLE1, "inf"), T, "tau_max"),
        (lambda: gtsctl.fl_law_system(TABLE1, -1.0), V, "tau_max"),
    ],
    "build_closed_loop": [
        (lambda: gtsctl.build_closed_loop(None), T, "plant"),
        (lambda: gtsctl.build_closed_loop("rigid"), V, "plant"),
        (lambda: gtsctl.build_closed_loop("smooth", params="table1"), T, "params"),
        (lambda: gtsctl.build_closed_loop("smooth", controller=0), T, "controller"),
        (lambda: gtsctl.build_closed_loop("smooth", friction=1), T, "friction"),
        (lambda: gtsctl.build_closed_loop("smooth", open_loop_torque="1", controller="none"), T,
         "open_loop_torque"),
    ],
    "simulate": [
        (lambda: gtsctl.simulate(plant=1), T, "plant"),
        (lambda: gtsctl.simulate(t_final="10"), T, "t_final"),
        (lambda: gtsctl.simulate(t_final=-1.0), V, "t_final"),
        (lambda: gtsctl.simulate(x0="2,0,0,0"), T, "x0"),
        (lambda: gtsctl.simulate(x0=[1, 2, 3]), V, "x0"),
        (lambda: gtsctl.simulate(t_eval=10.0), T, "t_eval"),
        (lambda: gtsctl.simulate(points=11), T, "t_eval"),  # the old keyword names the new one
        (lambda: gtsctl.simulate(t_eval=1), V, "t_eval"),
        (lambda: gtsctl.simulate(params="x"), T, "params"),
        (lambda: gtsctl.simulate(engine=None), T, "engine"),
        (lambda: gtsctl.simulate(method="ivp"), T, "engine='events'"),  # the old form names the new one
        (lambda: gtsctl.simulate(solver={}), T, "solver"),
    ],
    "simulate_events": [
        (lambda: simulate_events(3), T, "plant"),
        (lambda: simulate_events("rigid"), V, "plant"),
        (lambda: simulate_events("smooth", params="x"), T, "params"),
        (lambda: simulate_events("smooth", t_final="10"), T, "t_final"),
        (lambda: simulate_events("smooth", t_final=0.0), V, "t_final"),
        (lambda: simulate_events("smooth", x0=None), T, "x0"),
        (lambda: simulate_events("smooth", controller="1"), T, "controller"),
        (lambda: simulate_events("smooth", t_eval=2.5), T, "t_eval"),
        (lambda: simulate_events("smooth", rtol="1e-8"), T, "rtol"),
        (lambda: simulate_events("smooth", event_burst=0), V, "event_burst"),
        (lambda: simulate_events("smooth", on_chatter=False), T, "on_chatter"),
        (lambda: simulate_events("smooth", backend="gpu"), V, "backend"),
        (lambda: simulate_events("smooth", max_nfev=1.5), T, "max_nfev"),
        (lambda: simulate_events("smooth", state_limit=-1.0), V, "state_limit"),
        (lambda: simulate_events("smooth", t_eval="0 1 2"), T, "t_eval"),
    ],
    "FastClosedLoop": [
        (lambda: gtsctl.FastClosedLoop(plant=1), T, "plant"),
        (lambda: gtsctl.FastClosedLoop(plant="rigid"), V, "plant"),
        (lambda: gtsctl.FastClosedLoop(params=1), T, "params"),
        (lambda: gtsctl.FastClosedLoop(design_params="x"), T, "design_params"),
        (lambda: gtsctl.FastClosedLoop(friction=2), T, "friction"),
        (lambda: gtsctl.FastClosedLoop(tau_max="1"), T, "tau_max"),
        (lambda: gtsctl.FastClosedLoop(tau_max=0.0), V, "tau_max"),
        (lambda: gtsctl.FastClosedLoop(sign_at_rest=0), T, "sign_at_rest"),
        (lambda: gtsctl.FastClosedLoop(v_stick=-1.0), V, "v_stick"),
        (lambda: gtsctl.FastClosedLoop(poles="-3"), T, "poles"),
    ],
    "FastClosedLoop.simulate": [
        (lambda: _fast().simulate(x0="2,0,0,0"), T, "x0"),
        (lambda: _fast().simulate(x0=[1, 2]), V, "x0"),
        (lambda: _fast().simulate(r="2"), T, "r"),
        (lambda: _fast().simulate(t_eval="0:10"), T, "t_eval"),
        (lambda: _fast().simulate(t=[0.0, 1.0]), T, "t_eval"),
        (lambda: _fast().simulate([2, 0.5, 10, 1], 2.0, [0.0, 1.0]), T, "t_eval"),  # the old positional grid
        (lambda: _fast().simulate(t_eval=[0.0, 2.0, 1.0]), V, "t_eval"),
        (lambda: _fast().simulate(rtol="1e-8"), T, "rtol"),
        (lambda: _fast().simulate(rtol=2.0), V, "rtol"),
        (lambda: _fast().simulate(max_nfev=10.5), T, "max_nfev"),
        (lambda: _fast().simulate(max_steps=10), T, "max_nfev"),
        (lambda: _fast().simulate(engine=1), T, "engine"),
        (lambda: _fast().simulate(method="ivp"), T, "engine"),
        (lambda: _fast().simulate(backend="gpu"), V, "backend"),
    ],
    "run_batch": [
        (lambda: gtsctl.run_batch("smooth"), T, "loop"),
        (lambda: gtsctl.run_batch(_fast(), params=TABLE1), T, "params"),
        (lambda: gtsctl.run_batch(_fast(), params=[TABLE1, "x"]), T, "params[1]"),
        (lambda: gtsctl.run_batch(_fast(), x0="2,0,0,0"), T, "x0"),
        (lambda: gtsctl.run_batch(_fast(), x0=np.zeros((3, 5))), V, "x0"),
        (lambda: gtsctl.run_batch(_fast(), r=["2"]), T, "r"),
        (lambda: gtsctl.run_batch(_fast(), design=1), T, "design"),
        (lambda: gtsctl.run_batch(_fast(), design="best"), V, "design"),
        (lambda: gtsctl.run_batch(_fast(), on_error="ignore"), V, "on_error"),
        (lambda: gtsctl.run_batch(_fast(), chunksize=2.0), T, "chunksize"),
        (lambda: gtsctl.run_batch(_fast(), chunksize=0), V, "chunksize"),
        (lambda: gtsctl.run_batch(_fast(), executor=4), T, "executor"),
    ],
    "sample_params": [
        (lambda: sample_params("x", 3, np.random.default_rng(0)), T, "base"),
        (lambda: sample_params(TABLE1, 2.0, np.random.default_rng(0)), T, "n"),
        (lambda: sample_params(TABLE1, 0, np.random.default_rng(0)), V, "n"),
    ],
    "find_trim": [
        (lambda: gtsctl.find_trim(3), T, "plant"),
        (lambda: gtsctl.find_trim("rigid"), V, "plant"),
        (lambda: gtsctl.find_trim("physical", params="x"), T, "params"),
        (lambda: gtsctl.find_trim("physical", omega_m="1"), T, "omega_m"),
        (lambda: gtsctl.find_trim("physical", omega_m=np.inf), V, "omega_m"),
        (lambda: gtsctl.find_trim("physical", friction=3), T, "friction"),
        (lambda: gtsctl.find_trim("physical", q_guess="0"), T, "q_guess"),
        (lambda: gtsctl.find_trim("physical", tol=0.0), V, "tol"),
        (lambda: gtsctl.find_trim("physical", root_method=1), T, "root_method"),
    ],
    "linearize": [
        (lambda: gtsctl.linearize(3, [0, 0, 0, 1]), T, "plant"),
        (lambda: gtsctl.linearize("smooth", "0,0,0,1"), T, "x"),
        (lambda: gtsctl.linearize("smooth", [0, 0, 0]), V, "x"),
        (lambda: gtsctl.linearize("smooth", [0, 0, 0, 1], "0"), T, "tau"),
        (lambda: gtsctl.linearize("smooth", [0, 0, 0, 1], 0.0, params="x"), T, "params"),
        (lambda: gtsctl.linearize("smooth", [0, 0, 0, 1], jacobian=2), T, "jacobian"),
        (lambda: gtsctl.linearize("smooth", [0, 0, 0, 1], method="numeric"), T, "jacobian"),  # the old keyword
        (lambda: gtsctl.linearize("smooth", [0, 0, 0, 1], jacobian="exact"), V, "jacobian"),
        (lambda: gtsctl.linearize("smooth", [0, 0, 0, 1], band="1e-6"), T, "band"),
        (lambda: gtsctl.linearize("smooth", [0, 0, 0, 1], band=0.0), V, "band"),
    ],
    "DeadZoneDF": [
        (lambda: gtsctl.DeadZoneDF("1", 0.1), T, "k"),
        (lambda: gtsctl.DeadZoneDF(True, 0.1), T, "k"),
        (lambda: gtsctl.DeadZoneDF(1.0, -0.1), V, "alpha"),
        (lambda: gtsctl.DeadZoneDF(1.0, 0.1).describing_function("0.5"), T, "amplitude A"),
        (lambda: gtsctl.DeadZoneDF(1.0, 0.1).describing_function(-0.5), V, "amplitude A"),
    ],
    "AsymmetricDeadZoneDF": [
        (lambda: gtsctl.AsymmetricDeadZoneDF(None, 1, 0.1, 0.1), T, "k_r"),
        (lambda: gtsctl.AsymmetricDeadZoneDF(1, 1, 0.1, 0.1, bias="0"), T, "bias"),
        (lambda: gtsctl.AsymmetricDeadZoneDF(1, 0, 0.1, 0.1), V, "k_l"),
    ],
    "other describing functions": [
        (lambda: dfm.FrictionBacklashDF(1.0, "0.1"), T, "alpha"),
        (lambda: dfm.FrictionBacklashDF(0.1), T, "FrictionBacklashDF(k, alpha)"),  # the old (alpha, k=1): the new form
        (lambda: dfm.CoulombFrictionDF(-1.0), V, "F_c"),
        (lambda: dfm.StribeckFrictionDF(0.5, 1.5, 0.1, "0.4"), T, "v_s"),
        (lambda: dfm.TwoLineFrictionDF("1.5", -0.2, 0.5, 0.1), T, "a1"),
    ],
    "harmonic_balance": [
        (lambda: harmonic_balance("G", gtsctl.DeadZoneDF(1, 0.1), [0.2, 1.0]), T, "G"),
        (lambda: harmonic_balance(_G(), 1.0, [0.2, 1.0]), T, "F"),
        (lambda: harmonic_balance(_G(), gtsctl.DeadZoneDF(1, 0.1), "0.2 1.0"), T, "amplitudes"),
        (lambda: harmonic_balance(_G(), gtsctl.DeadZoneDF(1, 0.1), [1.0, 0.2]), V, "amplitudes"),
        (lambda: harmonic_balance(_G(), gtsctl.DeadZoneDF(1, 0.1), [0.2, 1.0], omegas=["a", "b"]), T, "omegas"),
        (lambda: harmonic_balance(_G(), gtsctl.DeadZoneDF(1, 0.1), [0.2, 1.0], tol=-1.0), V, "tol"),
        (lambda: harmonic_balance(_G(), gtsctl.DeadZoneDF(1, 0.1), [0.2, 1.0], integrator="yes"), T,
         "integrator"),
    ],
    "predict_pid_loop": [
        (lambda: gtsctl.predict_pid_loop("loop"), T, "loop"),
        (lambda: gtsctl.predict_pid_loop(_loop(), amplitudes="0.1"), T, "amplitudes"),
        (lambda: gtsctl.predict_pid_loop(_loop(), omegas=[0.0, 1.0]), V, "omegas"),
    ],
    "simulate_pid_loop": [
        (lambda: gtsctl.simulate_pid_loop(None), T, "loop"),
        (lambda: gtsctl.simulate_pid_loop(_loop(), t_final="10"), T, "t_final"),
        (lambda: gtsctl.simulate_pid_loop(_loop(), t_final=0.0), V, "t_final"),
        (lambda: gtsctl.simulate_pid_loop(_loop(), x0="0,0,0,0"), T, "x0"),
        (lambda: gtsctl.simulate_pid_loop(_loop(), x0=[0, 0]), V, "x0"),
        (lambda: gtsctl.simulate_pid_loop(_loop(), max_nfev=1e6), T, "max_nfev"),
        (lambda: gtsctl.simulate_pid_loop(_loop(), rtol="1e-8"), T, "rtol"),
    ],
    "run_sweep": [
        (lambda: run_sweep(3), T, "spec"),
        (lambda: run_sweep(SPEC, workers="2"), T, "workers"),
        (lambda: run_sweep(SPEC, workers=0), V, "workers"),
        (lambda: run_sweep(SPEC, out=3), T, "out"),
        (lambda: run_sweep(SPEC, resume="no"), T, "resume"),
        (lambda: run_sweep(SPEC, chunk_size=1.5), T, "chunk_size"),
    ],
}


@pytest.mark.parametrize("entry, index", [(entry, i) for entry, rows in CASES.items() for i in range(len(rows))],
                         ids=lambda v: str(v))
def test_entry_point_refuses(entry, index):
    call, expected, argument = CASES[entry][index]
    with pytest.raises(GtsctlInputError) as info:
        call()
    exc = info.value
    assert type(exc) is expected, f"{entry} row {index}: {type(exc).__name__} ({exc}), expected {expected.__name__}"
    assert isinstance(exc, TypeError if expected is T else ValueError)
    message = str(exc)
    assert "\n" not in message, message
    assert argument in message, f"{entry} row {index}: message {message!r} does not name {argument!r}"


def test_type_error_is_both_a_type_error_and_an_input_error():
    """The CLI maps GtsctlInputError to exit 2; a GtsctlTypeError keeps that mapping."""
    assert issubclass(GtsctlTypeError, TypeError) and issubclass(GtsctlTypeError, GtsctlInputError)
    assert issubclass(GtsctlInputError, ValueError) and not issubclass(GtsctlInputError, TypeError)


def test_numpy_scalars_are_accepted_at_the_entry_points():
    """numpy scalars are numbers everywhere (the other half of the type checks)."""
    assert gtsctl.DeadZoneDF(np.float32(1.0), np.float64(0.1)).k == 1.0
    assert gtsctl.FastClosedLoop(tau_max=np.float64(5.0)).tau_max == 5.0
    assert gtsctl.PIDGains(np.int64(1), np.float32(0.25), 0).ki == 0.25
    trim = gtsctl.find_trim("physical", omega_m=np.float64(1.0))
    assert abs(trim.tau - (0.1 + 0.12 / 25)) < 1e-9  # c_m + c_l/k_g^2 at 1 rad/s (hand)
