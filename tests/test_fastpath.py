"""Tests of gtsctl.simulation.fastpath: agreement with python-control, the closed form, the kernels, errors.

Since issue 18 item 4 ``engine='ivp'`` is a one-mode declaration without guards on the event
engine (gtsctl.simulation.hybrid.state_decided); the tests of the retired loop's own compiled
copies (``compile_kernels().rhs`` / ``.outputs`` against the Python kernels, the cache hash of
``compile._graph_hash``) became the checks below on the engine's compiled outputs and on
``kernel_cache.graph_key`` of the engine's graph walk.
"""

import math
import re
import sys

import control as ct
import numpy as np
import pytest
import scipy.linalg

from gtsctl.models import backlash

from gtsctl.simulation import compile, fastpath, kernel_cache
from gtsctl.simulation.hybrid import compiled
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.simulation.fastpath import FastClosedLoop, LoopConfig
from gtsctl.models.scenario import PAPER_REFERENCE as PAPER_R
from gtsctl.models.scenario import PAPER_X0
from gtsctl.models.fl_law import fl_transform
from gtsctl.params import TABLE1
from gtsctl.models.registry import OUTPUT_NAMES, STATE_NAMES

T_PAPER = np.linspace(0.0, 10.0, 1001)
RTOL, ATOL = 1e-8, 1e-10  # the tolerance, on both sides


@pytest.fixture(scope="module")
def kernels():
    pytest.importorskip("numba")
    from gtsctl.simulation.hybrid.state_decided import STATE_DECIDED

    return compiled.compile_model(STATE_DECIDED)


# --------------------------------------------------------------------------------------
# agreement with control.input_output_response (the independent path: python-control +
# scipy RK45 on the interconnected nlsys)
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("plant", ["smooth", "hybrid4", "physical"])
def test_agrees_with_input_output_response(kernels, plant):
    loop = FastClosedLoop(plant=plant)
    resp = ct.input_output_response(loop.system(), T_PAPER, PAPER_R, PAPER_X0,
                                    solve_ivp_kwargs={"rtol": RTOL, "atol": ATOL})
    # the state-decided integration, as input_output_response (the event-exact default
    # differs on hybrid4 by the impact reset: tests/test_engine_agreement.py)
    res = loop.simulate(PAPER_X0, PAPER_R, t_eval=T_PAPER, rtol=RTOL, atol=ATOL, engine="ivp")
    labels = list(resp.output_labels)
    # requirement of issue 4: max |d theta_l| <= 1e-6 rad on the paper's scenario
    assert np.max(np.abs(res.theta_l - resp.outputs[labels.index("theta_l")])) <= 1e-6
    # the torques agree too (same law, same states): 1e-4 N m on torques of O(1..10) N m
    assert np.max(np.abs(res.tau - resp.outputs[labels.index("tau")])) <= 1e-4
    # the mode is the same state-decided logic as the nlsys: equal except at most at a
    # few points sitting within rounding of a switching surface
    assert np.mean(res.outputs["mode"] == resp.outputs[labels.index("mode")]) >= 0.995


def test_smooth_loop_matches_linear_closed_form(kernels):
    """On the smooth plant the FL law is exact: z = T(x) obeys z' = (A - b k) z + b M r.

    The closed form is exp of the augmented matrix [[A - b k, b M r], [0, 0]] (exact for a
    constant r), from z(0) = T(x0).  Integration error at rtol 1e-10 stays ~1e-11 rad; we
    allow 1e-8 rad.
    """
    loop = FastClosedLoop()
    z0 = np.array(fl_transform(np.array(PAPER_X0), TABLE1.vector()), dtype=float)
    A = np.diag(np.ones(3), 1)
    A[3, :] -= loop.design.k
    b = np.zeros(4)
    b[3] = loop.design.M * PAPER_R
    t = np.linspace(0.0, 10.0, 101)
    exact = []
    for tk in t:
        aug = np.zeros((5, 5))
        aug[:4, :4] = A * tk
        aug[:4, 4] = b * tk
        E = scipy.linalg.expm(aug)
        exact.append(E[:4, :4] @ z0 + E[:4, 4])
    exact = np.array(exact).T
    res = loop.simulate(t_eval=t, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(res.theta_l - exact[0])) <= 1e-8
    assert np.max(np.abs(res.outputs["z3"] - exact[2])) <= 1e-7  # theta_l'' [rad/s^2]
    # and theta_l settles at r = 2 (unit dc gain, eq. 30)
    assert abs(res.theta_l[-1] - PAPER_R) <= 1e-6


