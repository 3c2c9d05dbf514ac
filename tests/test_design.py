"""Tests of gtsctl.design.outer_loop: outer-loop gains k, M for the Brunovsky chain (eqs. 28-31).

Expected gains are hand-expanded characteristic polynomials prod(s - p_i); for the
companion matrix A - b k of the chain, det(sI - A + b k) = s^4 + k4 s^3 + k3 s^2 + k2 s + k1
(expansion along the last row; checked numerically by ``test_companion_identity``).
"""

import itertools
import os
import math
import warnings

import control as ct
import numpy as np
import pytest
from conftest import upstream_bug
from hypothesis import given, settings
from hypothesis import strategies as st

import gtsctl
from gtsctl.models.scenario import PAPER_POLES
from gtsctl.design.outer_loop import (CHECK_TOL, chain_matrices, charpoly_residual, design_outer_loop,
                           format_charpoly, normalize_poles)
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError

# --------------------------------------------------------------------------------------
# gains against hand-computed characteristic polynomials
# --------------------------------------------------------------------------------------
EPS = 1e-5

HAND_CASES = [
    # (poles, [k1, k2, k3, k4] = [c0, c1, c2, c3] of s^4 + c3 s^3 + c2 s^2 + c1 s + c0)
    # (s+3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81 (binomial; eq. 31 of the paper)
    (PAPER_POLES, [81.0, 108.0, 54.0, 12.0]),
    # (s+1)(s+2)(s+3)(s+4) = s^4 + 10 s^3 + 35 s^2 + 50 s + 24
    ((-1, -2, -3, -4), [24.0, 50.0, 35.0, 10.0]),
    # (s^2 + 4 s + 5)(s^2 + 10 s + 25) = s^4 + 14 s^3 + 70 s^2 + 150 s + 125
    ((-2 + 1j, -2 - 1j, -5, -5), [125.0, 150.0, 70.0, 14.0]),
    # (s^2 + 2 s + 2)^2 = s^4 + 4 s^3 + 8 s^2 + 8 s + 4  (a repeated complex pair)
    ((-1 + 1j, -1 - 1j, -1 + 1j, -1 - 1j), [4.0, 8.0, 8.0, 4.0]),
    # clustered: ((s+3)^2 - e^2)((s+3)^2 + e^2) = (s+3)^4 - e^4, e = 1e-5
    ((-3 + EPS, -3 - EPS, -3 + 1j * EPS, -3 - 1j * EPS), [81.0 - EPS**4, 108.0, 54.0, 12.0]),
    # clustered: ((s+3)^2 - e^2)((s+3)^2 - 4 e^2) = (s+3)^4 - 5 e^2 (s+3)^2 + 4 e^4
    ((-3 - EPS, -3 + EPS, -3 - 2 * EPS, -3 + 2 * EPS),
     [81.0 - 45 * EPS**2 + 4 * EPS**4, 108.0 - 30 * EPS**2, 54.0 - 5 * EPS**2, 12.0]),
    # widely spread: (s+100)(s+0.01)(s+1)^2 -> Vieta by hand:
    # c3 = 102.01, c2 = 100*0.01 + 100*2 + 0.01*2 + 1 = 202.02,
    # c1 = 100*0.01*2 + 100*1 + 0.01*1 = 102.01, c0 = 100*0.01*1 = 1
    ((-100, -0.01, -1, -1), [1.0, 102.01, 202.02, 102.01]),
]


@pytest.mark.parametrize("poles, k_hand", HAND_CASES)
def test_gains_match_hand_polynomial(poles, k_hand):
    d = design_outer_loop(poles)
    # tolerance: a few ulps of the largest coefficient (np.poly does 4 complex multiply-adds);
    # for the clustered cases the 1e-9..1e-10 deviations from (s+3)^4 are 1e4 x larger than this
    np.testing.assert_allclose(d.k, k_hand, rtol=0, atol=8 * np.finfo(float).eps * max(map(abs, k_hand)))
    assert d.M == d.k[0]  # eq. 30 for the companion form: M = k1 (exact, same float)
    np.testing.assert_array_equal(d.charpoly, np.r_[1.0, d.k[::-1]])
    assert d.check_residual <= CHECK_TOL


