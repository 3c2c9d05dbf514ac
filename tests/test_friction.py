"""Stribeck friction with stiction (eq. 3) and its two-line linearization (eqs. 4-7)."""

import math

import numpy as np
import pytest

from gtsctl.errors import GtsctlInputError
from gtsctl.models.friction import (
    stribeck_curve,
    stribeck_curve_d1,
    stribeck_friction,
    two_line_branch,
    two_line_friction,
)
from gtsctl.params import PAPER_TWO_LINE, TABLE1, two_line_from_stribeck

S = (TABLE1.F_c, TABLE1.F_s, TABLE1.F_v, TABLE1.v_s)


def test_stribeck_hand_values():
    F_c, F_s, F_v, v_s = 0.5, 1.5, 0.1, 0.4
    # Hand, eq. 3 with (F_s - F_c) (erratum E1): at v = v_s, 0.5 + 1.0/e + 0.04.
    assert stribeck_curve(0.4, F_c, F_s, F_v, v_s) == pytest.approx(0.5 + math.exp(-1) + 0.04, rel=1e-14)
    # Odd in v.
    assert stribeck_curve(-0.4, F_c, F_s, F_v, v_s) == pytest.approx(-(0.5 + math.exp(-1) + 0.04), rel=1e-14)
    # v -> 0+: the breakaway level F_s.
    assert stribeck_curve(1e-12, F_c, F_s, F_v, v_s) == pytest.approx(1.5, rel=1e-10)


def test_stiction_holds_until_breakaway():
    # While stuck (v = 0) friction balances the applied torque up to F_s = 1.5.
    assert stribeck_friction(0.0, 1.0, *S) == 1.0
    assert stribeck_friction(0.0, -1.2, *S) == -1.2
    assert stribeck_friction(0.0, 2.0, *S) == 1.5        # breakaway: F_s sign(applied)
    assert stribeck_friction(0.0, -2.0, *S) == -1.5
    # Sliding: the curve, whatever the applied torque.
    assert stribeck_friction(0.3, 0.0, *S) == stribeck_curve(0.3, *S)
    # Karnopp band: |v| <= v_stick counts as stuck.
    assert stribeck_friction(1e-7, 0.7, *S, v_stick=1e-6) == 0.7


def test_stribeck_derivative_matches_finite_differences(rng):
    # Independent: central differences, h = 1e-7; rel 1e-6, abs 1e-8 (round-off eps*F/h ~ 1e-9).
    v = rng.uniform(0.01, 3.0, 50) * rng.choice([-1, 1], 50)
    h = 1e-7
    fd = (stribeck_curve(v + h, *S) - stribeck_curve(v - h, *S)) / (2 * h)
    np.testing.assert_allclose(stribeck_curve_d1(v, *S), fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("v_max", [1.0, 2.0, 4.1])
def test_tangent_lines_meet_at_v_sw_and_touch_the_curve(v_max):
    lines = two_line_from_stribeck(*S, v_max=v_max)
    v_sw = lines.v_sw
    # Eq. 6: the lines meet at v_sw (hand: equal values there).
    assert lines.a1 + lines.b1 * v_sw == pytest.approx(lines.a2 + lines.b2 * v_sw, rel=1e-12)
    assert 0.0 < v_sw < v_max
    # d1 touches the curve at 0+ (value and slope); d2 at v_max. Independent: finite differences.
    h = 1e-7
    assert lines.a1 == pytest.approx(stribeck_curve(1e-15, *S), rel=1e-12)
    assert lines.b1 == pytest.approx((stribeck_curve(2 * h, *S) - stribeck_curve(h, *S)) / h, rel=1e-5)
    assert lines.a2 + lines.b2 * v_max == pytest.approx(stribeck_curve(v_max, *S), rel=1e-12)
    fd = (stribeck_curve(v_max + h, *S) - stribeck_curve(v_max - h, *S)) / (2 * h)
    assert lines.b2 == pytest.approx(fd, rel=1e-6)


def test_table1_stribeck_values_reproduce_the_paper_lines():
    # Erratum E2: our Stribeck values are chosen so that d1 is exact and d2 is the
    # asymptote; at v_max = 10 v_s the tangent d2 differs from it by (F_s-F_c) e^-10 (11) ~ 5e-4.
    lines = two_line_from_stribeck(*S, v_max=10 * TABLE1.v_s)
    assert lines.a1 == pytest.approx(PAPER_TWO_LINE.a1, abs=1e-12)
    assert lines.b1 == pytest.approx(PAPER_TWO_LINE.b1, abs=1e-12)
    assert lines.a2 == pytest.approx(PAPER_TWO_LINE.a2, abs=6e-4)
    assert lines.b2 == pytest.approx(PAPER_TWO_LINE.b2, abs=2e-4)
    assert PAPER_TWO_LINE.v_sw == pytest.approx(0.9433 / 2.3, rel=1e-12)


def test_two_line_friction_is_continuous_and_odd():
    p = PAPER_TWO_LINE
    v_sw = p.v_sw
    eps = 1e-9
    # Continuous at v_sw (the lines meet there, eq. 6); tolerance ~ slope * eps.
    assert two_line_friction(v_sw - eps, *p) == pytest.approx(two_line_friction(v_sw + eps, *p), abs=1e-8)
    v = np.linspace(-2, 2, 41)
    np.testing.assert_allclose(two_line_friction(-v, *p), -two_line_friction(v, *p), atol=1e-15)
    # Hand: at v = 1 (line d2) 0.5567 + 0.1; at v = 0.2 (line d1) 1.5 - 0.44.
    assert two_line_friction(1.0, *p) == pytest.approx(0.6567, rel=1e-14)
    assert two_line_friction(0.2, *p) == pytest.approx(1.06, rel=1e-14)
    np.testing.assert_array_equal(two_line_branch(np.array([0.1, -0.1, 0.5, -0.5]), *p), [1, 1, 2, 2])
    assert p(1.0) == two_line_friction(1.0, *p)


def test_bad_v_max_and_no_dip():
    with pytest.raises(GtsctlInputError, match="v_max"):
        two_line_from_stribeck(*S, v_max=-1.0)
    with pytest.raises(GtsctlInputError, match="F_s"):
        two_line_from_stribeck(1.5, 0.5, 0.1, 0.4, v_max=2.0)


def test_two_line_branch_at_the_switching_speed_is_line_1():
    """Eq. 7's rule: line d1 for |v| <= v_sw, the equality included (v_sw = 0.9433 / 2.3, Table 1)."""
    from gtsctl.models.friction import switching_speed, two_line_branch

    v_sw = switching_speed(1.5, -2.2, 0.5567, 0.1)
    assert two_line_branch(v_sw, 1.5, -2.2, 0.5567, 0.1) == 1
    assert two_line_branch(-v_sw, 1.5, -2.2, 0.5567, 0.1) == 1
    assert two_line_branch(np.nextafter(v_sw, 1.0), 1.5, -2.2, 0.5567, 0.1) == 2