def test_agrees_with_hand_written_reference(kernels):
    """The compiled shared kernels vs the equations typed out by hand in gtsctl.simulation.bench.

    Same integrator loop, so the trajectories differ only by rounding: 1e-11 rad.
    """
    from gtsctl.simulation.bench import reference_kernels

    ref = reference_kernels()
    loop = FastClosedLoop()
    p = TABLE1.vector()
    Y, out, status = ref.simulate(np.array(PAPER_X0), T_PAPER, p, loop.config(PAPER_R), RTOL, ATOL, 10**6)
    assert status == 0
    res = loop.simulate(t_eval=T_PAPER, rtol=RTOL, atol=ATOL, engine="ivp")  # the reference's integrator loop
    assert np.max(np.abs(res.x - Y)) <= 1e-11
    assert np.max(np.abs(res.tau - out[0])) <= 1e-9  # N m


# --------------------------------------------------------------------------------------
# one source of truth: the compiled copies compute what the Python kernels compute
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("plant,friction", [("smooth", "viscous"), ("hybrid4", "viscous"), ("physical", "viscous"),
                                            ("physical", "stribeck"), ("physical", "two-line")])
def test_compiled_outputs_equal_python_kernels(kernels, plant, friction, params):
    """The compiled engine's output rows at the states it returns are the Python kernel's
    (closed_loop_outputs, the function python-control's systems call) at those states."""
    loop = FastClosedLoop(plant=plant, friction=friction, tau_max=50.0, params=params)
    c, p = loop.config(1.5), params.vector()
    res = loop.simulate(x0=(2.0, 0.5, 10.0, 0.0), r=1.5, t_eval=np.linspace(0.0, 2.0, 201), engine="ivp")
    assert res.backend == "numba"
    want = np.array([fastpath.closed_loop_outputs(tuple(res.x[:, k]), p, p, c) for k in range(res.t.size)]).T
    got = np.array([res.outputs[name] for name in fastpath.OUTPUT_NAMES], dtype=float)
    # same operations in the same order; LLVM may contract a*b+c: relative 1e-12
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_call_graph_covers_the_kernels():
    graph = {f"{f.__module__}.{f.__name__}" for f in compiled._graph([fastpath.closed_loop_rhs], {})}
    for name in ["gtsctl.models.dynamics.smooth_rhs", "gtsctl.models.dynamics.hybrid4_rhs", "gtsctl.models.dynamics.physical_rhs",
                 "gtsctl.models.fl_law.fl_torque", "gtsctl.models.fl_law.smooth_fl_terms", "gtsctl.models.backlash.smooth_dead_zone",
                 "gtsctl.models.backlash.softplus", "gtsctl.models.friction.stribeck_friction", "gtsctl.models.friction.two_line_friction"]:
        assert name in graph


def test_cache_name_changes_when_a_called_kernel_changes(monkeypatch):
    """A stale numba cache must never run old equations: the key covers the call graph."""
    def key(fn):
        return kernel_cache.graph_key(compiled._graph([fn], {}))

    before = key(fastpath.closed_loop_rhs)
    assert before == key(fastpath.closed_loop_rhs)  # deterministic

    def other_softplus(u):
        return np.maximum(u, 0.0) + np.log1p(np.exp(-np.abs(u))) + 0.0

    monkeypatch.setattr(backlash.softplus, "__code__", other_softplus.__code__)
    assert key(fastpath.closed_loop_rhs) != before


def test_scalar_where_shim_selects():
    assert compile.scalar_where(True, 1.0, 2.0) == 1.0
    assert compile.scalar_where(False, 1.0, 2.0) == 2.0