def test_paper_gains_exact():
    """Eq. 31 printed k = [81, 108, 54, 12], eq. 30 printed M = 81 (exact integers)."""
    d = design_outer_loop()
    assert d.k.tolist() == [81.0, 108.0, 54.0, 12.0]
    assert d.M == 81.0
    assert d.charpoly_text() == "s^4 + 12 s^3 + 54 s^2 + 108 s + 81"


def test_one_value_means_four_poles():
    for form in (-3, -3.0, [-3], np.array([-3.0]), (-3 + 0j,)):
        assert design_outer_loop(form).k.tolist() == [81.0, 108.0, 54.0, 12.0]


def test_companion_identity():
    """det(sI - A + b k) == s^4 + k4 s^3 + k3 s^2 + k2 s + k1 for arbitrary k (LU det vs polyval)."""
    A, b, _ = chain_matrices()
    k = np.array([2.5, -1.0, 7.0, 0.3])
    for s in (0.7, -2.0 + 1.5j, 10.0j):
        det = np.linalg.det(s * np.eye(4) - A + b @ k[None, :])
        ref = np.polyval(np.r_[1.0, k[::-1]], s)
        # tolerance: LU rounding, ~ eps * max |entry|^4
        assert abs(det - ref) <= 1e-12 * max(1.0, abs(s)) ** 4


def _vieta(poles):
    """Elementary symmetric polynomials -> [c0, c1, c2, c3]: an independent hand formula."""
    e = [sum(math.prod(c) for c in itertools.combinations(poles, m)) for m in range(1, 5)]
    return [e[3].real, -e[2].real, e[1].real, -e[0].real]


def _vieta_scale(poles):
    """|c_m| <= sum over m-subsets of |prod|: the rounding scale of each coefficient."""
    a = [abs(p) for p in poles]
    return [sum(math.prod(c) for c in itertools.combinations(a, m)) for m in (4, 3, 2, 1)]


@st.composite
def pole_sets(draw):
    """Four poles: 0, 1 or 2 complex pairs, magnitudes 0.1..100, possibly repeated."""
    mag = st.floats(0.1, 100.0)
    npairs = draw(st.integers(0, 2))
    poles = []
    for _ in range(npairs):
        re, im = -draw(mag), draw(mag)
        poles += [complex(re, im), complex(re, -im)]
    while len(poles) < 4:
        poles.append(complex(-draw(mag), 0.0))
    if draw(st.booleans()):
        poles[3] = poles[2] if poles[2].imag == 0 else poles[3]  # a repeated real pole
    return poles


@settings(max_examples=60, deadline=None)
@given(pole_sets())
def test_gains_match_vieta_for_random_poles(poles):
    d = design_outer_loop(poles)
    ref = _vieta(poles)
    scale = _vieta_scale(poles)
    for got, want, sc in zip(d.k, ref, scale):
        # tolerance: 1e-13 of the coefficient's own rounding scale (both sides round ~4 eps)
        assert abs(got - want) <= 1e-13 * sc
    assert d.check_residual <= CHECK_TOL


def test_check_detects_wrong_gains():
    """The residual check is not tautological: a 1e-6 relative error in any one gain shows."""
    poles = np.array([-1 + 2j, -1 - 2j, -0.5, -30.0])
    d = design_outer_loop(poles)
    assert charpoly_residual(d.k, poles) <= 1e-14  # measured 1e-15; rounding only
    for i in range(4):
        k = d.k.copy()
        k[i] *= 1 + 1e-6
        assert charpoly_residual(k, poles) > 1e-7  # measured >= 9e-7 for such sets
    # and gains of a different pole set are rejected outright
    assert charpoly_residual(design_outer_loop(-3).k, poles) > 1.0


def test_check_at_extreme_scales():
    """Small and large poles in one set: each scale gets its own check circle."""
    poles = [-1e6, -1.0, -1.0, -1e-6]
    d = design_outer_loop(poles)
    assert d.check_residual <= 1e-13  # measured 7e-15
    k = d.k.copy()
    k[0] *= 1 + 1e-6  # k1 = c0 = 1 is invisible on a circle of radius 2e6 alone
    assert charpoly_residual(k, poles) > 1e-7


