"""Analytic describing functions vs numerical ones (python-control's and our quadrature)."""

import math

import control as ct
import numpy as np
import pytest

from gtsctl.models.backlash import dead_zone
from gtsctl.limit_cycles.describing import (AsymmetricDeadZoneDF, CoulombFrictionDF, DeadZoneDF, FrictionBacklashDF,
                               StribeckFrictionDF, TwoLineFrictionDF, numeric_describing_function,
                               ramp_dual_input)
from gtsctl.errors import GtsctlInputError
from gtsctl.params import TABLE1
from gtsctl.models.friction import stribeck_curve, two_line_friction

# Tolerances: the midpoint rule with 20000 points has O(h^2) error at the kinks of a
# dead zone / relay (measured <= 1e-9 relative here); python-control's rectangle rule
# with num_points=4000 has ~1e-6 relative error at kinks.  The Stribeck closed form
# switches to an asymptotic series at A/v_s = 12 (relative error <= 2e-6 on N there).
RTOL_OURS = 1e-7
RTOL_CT = 2e-5


def test_dead_zone_is_the_plant_dead_zone(params, rng):
    F = AsymmetricDeadZoneDF.from_params(params)
    x = rng.uniform(-0.01, 0.01, 50)
    np.testing.assert_array_equal(F(x), dead_zone(x, params.k_r, params.k_l, params.alpha_r, params.alpha_l))


@pytest.mark.parametrize("A", [0.051, 0.06, 0.1, 0.3, 2.0])
def test_symmetric_dead_zone_closed_form_vs_python_control_numeric(A):
    F = DeadZoneDF(0.3, 0.05)
    analytic = F.describing_function(A)
    numeric = ct.describing_function(F, A, try_method=False, num_points=4000)
    np.testing.assert_allclose(numeric.real, analytic, rtol=RTOL_CT, atol=1e-12)
    assert abs(numeric.imag) < 1e-12  # a static single-valued map has a real DF
    # python-control with try_method=True must pick our closed form
    assert ct.describing_function(F, A) == pytest.approx(analytic, rel=1e-15)


def test_symmetric_dead_zone_limits():
    F = DeadZoneDF(0.3, 0.05)
    assert F.describing_function(0.05) == 0.0  # never leaves the gap
    # large A: N -> k (1 - 4 alpha/(pi A)) + O(A^-3) (series of f(x) = 4x/pi + ...)
    A = 500.0
    assert F.describing_function(A) == pytest.approx(0.3 * (1 - 4 * 0.05 / (math.pi * A)), rel=1e-9)


CASES_AB = [(0.1, 0.0), (0.003, 0.0005), (0.01, 0.004), (0.01, -0.02), (0.002, 0.1), (0.0008, 0.0), (0.02, -0.0011)]


@pytest.mark.parametrize("A, B", CASES_AB)
def test_asymmetric_dual_input_vs_quadrature(params, A, B):
    F = AsymmetricDeadZoneDF.from_params(params)  # k_r=0.3, k_l=0.2, alpha_r=0.001, alpha_l=0.002
    N_A, M_0 = F.dual_input(A, B)
    N_num, M_num = numeric_describing_function(F, A, B)
    np.testing.assert_allclose(N_num.real, N_A, rtol=RTOL_OURS, atol=1e-12)
    np.testing.assert_allclose(M_num, M_0, rtol=RTOL_OURS, atol=1e-12)
    # python-control's numeric DF of x -> Dead(B + x) is the first harmonic of the biased input
    N_ct = ct.describing_function(lambda x: F(B + x), A, num_points=4000, zero_check=False)
    np.testing.assert_allclose(N_ct.real, N_A, rtol=RTOL_CT, atol=1e-10)