# --------------------------------------------------------------------------------------
# fallbacks: no numba, no writable cache
# --------------------------------------------------------------------------------------
def test_fallback_without_numba(monkeypatch, kernels):
    t = np.linspace(0.0, 2.0, 21)
    fast = FastClosedLoop().simulate(t_eval=t)
    monkeypatch.setitem(sys.modules, "numba", None)  # "import numba" now raises ImportError
    monkeypatch.setattr(compile, "_NO_NUMBA", False)
    assert not fastpath.numba_available()
    with pytest.warns(UserWarning, match="numba is not installed.*fall back to scipy"):
        slow = FastClosedLoop().simulate(t_eval=t)
    assert slow.backend == "scipy"
    # same method (RK45, same step control) on the same kernels: equal up to rounding
    assert np.max(np.abs(slow.x - fast.x)) <= 1e-10
    with pytest.raises(GtsctlInputError, match="numba is not installed"):
        FastClosedLoop().simulate(t_eval=t, backend="numba")


def test_read_only_cache_falls_back_to_no_cache():
    calls = []

    class FakeNumba:
        @staticmethod
        def njit(**kw):
            calls.append(kw)
            if kw.get("cache"):
                raise RuntimeError("cannot cache function 'f': no locator available for file '/ro/f.py'")
            return lambda fn: ("compiled", fn)

    def f(x):
        return x

    with pytest.warns(RuntimeWarning, match="numba cache disabled.*NUMBA_CACHE_DIR"):
        out = compile.njit_copy(FakeNumba, f, cache=True)
    assert out == ("compiled", f)
    assert [c["cache"] for c in calls] == [True, False]


def test_explicit_scipy_backend_is_the_scipy_engine(kernels):
    # plumbing, not an agreement test: backend='scipy' runs the engine's scipy back end (RK45 at the
    # loop's tolerances), bit for bit.  numba against scipy is tested once, for every plant, in
    # tests/test_engine_agreement.py (test_same_integrator_on_both_back_ends; fast path = compiled
    # engine there too)
    from gtsctl.simulation.events import fl_feedback, simulate_events

    t = np.linspace(0.0, 1.0, 11)
    b = FastClosedLoop(plant="hybrid4").simulate(t_eval=t, backend="scipy")
    ref = simulate_events("hybrid4", fl_feedback(-3, PAPER_R, params=TABLE1), PAPER_X0, 1.0, params=TABLE1, method="RK45",
                          backend="scipy", t_eval=t, rtol=b.stats["rtol"], atol=b.stats["atol"])
    assert b.backend == "scipy" == ref.backend
    np.testing.assert_array_equal(b.x, ref.x)
    assert b.switch_count == ref.switch_count > 0


# --------------------------------------------------------------------------------------
# numerical trouble is reported, never returned
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("backend", ["numba", "scipy"])
def test_singular_fl_law_raises(kernels, backend):
    # rho = 1e7: Ts'(q) = k_r s1 + k_l s2 ~ e^{-rho k_r alpha_r} = e^{-3000} underflows to 0
    # in the gap (q0 = 10 - 5*2 = 0), so Lg Lf^3 h = 0 and, without a limit, tau is NaN.
    loop = FastClosedLoop(params=TABLE1.replace(rho=1e7))
    with pytest.raises(GtsctlNumericalError, match="non-finite.*singular"):
        loop.simulate(t_eval=np.linspace(0.0, 1.0, 11), backend=backend)


@pytest.mark.parametrize("backend", ["numba", "scipy"])
def test_too_many_steps_raises(kernels, backend):
    with pytest.raises(GtsctlNumericalError, match=r"max_nfev=62 \(10 steps\)"):
        FastClosedLoop().simulate(max_nfev=62, backend=backend)  # (62 - 2) // 6 = 10 RK45 step attempts


def test_step_size_underflow_raises(kernels):
    # at t ~ 1e15 s one ulp is 0.125 s, so 10 ulp exceeds the step rtol 1e-10 needs
    with pytest.raises(GtsctlNumericalError, match="step size underflowed.*10 ulp"):
        FastClosedLoop().simulate(t_eval=np.linspace(1e15, 1e15 + 10.0, 11))
    with pytest.raises(GtsctlNumericalError, match="scipy solve_ivp gave up"):
        FastClosedLoop().simulate(t_eval=np.linspace(1e15, 1e15 + 10.0, 11), backend="scipy")