def _residual_point_by_point(k, poles):
    """The check as it was written before it was batched: one det per check point (the reference)."""
    A, b, _ = chain_matrices()
    Acl = A - b @ np.asarray(k, dtype=float).reshape(1, 4)
    poles = np.asarray(poles, dtype=complex).ravel()
    mags = np.abs(poles)
    res = 0.0
    for radius in sorted({float(r) for r in 2.0 * mags[mags > 0.0]} | {1.0}):
        for s in radius * np.exp(1j * (0.3 + 2.0 * np.pi * np.arange(7) / 7)):
            if np.min(np.abs(s - poles)) < 0.25 * radius:
                continue
            ref = np.prod(s - poles)
            r = abs(np.linalg.det(s * np.eye(4) - Acl) - ref) / abs(ref)
            res = max(res, r if math.isfinite(r) else math.inf)
    return float(res)


@pytest.mark.parametrize("poles", [[-3.0] * 4, [-1 + 2j, -1 - 2j, -0.5, -30.0], [-1e6, -1.0, -1.0, -1e-6],
                                   [-9.76386265 + 0.05201753j, -9.76386265 - 0.05201753j, -1.0, -3.0]])
def test_batched_check_equals_the_point_by_point_check(poles):
    """charpoly_residual evaluates its check points in one batched det: the same numbers, bit for bit
    (with numpy's array abs in place of hypot, 5 of these 8 residuals differ in the last bits)."""
    k = design_outer_loop(poles).k
    for gains in (k, k * (1 + np.array([1e-6, 0.0, -1e-6, 0.0]))):
        assert charpoly_residual(gains, poles) == _residual_point_by_point(gains, poles)


def test_dc_gain_is_one():
    for poles, _ in HAND_CASES:
        d = design_outer_loop(poles)
        sys = d.closed_loop()
        # python-control's dcgain of the closed chain, and eq. 30 by hand: -c Acl^-1 b M
        assert ct.dcgain(sys) == pytest.approx(1.0, rel=1e-12)
        A, b, c = chain_matrices()
        Acl = A - b @ d.k[None, :]
        assert (-c @ np.linalg.solve(Acl, b)).item() * d.M == pytest.approx(1.0, rel=1e-12)
        assert sys.input_labels == ["r"] and sys.output_labels == ["z1"]


def test_closed_loop_poles_for_distinct_poles():
    """For well-separated simple poles eigenvalues are well-conditioned: they must match."""
    poles = [-1.0, -2.0 + 3j, -2.0 - 3j, -7.0]
    ev = np.sort_complex(ct.poles(design_outer_loop(poles).closed_loop()))
    np.testing.assert_allclose(ev, np.sort_complex(np.array(poles)), atol=1e-10)


def test_agrees_with_python_control_place_for_separated_poles():
    """Independent implementation: ct.place is accurate when poles are far apart."""
    A, b, _ = chain_matrices()
    poles = [-1.0, -2.0, -4.0 + 1j, -4.0 - 1j]
    K = ct.place(A, b, poles)
    np.testing.assert_allclose(design_outer_loop(poles).k, np.ravel(K), rtol=1e-8)  # place's own accuracy


def test_to_dict_and_repr():
    d = design_outer_loop([-2 + 1j, -2 - 1j, -5, -5])
    out = d.to_dict()
    assert out["poles"] == [[-2.0, 1.0], [-2.0, -1.0], [-5.0, 0.0], [-5.0, 0.0]]
    assert out["k"] == [125.0, 150.0, 70.0, 14.0] and out["M"] == 125.0
    assert out["charpoly"] == [1.0, 14.0, 70.0, 150.0, 125.0]
    assert "k=[125, 150, 70, 14]" in repr(d)
    # the JSON keys are the CLI's interface (gtsctl design --json): exactly these
    assert set(out) == {"poles", "k", "M", "charpoly", "check_residual", "check_tol"}
    assert out["check_tol"] > out["check_residual"] >= 0.0