def test_asymmetric_reduces_to_symmetric():
    A = np.array([0.06, 0.1, 1.0])
    sym = DeadZoneDF(0.3, 0.05)
    asym = AsymmetricDeadZoneDF(0.3, 0.3, 0.05, 0.05)
    for a in A:
        assert asym.first_harmonic_gain(a, 0.0) == pytest.approx(sym.describing_function(a), rel=1e-14)
        assert abs(asym.mean_output(a, 0.0)) < 1e-16


def test_ramp_dual_input_regions():
    # always active: the ramp is the identity shifted: gain 1, mean B - c (closed form)
    assert ramp_dual_input(1.0, 5.0, 0.5) == (1.0, 4.5)
    assert ramp_dual_input(1.0, -5.0, 0.5) == (0.0, 0.0)
    # half-wave rectifier (c = B): gain 1/2, mean A/pi (textbook)
    n, m = ramp_dual_input(2.0, 0.0, 0.0)
    assert n == pytest.approx(0.5, abs=1e-15) and m == pytest.approx(2.0 / math.pi, rel=1e-14)


def test_bias_for_mean_balances_the_mean(params):
    F = AsymmetricDeadZoneDF.from_params(params)
    for A in (0.0031, 0.01, 0.1):
        B = F.bias_for_mean(A, 0.0)
        assert abs(F.mean_output(A, B)) < 1e-15
        # the weaker left flank (k_l < k_r) and wider left gap pull the bias to the left
        assert B < 0
    assert F.bias_for_mean(0.001, 0.0) == pytest.approx(-0.0005)  # inside the gap: its midpoint
    assert F.mean_output(0.01, F.bias_for_mean(0.01, 0.002)) == pytest.approx(0.002, abs=1e-14)
    with pytest.raises(GtsctlInputError, match="bias B = 0.0"):
        F.bias_gain(0.01, 0.0)
    assert F.bias_gain(0.01, 0.004) == pytest.approx(F.mean_output(0.01, 0.004) / 0.004)


@pytest.mark.parametrize("A", [0.26, 0.3, 1.0, 5.0])
def test_friction_backlash_vs_numeric_and_python_control(A):
    F = FrictionBacklashDF(2.0, 0.25)
    analytic = F.describing_function(A)
    F.reset()
    numeric, _ = numeric_describing_function(F, A)
    np.testing.assert_allclose(numeric.real, analytic.real, rtol=1e-6)
    np.testing.assert_allclose(numeric.imag, analytic.imag, rtol=1e-6)
    # independent implementation: python-control's friction_backlash_nonlinearity(b = 2 alpha), gain 1
    ref = ct.friction_backlash_nonlinearity(0.5).describing_function(A)
    assert analytic == pytest.approx(2.0 * ref, rel=1e-14)
    assert analytic.imag < 0  # hysteresis lags


def test_friction_backlash_memory():
    F = FrictionBacklashDF(1.0, 0.5)
    assert [F(x) for x in (0.0, 0.4, 1.0, 0.8, 0.2, -0.5)] == pytest.approx([0.0, 0.0, 0.5, 0.5, 0.5, 0.0])


FRICTIONS = [
    (CoulombFrictionDF(0.5567, 0.1), lambda v: 0.5567 * np.sign(v) + 0.1 * v),
    (StribeckFrictionDF(0.5567, 1.5, 0.1, 0.41013), lambda v: stribeck_curve(v, 0.5567, 1.5, 0.1, 0.41013)),
    (TwoLineFrictionDF(1.5, -2.2, 0.5567, 0.1), lambda v: two_line_friction(v, 1.5, -2.2, 0.5567, 0.1)),
]