@pytest.mark.parametrize("backend", ["numba", "scipy"])
def test_an_x0_beyond_the_state_limit_is_bad_input(kernels, backend):
    # issue 21: the verdict of simulate() (exit 2), not a numerical failure of the run
    with pytest.raises(GtsctlInputError, match=r"beyond the state limit 1e\+08"):
        FastClosedLoop().simulate(x0=(1e308, 0.0, -1e308, 0.0), t_eval=np.linspace(0.0, 1.0, 5), backend=backend)


# k_r = k_l = 1e300 with J_m = J_l = 1e300: the contact period 2 pi/sqrt(k (1/J_m + k_g^2/J_l)) = 2 pi/sqrt(26)
# = 1.23 s (hand) is resolvable, but k_r**2 in Ts''(q) (eq. 12, the FL law's z4 derivative) overflows at t = 0
OVERFLOWING = TABLE1.replace(k_r=1e300, k_l=1e300, J_m=1e300, J_l=1e300)


@pytest.mark.parametrize("engine", ["events", "ivp"])
@pytest.mark.parametrize("backend", ["numba", "scipy"])
def test_overflowing_state_raises(kernels, backend, engine):
    # issue 21: the scipy back end (engines 'ivp' and 'events') raised a raw OverflowError (Python's float **
    # raises where numba gives inf); now the numba path's one line on both back ends.  x0 inside the state limit.
    with pytest.raises(GtsctlNumericalError, match="non-finite at t = 0 s") as info:
        FastClosedLoop(params=OVERFLOWING).simulate(x0=(0.0, 0.0, 1e8, 0.0), t_eval=np.linspace(0.0, 1.0, 5),
                                                    backend=backend, engine=engine)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("engine", ["events", "ivp"])
@pytest.mark.parametrize("plant", ["smooth", "hybrid4", "physical"])
def test_an_unresolvable_stiffness_is_named_before_the_run(plant, engine):
    # issue 21: k_r = 1e12, J_m = 1e-12 ran into max_steps ("the loop may be chattering") or an underflowed
    # step.  Contact period 2 pi/sqrt(1e12 (1e12 + 50)) = 6.28e-12 s (hand) < 1e-9 of t_final = 10 s
    # (trouble.RESOLVABLE_PERIOD): refused before the run, naming the stiffness (hybrid4's contact is rigid: the
    # FL law's design model is the stiff one); k_r = 1e300 (an overflow of the period) as well.
    for prm, period in ((TABLE1.replace(k_r=1e12, J_m=1e-12), "6.28e-12 s"), (TABLE1.replace(k_r=1e300), "")):
        with pytest.raises(GtsctlNumericalError, match=re.escape(f"mesh stiffness k_r = {prm.k_r:g}") + ".*period of " + re.escape(period)) as info:
            FastClosedLoop(plant, params=prm).simulate(engine=engine)
        assert "chattering" not in str(info.value)
        assert ("design model" in str(info.value)) == (plant == "hybrid4")


# --------------------------------------------------------------------------------------
# bad input: one line naming the value
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw,match", [
    ({"plant": "rigid"}, "plant = 'rigid'"),
    ({"friction": "dry"}, "friction = 'dry'"),
    ({"plant": "smooth", "friction": "stribeck"}, "physical plant only"),
    ({"tau_max": -1.0}, "tau_max = -1.0"),
    ({"tau_max": math.nan}, "tau_max = nan"),
    ({"v_stick": -1e-3}, "v_stick = -0.001"),
    ({"tau_max": "big"}, "tau_max = 'big'"),
    ({"params": {"J_l": 1}}, "params = "),
    ({"poles": [-1, -2]}, "poles"),
])
def test_bad_loop_options(kw, match):
    with pytest.raises(GtsctlInputError, match=match):
        FastClosedLoop(**kw)