@pytest.mark.parametrize("poles, t_final", [([-0.5] * 4, 20.0), ([1j, -1j, -1, -2], 10.0), ([0.5, -1, -2, -3], 10.0)])
def test_plot_time_axis_follows_the_slowest_pole(poles, t_final):
    """10 / min(-Re p) (10 time constants), or 10 s when a pole has Re >= 0 (docstring of plot)."""
    import matplotlib.pyplot as plt

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                         # the Re >= 0 warning
        ax = design_outer_loop(poles).plot()
    assert ax.get_lines()[0].get_xdata()[-1] == pytest.approx(t_final, rel=1e-12)
    plt.close(ax.figure)


def test_repr_html_shows_the_design():
    """The notebook view: each row of the design, worked by hand for (s^2 + 4 s + 5)(s + 5)^2."""
    html = design_outer_loop([-2 + 1j, -2 - 1j, -5, -5])._repr_html_()
    assert "<strong>Outer-loop design (eqs. 29-31)</strong>" in html
    for row, value in [("poles", "[-2+1j, -2-1j, -5, -5]"), ("k", "[125, 150, 70, 14]"), ("M", "125"),
                       ("characteristic polynomial", "s^4 + 14 s^3 + 70 s^2 + 150 s + 125")]:
        assert f"<th style='text-align:left'>{row}</th><td style='text-align:left'>{value}</td>" in html
    assert "<th style='text-align:left'>check residual</th>" in html


def test_closed_loop_names_its_signals():
    """The chain r -> z1 as python-control sees it: states z1..z4 and a name (used in plots and interconnects)."""
    sys = design_outer_loop(-3).closed_loop()
    assert sys.state_labels == ["z1", "z2", "z3", "z4"]
    assert sys.input_labels == ["r"] and sys.output_labels == ["z1"]
    assert sys.name == "outer_loop_chain"


def test_format_charpoly():
    assert format_charpoly([1.0, -2.0, 0.0, 1.0, -0.5]) == "s^4 - 2 s^3 + s - 0.5"
    # hand: a non-unit leading coefficient is written; 0.5 is positive (a sign test against 0, not 1);
    # a unit coefficient of s^0 is the number 1
    assert format_charpoly([2.0, -3.0, 0.0, 1.0]) == "2 s^3 - 3 s^2 + 1"
    assert format_charpoly([1.0, -1.0, 0.5]) == "s^2 - s + 0.5"


# --------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("poles, words", [
    ([-2 + 1j, -5, -5, -5], "no conjugate"),
    ([-2 + 1j, -2 - 2j, -5, -5], "no conjugate"),
    ([-2 + 1j, -2 + 1j, -2 - 1j, -5], "no conjugate"),  # multiplicities differ
    (-2 + 1j, "no conjugate"),  # one complex value = four equal complex poles
    ([1, 2], "not 2"),
    ([-1, -2, -3], "not 3"),
    ([-1] * 5, "not 5"),
    ([], "not 0"),
    ([float("nan")], "not finite"),
    ([-1, -2, float("inf"), -3], "not finite"),
    ("abc", "string"),
    ([-1, "x", -2, -3], "not numbers"),
    (None, "not numbers"),
    ([0.0, -1, -2, -3], "s = 0"),
])
def test_bad_poles(poles, words):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the Re >= 0 warning of the s = 0 case
        with pytest.raises(GtsctlInputError, match=words) as info:
            design_outer_loop(poles)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("poles, shown_value, words", [
    ("abc", "poles = 'abc'", "not a string"),
    (None, "poles = None", "are not numbers (got NoneType)"),
    ([-1, "x", -2, -3], "poles = [-1, 'x', -2, -3]", "are not numbers (got list)"),
    ([True, -1, -2, -3], "poles = [True, -1, -2, -3]", "True/False are not poles (got bool)"),
    (np.ones((2, 2)), "poles = [[1.0, 1.0], [1.0, 1.0]]", "not an array of shape (2, 2)"),
    ([-1e200] * 4, "poles [-1e+200, -1e+200, -1e+200, -1e+200]", "overflow in floating point"),
    ([-1e-100] * 4, "poles [-1e-100, -1e-100, -1e-100, -1e-100]", "underflow to 0 in floating point"),
])
def test_bad_poles_messages_name_the_value(poles, shown_value, words):
    """The rule for bad input (README, docs/bad-inputs.md): one line that names the value as the user gave
    it, and what is wrong with it (found by mutation testing: the messages' value was never checked)."""
    with pytest.raises((GtsctlInputError, GtsctlNumericalError)) as info:
        design_outer_loop(poles)
    message = str(info.value)
    assert message.startswith(shown_value) and words in message, message


