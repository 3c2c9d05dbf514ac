"""The knife edge of the FL law: its friction compensation a_i sign(omega_m) at omega_m = 0.

On the physical plant with Stribeck friction (exact stiction) that one convention decides
whether the motor sticks.  The two outcomes side by side, on the paper scenario; each on both
back ends of the engine (the scipy back end, DOP853, is the independent implementation:
agreement within 1e-7, the bound of tests/test_engine_agreement.py).
"""

import numpy as np
import pytest

from gtsctl.errors import GtsctlInputError
from gtsctl.models.dynamics import MODE_STUCK
from gtsctl.params import TABLE1
from gtsctl.simulation.events import fl_feedback, simulate_events
from gtsctl.simulation.fastpath import FastClosedLoop

pytest.importorskip("numba")

X0, R = [2.0, 0.5, 10.0, 1.0], 2.0  # Sec. 5 of the paper


def _run(sign_at_rest, **kw):
    law = fl_feedback(-3.0, R, sign_at_rest=sign_at_rest, params=TABLE1)
    return simulate_events("physical", law, X0, 10.0, params=TABLE1, friction="stribeck", t_eval=11, **kw)


@pytest.fixture(scope="module")
def outcomes():
    return {conv: (_run(conv, method="RK45", backend="numba"), _run(conv, method="DOP853", backend="scipy"))
            for conv in ("zero", "torque")}


def test_sign_zero_at_rest_lets_the_motor_stick(outcomes):
    # 'zero' (default): at omega_m = 0 the law adds no compensation; the motor sticks at the
    # first omega_m = 0 (|A| <= F_s) and never breaks away: held exactly (omega_m == 0, mode
    # STUCK) while the load, coupled through the gap, ends more than 0.1 rad past r (0.143)
    fast, ref = outcomes["zero"]
    for res in (fast, ref):
        assert res.ok and res.mode[-1] & MODE_STUCK and res.x[3, -1] == 0.0
        assert res.x[0, -1] - R > 0.1
        assert "breakaway (|A| = F_s)" not in res.guard_counts()
    np.testing.assert_allclose(fast.x[:, -1], ref.x[:, -1], rtol=0, atol=1e-7)


def test_sign_of_the_commanded_torque_breaks_the_motor_loose(outcomes):
    # 'torque': at rest the law compensates a1 in the direction it commands; the motor breaks
    # away and the load ends within 1e-3 rad of r (measured 2.2e-4), not stuck
    fast, ref = outcomes["torque"]
    for res in (fast, ref):
        assert res.ok and not res.mode[-1] & MODE_STUCK
        assert res.guard_counts().get("breakaway (|A| = F_s)", 0) >= 1
        assert abs(res.x[0, -1] - R) < 1e-3
    assert [e.guard for e in fast.events] == [e.guard for e in ref.events]
    np.testing.assert_allclose(fast.x[:, -1], ref.x[:, -1], rtol=0, atol=1e-7)


def test_fast_closed_loop_has_the_same_option(outcomes):
    t = np.linspace(0.0, 10.0, 11)
    for conv in ("zero", "torque"):
        res = FastClosedLoop(plant="physical", friction="stribeck", sign_at_rest=conv).simulate(t_eval=t)
        np.testing.assert_array_equal(res.x, outcomes[conv][0].x)  # the same engine call
    with pytest.raises(GtsctlInputError, match="sign_at_rest = 'torque' needs engine='events'"):
        FastClosedLoop(plant="physical", friction="stribeck", sign_at_rest="torque").simulate(t_eval=t, engine="ivp")
    with pytest.raises(GtsctlInputError, match="sign_at_rest = 'up'"):
        fl_feedback(sign_at_rest="up")
    with pytest.raises(GtsctlInputError, match="sign_at_rest = 'up'"):
        FastClosedLoop(sign_at_rest="up")


def test_python_callable_law_uses_the_same_convention(outcomes):
    # the FLFeedback called as tau(t, x) at omega_m = 0 follows its sign_at_rest: 'torque'
    # equals the law at omega_m = +-1e-300 on the side of the uncompensated torque (hand:
    # the convention's definition); 'zero' equals the law at omega_m = 0 (sign(0) = 0)
    x = [2.0, 0.0, 2.0 * TABLE1.k_g, 0.0]
    zero = fl_feedback(-3.0, R, params=TABLE1)
    torque = fl_feedback(-3.0, R, sign_at_rest="torque", params=TABLE1)
    tau0 = zero(0.0, x)
    assert torque(0.0, x) == zero(0.0, [x[0], x[1], x[2], np.copysign(1e-300, tau0)])
    assert torque(0.0, x) != tau0  # the compensation a1 / (Lg Lf^3 h ...) is not zero