@pytest.mark.parametrize("kw,match", [
    ({"x0": (1, 2, 3)}, "x0 = "),
    ({"x0": (1, 2, 3, math.inf)}, "non-finite"),
    ({"r": math.nan}, "r = nan"),
    ({"t_eval": [0.0, 1.0, 1.0]}, "strictly increasing"),
    ({"t_eval": [0.0]}, "at least 2"),
    ({"t_eval": [0.0, math.nan]}, "non-finite"),
    ({"rtol": 0.0}, "rtol = 0.0"),
    ({"atol": -1.0}, "atol = -1.0"),
    ({"max_nfev": 0}, "max_nfev = 0"),
    ({"backend": "gpu"}, "backend = 'gpu'"),
])
def test_bad_simulate_arguments(kw, match):
    with pytest.raises(GtsctlInputError, match=match) as info:
        FastClosedLoop().simulate(**kw)
    assert "\n" not in str(info.value)


# --------------------------------------------------------------------------------------
# result object, design mismatch, config
# --------------------------------------------------------------------------------------
def test_result_object(kernels):
    res = FastClosedLoop().simulate(t_eval=np.linspace(0.0, 1.0, 11))
    assert res.x.shape == (4, 11) and res.t.shape == (11,)
    assert res.output_labels == list(STATE_NAMES) + list(OUTPUT_NAMES)
    assert res.mode.dtype.kind == "i" and set(np.unique(res.outputs["mode"])) <= {0, 1, 2, 3, 4, 5, 6, 7}
    assert res.stats["n_accepted"] > 0 and res.nfev >= 6 * res.stats["n_accepted"]
    assert "numba" in repr(res)
    cplt = res.plot()
    assert cplt.axes.shape == (3, 1)
    np.testing.assert_array_equal(cplt.lines[1, 0][0].get_ydata(), res.tau)


def test_system_only_for_the_default_stick_band():
    with pytest.raises(GtsctlInputError, match="v_stick = 0.001"):
        FastClosedLoop(plant="physical", friction="stribeck", v_stick=1e-3).system()


def test_config_carries_the_design():
    loop = FastClosedLoop(poles=-3)
    c = loop.config(2.0)
    assert isinstance(c, LoopConfig)
    # eq. 31: poles -3 -> k = [81, 108, 54, 12], M = 81 (hand: (s + 3)^4 coefficients)
    assert (c.k1, c.k2, c.k3, c.k4, c.M) == (81.0, 108.0, 54.0, 12.0, 81.0)
    assert c.plant == fastpath.PLANT_SMOOTH and c.r == 2.0


def test_design_mismatch_is_the_python_control_one(kernels):
    """Controller designed on Table 1, plant with a heavier load: same as build_closed_loop."""
    plant = TABLE1.replace(J_l=0.6)
    loop = FastClosedLoop(params=plant, design_params=TABLE1)
    t = np.linspace(0.0, 3.0, 31)
    resp = ct.input_output_response(loop.system(), t, PAPER_R, PAPER_X0, solve_ivp_kwargs={"rtol": RTOL, "atol": ATOL})
    res = loop.simulate(t_eval=t, rtol=RTOL, atol=ATOL)
    assert np.max(np.abs(res.theta_l - resp.outputs[0])) <= 1e-6  # the 1e-6 rad
    # and the mismatch matters: it differs from the matched loop by far more than that
    matched = FastClosedLoop(params=plant).simulate(t_eval=t, rtol=RTOL, atol=ATOL)
    assert np.max(np.abs(matched.theta_l - res.theta_l)) > 1e-3


@pytest.mark.slow
def test_fresh_process_uses_the_disk_cache(tmp_path):
    """Cold start compiles (cache misses); a second fresh process compiles nothing."""
    pytest.importorskip("numba")
    from gtsctl.simulation.bench import _measure_startup

    out = _measure_startup(str(tmp_path))
    assert out["cold"]["cache_misses"] > 0
    assert out["cached"]["cache_misses"] == 0 and out["cached"]["cache_hits"] > 0
    for run in out.values():
        assert run["first_call_s"] > 0 and run["warm_call_s"] > 0