def test_unstable_pole_warning_names_each_pole_once():
    """One warning, plural for two poles, the poles listed with ', ', pointing at the caller's line (not at
    gtsctl's own: that was a finding of mutation testing, stacklevel=2 named design_outer_loop's line)."""
    with pytest.warns(UserWarning) as rec:
        design_outer_loop([1j, -1j, -1, -2])
    (w,) = rec
    assert str(w.message).startswith("poles 0+1j, 0-1j with Re >= 0")
    # not gtsctl's own file: the caller's (here this test; under mutation testing mutmut's trampoline,
    # the first frame outside the package)
    assert not w.filename.startswith(os.path.dirname(gtsctl.__file__)), w.filename
    with pytest.warns(UserWarning) as rec:
        design_outer_loop([0.5, -1, -2, -3])
    assert str(rec[0].message).startswith("pole 0.5 with Re >= 0")


def test_warns_for_right_half_plane():
    with pytest.warns(UserWarning, match=r"Re >= 0") as rec:
        d = design_outer_loop([1j, -1j, -1, -2])
    assert len(rec) == 1  # one warning naming both poles
    # (s^2 + 1)(s^2 + 3 s + 2) = s^4 + 3 s^3 + 3 s^2 + 3 s + 2
    assert d.k.tolist() == [2.0, 3.0, 3.0, 3.0]
    with pytest.warns(UserWarning, match=r"pole 0\.5 "):
        design_outer_loop([0.5, -1, -2, -3])


def test_no_warning_for_stable_poles():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        design_outer_loop([-1e-9, -1, -2, -3])


def test_near_conjugates_are_made_exact():
    p = normalize_poles([-2 + 1j, -2 - (1 + 1e-14) * 1j, -5, -5])
    assert p[1] == np.conj(p[0])


# --------------------------------------------------------------------------------------
# canaries: python-control 0.10.2 bugs that design_outer_loop works around.
# Each one FAILS when python-control (or scipy below it) fixes the bug: then revisit the
# note in gtsctl/design.py and consider calling python-control directly.
# --------------------------------------------------------------------------------------
def _hurwitz_quartic(c3, c2, c1, c0):
    """Routh-Hurwitz for s^4 + c3 s^3 + c2 s^2 + c1 s + c0 (textbook conditions)."""
    return min(c3, c2, c1, c0) > 0 and c3 * c2 > c1 and c3 * c2 * c1 > c1**2 + c3**2 * c0


def test_canary_place_rejects_repeated_pole():
    """CANARY: ct.place (scipy place_poles) refuses a pole repeated > rank(B) = 1 times.

    Reports (skips) when python-control accepts the paper's poles (all at -3); our design
    of the same poles is checked first, so the workaround is tested either way.
    """
    np.testing.assert_allclose(design_outer_loop(PAPER_POLES).k, [81.0, 108.0, 54.0, 12.0], rtol=1e-14)  # (s+3)^4
    A, b, _ = chain_matrices()
    try:
        ct.place(A, b, list(PAPER_POLES))
        raised = ""
    except ValueError as exc:
        raised = str(exc)
    upstream_bug("repeated more than rank" in raised, "ct.place accepts a pole repeated 4 times")