@pytest.mark.parametrize("k", range(len(FRICTIONS)))
@pytest.mark.parametrize("A", [0.01, 0.3, 0.41013, 0.5, 2.0, 4.92, 5.0, 10.0, 200.0])
def test_friction_dfs_vs_quadrature(k, A):
    F, ref_map = FRICTIONS[k]
    v = np.linspace(-3, 3, 13)
    np.testing.assert_allclose(F(v), ref_map(v), rtol=1e-15)  # __call__ is the model's map
    analytic = F.describing_function(A)
    numeric, mean = numeric_describing_function(F, A, num_points=200000)
    # the sign jump at v = 0 makes the midpoint rule O(h^2): 200000 points -> ~1e-10
    np.testing.assert_allclose(numeric.real, analytic, rtol=2e-6)
    assert abs(mean) < 1e-12 * (1 + abs(analytic) * A)


def test_coulomb_relay_closed_form():
    # ideal relay of height M: N = 4M/(pi A) (Astrom & Murray, FBS 2e, sec. 10.5)
    assert CoulombFrictionDF(2.0).describing_function(3.0) == pytest.approx(8.0 / (3.0 * math.pi), rel=1e-15)


def test_stribeck_reduces_to_coulomb_without_dip():
    # F_s = F_c: no Stribeck dip, so the DF is the Coulomb + viscous one exactly
    assert StribeckFrictionDF(0.5, 0.5, 0.1, 0.4).describing_function(0.7) == pytest.approx(
        CoulombFrictionDF(0.5, 0.1).describing_function(0.7), rel=1e-14)


def test_stribeck_series_switch_is_continuous():
    F = StribeckFrictionDF(0.5567, 1.5, 0.1, 0.41013)
    a = 12.0 * 0.41013
    lo, hi = F.describing_function(a * (1 - 1e-12)), F.describing_function(a * (1 + 1e-12))
    assert hi == pytest.approx(lo, rel=2e-6)  # documented error of the series at the switch


def test_bad_amplitude_is_rejected():
    with pytest.raises(GtsctlInputError, match="amplitude A = -1.0"):
        DeadZoneDF(0.3, 0.05).describing_function(-1.0)
    with pytest.raises(GtsctlInputError, match="k_r = -0.3"):
        AsymmetricDeadZoneDF(-0.3, 0.2, 0.001, 0.002)
    with pytest.raises(GtsctlInputError, match="v_sw"):
        TwoLineFrictionDF(0.5, -2.2, 1.5, 0.1)  # a1 < a2: the lines meet at v < 0


@pytest.mark.parametrize("F", [AsymmetricDeadZoneDF(0.3, 0.2, 0.001, 0.002), DeadZoneDF(1.0, 0.1), FrictionBacklashDF(1.0, 0.25),
                               CoulombFrictionDF(1.0), StribeckFrictionDF.from_params(TABLE1),
                               TwoLineFrictionDF(1.5, -2.2, 0.5567, 0.1)], ids=repr)
def test_describing_functions_take_arrays(F):
    """An array of amplitudes gives the array of the scalar values, shape kept (same code path)."""
    A = np.array([[0.05, 0.3], [1.0, 4.0]])
    got = F.describing_function(A)
    assert got.shape == A.shape
    want = np.array([[F.describing_function(float(a)) for a in row] for row in A])
    np.testing.assert_array_equal(got, want)


def test_amplitudes_inside_the_gap_name_the_gap():
    """A grid that never leaves the gap has no cycle to find; the message names the gap and the
    smallest useful amplitude (alpha = 0.25 for the backlash, (0.001 + 0.002)/2 for the dead zone)."""
    import control as ct

    from gtsctl.limit_cycles.harmonic_balance import harmonic_balance

    H = ct.tf([5], [1, 1, 0])
    with pytest.raises(GtsctlInputError, match=r"inside the gap .*A <= 0\.25; scan amplitudes above 0\.25"):
        harmonic_balance(H, FrictionBacklashDF(1.0, 0.25), np.linspace(0.01, 0.2, 10))
    with pytest.raises(GtsctlInputError, match=r"A <= 0\.0015"):
        harmonic_balance(H, AsymmetricDeadZoneDF(0.3, 0.2, 0.001, 0.002), np.linspace(1e-4, 1e-3, 10))
