"""A stiff flank: the motor bounces on the tooth and never passes through it, on every back end.

The case (found on stop 27, present since the generic engine): the physical plant with
stiff flanks (k_r = k_l = 1e4 N m/rad, Table 1 otherwise), viscous friction, open loop
at tau = 0.6 N m from rest.  The motor closes the gap and bounces on the right flank ~300
times in 2 s (the undamped dead-zone spring of eq. 2 gives it back the impact energy less
the viscous losses).  Each bounce leaves contact at q = alpha_r; the free flight that
follows is smooth, so one RK step can span all of it.  The engine located the exit to
rounding, and when the state after it sat on the far side of the corner (q - alpha_r =
+1e-17) the gap mode's guard "q rises through alpha_r" never saw a sign change: the motor
went through the tooth in the gap mode (q up to 10 rad, theta_l(2) = 0.25 instead of
1.96 rad on scipy DOP853, 1.87 on the compiled RK45).  The engines now cross the fired
guard's own start level (``engine.level_after``).

References (not gtsctl's output):
- eq. 2 by hand: in every sample the mesh torque of its mode equals the dead zone of its q;
- the scipy back end at rtol 1e-12 / atol 1e-14 (DOP853, its own event location), which
  agrees with itself at rtol 1e-10 to 1e-8 in the final state (measured 1e-8 on omega_l).
"""

import importlib.util

import numpy as np
import pytest

from gtsctl.params import TABLE1
from gtsctl.simulation.events import simulate_events

STIFF = TABLE1.replace(k_r=1e4, k_l=1e4)
X0, TAU, T_FINAL = [0.0, 0.0, 0.0, 0.0], 0.6, 2.0
GRID = 4001


def _run(backend, rtol, atol):
    return simulate_events("physical", TAU, X0, T_FINAL, params=STIFF, friction="viscous", backend=backend,
                           rtol=rtol, atol=atol, t_eval=GRID)


def _dead_zone(q):
    """Eq. 2 by hand: k_r (q - alpha_r) past the right flank, k_l (q + alpha_l) past the left, 0 between."""
    p = STIFF
    return np.where(q > p.alpha_r, p.k_r * (q - p.alpha_r), np.where(q < -p.alpha_l, p.k_l * (q + p.alpha_l), 0.0))


@pytest.fixture(scope="module")
def reference():
    return _run("scipy", 1e-12, 1e-14)


BACKENDS = ["scipy"] + (["numba"] if importlib.util.find_spec("numba") else [])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("rtol, atol, bound", [(1e-10, 1e-12, 1e-8), (1e-6, 1e-9, 1e-5)])
def test_the_motor_never_passes_through_the_tooth(reference, backend, rtol, atol, bound):
    res = _run(backend, rtol, atol)
    assert res.ok, res.message
    q = np.asarray(res.q)
    # Each sample is in its own frozen mode: a gap mode past the corner gives T_mesh = 0 where
    # eq. 2 gives k (q - alpha); with the bug the gap mode went 0.66-10 rad past it.  What is
    # left is a graze (the engines see a guard at step ends only): near the end the contact
    # oscillation dips below the corner by 2e-8 to 1.5e-6 rad (measured, both back ends,
    # rtol 1e-10 to 1e-6) and back within one step.  Bound: the depth 100 x rtol, at least 1e-6 rad.
    depth = np.max(np.abs(np.asarray(res.T_mesh) - _dead_zone(q))) / STIFF.k_r
    assert depth < max(1e-6, 100 * rtol)
    assert q.max() < 2e-3  # the flank deflects by ~3e-4 rad under the bounce
    assert res.switch_count > 250  # the bounces: 289-319 on the back ends and tolerances here
    # the final angles against the converged reference; bounds: measured theta_l 2e-10 (rtol 1e-10)
    # and 1e-7 (rtol 1e-6), theta_m 10x those.  The velocities oscillate in contact at ~1000 rad/s
    # (a 1e-9 s shift is 1e-6 rad/s), and the bounce count differs near the end, where the motor
    # settles on the flank: omega_m within 1e4 x the angle bound (measured 7e-6 and 8e-4).
    assert abs(res.theta_l[-1] - reference.theta_l[-1]) < bound
    assert abs(res.theta_m[-1] - reference.theta_m[-1]) < 10 * bound
    assert abs(res.omega_m[-1] - reference.omega_m[-1]) < 1e4 * bound


def test_the_reference_is_converged(reference):
    looser = _run("scipy", 1e-10, 1e-12)  # measured: theta 2e-9, omega_m 7e-6
    assert abs(looser.theta_l[-1] - reference.theta_l[-1]) < 1e-8
    assert abs(looser.theta_m[-1] - reference.theta_m[-1]) < 1e-8
    assert abs(looser.omega_m[-1] - reference.omega_m[-1]) < 1e-4