def test_canary_place_wrong_for_clustered_poles():
    """CANARY: ct.place is silently wrong for poles clustered at a spread of 1e-5.

    For poles -3 +- 1e-5, -3 +- 2e-5 (measured with control 0.10.2 / scipy 1.17.1):
    the gains are off by up to ~210 % and the closed loop has a pole near +3.3, i.e. it is
    UNSTABLE -- the issue's claim reproduces for this set.  (For the set -3 + 1e-5*(-1.5,
    -0.5, 0.5, 1.5) the gains are 44 % off but the loop stays stable, so the instability
    depends on the pattern.)  Instability is shown from the coefficients by Routh-Hurwitz,
    not from eigenvalues.  Fails when place becomes accurate here (gains within 1 %).
    """
    A, b, _ = chain_matrices()
    poles = [-3 - EPS, -3 + EPS, -3 - 2 * EPS, -3 + 2 * EPS]
    k_ok = design_outer_loop(poles).k
    # ours is Hurwitz by Routh-Hurwitz and matches prod(s - p_i) (the workaround, tested either way)
    assert _hurwitz_quartic(k_ok[3], k_ok[2], k_ok[1], k_ok[0])
    assert charpoly_residual(k_ok, poles) < CHECK_TOL
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "silently": no warning either
        K = np.ravel(ct.place(A, b, poles))
    # closed-loop polynomial of A - b K is s^4 + K4 s^3 + K3 s^2 + K2 s + K1 (companion)
    wrong = (np.max(np.abs(K - k_ok) / np.abs(k_ok)) > 0.01  # measured 2.1 (210 %)
             and not _hurwitz_quartic(K[3], K[2], K[1], K[0]) and charpoly_residual(K, poles) > 1e-3)
    upstream_bug(wrong, "ct.place is accurate (gains within 1 %, Hurwitz) for poles clustered at 1e-5")


def test_canary_acker_returns_1d():
    """CANARY: ct.acker returns a 1-D array (shape (4,)) where place returns (1, 4).

    The values are right for the chain (81, 108, 54, 12).  Reports (skips) when acker returns 2-D.
    """
    A, b, _ = chain_matrices()
    K = ct.acker(A, b, list(PAPER_POLES))
    np.testing.assert_allclose(np.ravel(K), [81.0, 108.0, 54.0, 12.0], rtol=1e-12)  # (s+3)^4
    upstream_bug(np.ndim(K) == 1, "ct.acker returns a 2-D gain like ct.place")


def test_plot_step_response():
    """The plotted step response settles at the unit dc gain (eq. 30)."""
    import matplotlib.pyplot as plt

    ax = design_outer_loop(-3).plot()
    (line,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("z1")]
    t, y = line.get_data()
    assert t[-1] == pytest.approx(10 / 3)  # 10 time constants of the pole at -3
    # (s+3)^4 step response at t = 10/3: 1 - e^-10 (1 + 10 + 50 + 166.7) = 1 - 0.0103
    assert y[-1] == pytest.approx(1 - math.exp(-10) * (1 + 10 + 50 + 1000 / 6), abs=1e-6)
    # the poles are named in the title and in the legend (format_pole: "-3")
    assert ax.get_title() == "outer loop, poles [-3, -3, -3, -3]"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["z1 = theta_l, poles [-3, -3, -3, -3]"]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("t [s]", "z1 / r [-]")
    assert len(t) == 500
    (ref,) = [ln for ln in ax.get_lines() if ln is not line]        # the unit dc gain, dashed
    assert list(ref.get_ydata()) == [1.0, 1.0] and ref.get_linestyle() == "--"
    plt.close(ax.figure)


def test_upstream_bug_canary_reports_instead_of_failing():
    """The canary helper: silent while the bug is there, a skip that says so once it is fixed."""
    upstream_bug(True, "still there")  # nothing happens
    with pytest.raises(pytest.skip.Exception, match="UPSTREAM FIXED in control"):
        upstream_bug(False, "gone")


def test_two_designs_on_one_axes_have_distinct_legend_entries():
    import matplotlib.pyplot as plt

    ax = design_outer_loop(-3).plot()
    design_outer_loop([-2, -3, -4, -5]).plot(ax=ax)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(texts) == 2 and len(set(texts)) == 2
    plt.close("all")
