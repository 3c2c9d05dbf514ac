"""Dead zone (eq. 2) and smooth dead zone Ts (eq. 12): hand values, bounds, derivatives."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gtsctl.models.backlash import (
    dead_zone,
    dead_zone_energy,
    dead_zone_slope,
    smooth_dead_zone,
    smooth_dead_zone_d1,
    smooth_dead_zone_d2,
)

# Table 1: k_r = 0.3, k_l = 0.2, alpha_r = 0.001, alpha_l = 0.002, rho = 20
K = (0.3, 0.2, 0.001, 0.002)


@pytest.mark.parametrize(
    "q, expected",
    [
        (0.011, 0.3 * 0.010),     # right flank: k_r (q - alpha_r), by hand
        (0.001, 0.0),             # right corner
        (0.0, 0.0),               # inside the gap
        (-0.002, 0.0),            # left corner
        (-0.012, 0.2 * -0.010),   # left flank: k_l (q + alpha_l), by hand
        (1.0, 0.3 * 0.999),
    ],
)
def test_dead_zone_hand_values(q, expected):
    assert dead_zone(q, *K) == pytest.approx(expected, abs=1e-15)


def test_dead_zone_vectorized():
    q = np.array([-0.012, 0.0, 0.011])
    np.testing.assert_allclose(dead_zone(q, *K), [-0.002, 0.0, 0.003], atol=1e-15)


def test_dead_zone_slope_one_sided_at_corners():
    # Hand: at q = alpha_r the right slope is k_r and the left one 0; at q = -alpha_l,
    # right 0 and left k_l.
    assert dead_zone_slope(0.001, *K, side=1.0) == 0.3
    assert dead_zone_slope(0.001, *K, side=-1.0) == 0.0
    assert dead_zone_slope(-0.002, *K, side=1.0) == 0.0
    assert dead_zone_slope(-0.002, *K, side=-1.0) == 0.2


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_dead_zone_slope_away_from_the_corners_is_the_same_from_both_sides(side):
    # Hand: on the right flank the slope is k_r = 0.3, on the left k_l = 0.2, in the gap 0,
    # whichever side it is taken from (found by mutation testing: no test looked there).
    assert dead_zone_slope(0.011, *K, side=side) == 0.3
    assert dead_zone_slope(-0.012, *K, side=side) == 0.2
    assert dead_zone_slope(0.0, *K, side=side) == 0.0


def test_dead_zone_slope_side_zero_is_the_left_slope():
    # The docstring's contract: side > 0 is the right slope, "otherwise" (0 included) the left.
    assert dead_zone_slope(0.001, *K, side=0.0) == 0.0
    assert dead_zone_slope(-0.002, *K, side=0.0) == 0.2


def test_dead_zone_energy_derivative_is_dead_zone(rng):
    # Independent: central finite differences of V; abs tol 1e-8 (h = 1e-6, V'' <= 0.3).
    q = rng.uniform(-0.05, 0.05, 50)
    h = 1e-6
    fd = (dead_zone_energy(q + h, *K) - dead_zone_energy(q - h, *K)) / (2 * h)
    np.testing.assert_allclose(fd, dead_zone(q, *K), atol=1e-8)


def test_ts_hand_values():
    rho = 20.0
    # Hand, eq. 12 at q = alpha_r: (ln 2 - ln(1 + e^{-rho k_l (alpha_r + alpha_l)}))/rho.
    expected = (math.log(2.0) - math.log(1.0 + math.exp(-rho * 0.2 * 0.003))) / rho
    assert smooth_dead_zone(0.001, *K, rho) == pytest.approx(expected, rel=1e-12)
    # Hand, q = -alpha_l: (ln(1 + e^{-rho k_r (alpha_r + alpha_l)}) - ln 2)/rho.
    expected = (math.log(1.0 + math.exp(-rho * 0.3 * 0.003)) - math.log(2.0)) / rho
    assert smooth_dead_zone(-0.002, *K, rho) == pytest.approx(expected, rel=1e-12)
    # Symmetric gap and slopes: Ts(0) = 0 exactly by symmetry.
    assert smooth_dead_zone(0.0, 0.3, 0.3, 0.002, 0.002, rho) == 0.0
    # Far on the right flank: Ts = Dead + O(e^-40) (hand: 0.3 * 9.999).
    assert smooth_dead_zone(10.0, *K, rho) == pytest.approx(0.3 * 9.999, rel=1e-12)


def test_ts_derivative_hand_value():
    # Hand: Ts'(0) = k_r / (1 + e^{rho k_r alpha_r}) + k_l / (1 + e^{rho k_l alpha_l}).
    rho = 20.0
    expected = 0.3 / (1 + math.exp(rho * 0.3 * 0.001)) + 0.2 / (1 + math.exp(rho * 0.2 * 0.002))
    assert smooth_dead_zone_d1(0.0, *K, rho) == pytest.approx(expected, rel=1e-12)


def test_ts_stable_at_extremes():
    # No overflow and no warning at q = +-1e3 with rho = 1e4 (issue 2, point 3).
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(over="raise", invalid="raise", divide="raise"):  # underflow to 0 is exact enough
            q = np.array([-1e3, 1e3])
            ts = smooth_dead_zone(q, *K, 1e4)
            d1 = smooth_dead_zone_d1(q, *K, 1e4)
            d2 = smooth_dead_zone_d2(q, *K, 1e4)
    # Hand: far on the flanks Ts = Dead exactly in float64 (the softplus remainder is e^-6e6).
    np.testing.assert_allclose(ts, dead_zone(q, *K), rtol=1e-15)
    np.testing.assert_array_equal(d1, [0.2, 0.3])
    np.testing.assert_array_equal(d2, [0.0, 0.0])


gaps = st.floats(0.0, 0.1)
slopes = st.floats(0.01, 10.0)
rhos = st.floats(0.1, 1e4)


@settings(max_examples=300, deadline=None)
@given(q=st.floats(-10.0, 10.0), k_r=slopes, k_l=slopes, a_r=gaps, a_l=gaps, rho=rhos)
def test_ts_within_ln2_over_rho_of_dead(q, k_r, k_l, a_r, a_l, rho):
    # Closed form: each softplus exceeds its max(.,0) by log1p(e^-|u|)/rho in (0, ln2/rho].
    err = abs(smooth_dead_zone(q, k_r, k_l, a_r, a_l, rho) - dead_zone(q, k_r, k_l, a_r, a_l))
    assert err <= math.log(2.0) / rho * (1 + 1e-12) + 1e-15 * (1 + abs(q) * (k_r + k_l))


@settings(max_examples=300, deadline=None)
@given(q=st.floats(-10.0, 10.0), k_r=slopes, k_l=slopes, a_r=gaps, a_l=gaps, rho=rhos)
def test_ts_strictly_increasing(q, k_r, k_l, a_r, a_l, rho):
    # Ts' = k_r s1 + k_l s2 with logistic s1, s2 in (0, 1): positive wherever it is
    # representable.  The smallest exact value is about min(k) e^{-rho k (a_r + a_l)};
    # below 1e-300 float64 underflows, so those draws only need Ts' >= 0.
    d1 = smooth_dead_zone_d1(q, k_r, k_l, a_r, a_l, rho)
    if rho * max(k_r, k_l) * (a_r + a_l + 0.0) < 600:
        assert d1 > 0.0
    else:
        assert d1 >= 0.0


def test_ts_converges_to_dead_as_rho_grows():
    q = np.linspace(-0.05, 0.05, 2001)
    errs = [np.max(np.abs(smooth_dead_zone(q, *K, rho) - dead_zone(q, *K))) for rho in (1e1, 1e2, 1e3, 1e4, 1e5)]
    # Closed form bound ln2/rho, and monotone decrease.
    for rho, e in zip((1e1, 1e2, 1e3, 1e4, 1e5), errs):
        assert e <= math.log(2.0) / rho
    assert all(b < a for a, b in zip(errs, errs[1:]))
    assert errs[-1] < 1e-5


@pytest.mark.parametrize("rho", [1.0, 20.0, 500.0])
def test_ts_derivatives_match_finite_differences(rho, rng):
    # Independent: central differences, h = 1e-6 (truncation ~ h^2 Ts''' ~ rho^2 k^3 h^2).
    q = rng.uniform(-0.05, 0.05, 200)
    h = 1e-6
    fd1 = (smooth_dead_zone(q + h, *K, rho) - smooth_dead_zone(q - h, *K, rho)) / (2 * h)
    fd2 = (smooth_dead_zone_d1(q + h, *K, rho) - smooth_dead_zone_d1(q - h, *K, rho)) / (2 * h)
    np.testing.assert_allclose(smooth_dead_zone_d1(q, *K, rho), fd1, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(smooth_dead_zone_d2(q, *K, rho), fd2, rtol=1e-5, atol=1e-7 * rho)
