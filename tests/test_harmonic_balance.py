"""Harmonic balance: textbook cycles, residuals, Loeb stability, python-control's spurious point."""

import math
import warnings

import control as ct
import numpy as np
import pytest
from conftest import upstream_bug

from gtsctl.limit_cycles.describing import CoulombFrictionDF, DeadZoneDF, FrictionBacklashDF
from gtsctl.errors import GtsctlInputError
from gtsctl.limit_cycles.harmonic_balance import _segment_crossings, harmonic_balance
from gtsctl.limit_cycles.pid_prediction import predict_pid_loop
from gtsctl.limit_cycles.pid_loop import PIDGains, PIDLoop


def test_textbook_saturation_cycle():
    # python-control's describing_function_response docstring: H = 8/(s^3 + 2s^2 + 2s + 1)
    # = 8/((s+1)(s^2+s+1)) with saturation(1) -> (3.3438, 1.4142).  Closed form: Im H = 0
    # at omega = sqrt(2), H(j sqrt 2) = -8/3, so N(A) = 3/8 = (2/pi)(asin(1/A) + sqrt(1 - A^-2)/A).
    H = ct.tf([8], [1, 2, 2, 1])
    res = harmonic_balance(H, ct.saturation_nonlinearity(1), np.linspace(1.0001, 10, 200))
    assert len(res) == 1
    c = res.cycles[0]
    assert c.omega == pytest.approx(math.sqrt(2), rel=1e-10)
    assert ct.saturation_nonlinearity(1).describing_function(c.amplitude) == pytest.approx(3 / 8, rel=1e-10)
    # python-control's docstring value 3.34384 comes from scipy minimize (tolerance ~1e-4);
    # the root of N(A) = 3/8 is 3.34400
    assert c.amplitude == pytest.approx(3.3438, abs=3e-4)
    assert c.residual < 1e-12
    assert c.stable  # saturation: the cycle attracts (FBS 2e, Example 10.11)


def test_dead_zone_cycle_is_unstable():
    # Dead zone (k = 1, alpha = 1) with the same H: small amplitudes see N ~ 0 (stable),
    # large ones N ~ 1 (1 + H unstable: H(j sqrt 2) = -8/3 < -1), so the cycle at
    # N = 3/8 repels (Gelb & Vander Velde, ch. 2).
    H = ct.tf([8], [1, 2, 2, 1])
    res = harmonic_balance(H, DeadZoneDF(1.0, 1.0), np.geomspace(1.0001, 100, 400))
    assert len(res) == 1
    c = res.cycles[0]
    assert DeadZoneDF(1.0, 1.0).describing_function(c.amplitude) == pytest.approx(3 / 8, rel=1e-10)
    assert not c.stable


def test_python_control_spurious_point_canary():
    """python-control 0.10.2 reports a negative amplitude here; we report only roots.

    H = 5/(s(s+1)), friction_backlash_nonlinearity(0.5) (b = 0.5, i.e. alpha = 0.25).
    When a python-control upgrade fixes the bug, the test reports it (skips at the end);
    our roots are checked against the textbook conditions either way.
    """
    H = ct.tf([5], [1, 1, 0])
    F = ct.friction_backlash_nonlinearity(0.5)
    amp = np.linspace(0.26, 1, 10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        resp = ct.describing_function_response(H, F, amp, omega=np.logspace(-2, 2, 1000))
    pc = [(float(a), float(w)) for a, w in resp.intersections]
    # the spurious point, measured at about (-0.726, 0.402) with control 0.10.2
    spurious = [p for p in pc if p[0] < 0 and abs(p[0] + 0.72) < 0.05 and abs(p[1] - 0.40) < 0.05]

    ours = harmonic_balance(H, F, amp, omegas=np.logspace(-2, 2, 1000))
    assert all(c.amplitude > 0 and c.omega > 0 for c in ours)
    assert all(c.residual < 1e-12 for c in ours)
    # The genuine roots (checked by the residual, |1 + H N| < 1e-12): the large stable
    # cycle near python-control's real point (0.505, 1.591), and a small unstable one at
    # A = 0.2639 that python-control's minimizer pushed to A < 0.
    # Independent expectation: the intersection conditions solved here with brentq on the
    # textbook backlash DF (Gelb & Vander Velde 1968, ch. 2 / Slotine & Li 1991, sec. 5.2),
    # unit slope, half-width alpha = 0.25, u = alpha/A:
    #   n_p = (1/pi)(pi/2 + asin(1 - 2u) + 2(1 - 2u) sqrt(u(1 - u))),  n_q = -(4u/pi)(1 - u).
    # With H(jw) = 5/(jw(jw + 1)), 1 + H N = 0 splits into the phase condition
    # arg H = pi - arg N  ->  w = -n_p/n_q, and the gain condition 5 |N| = w sqrt(1 + w^2).
    # Tolerance rel 1e-8 (both sides are root-solves of the same exact equations).
    expected = _backlash_hb_roots(0.25, 5.0)
    assert len(expected) == 2 and len(ours) == 2  # measured: A = 0.26392, 0.50516 rad
    for c, (A_ref, w_ref) in zip(sorted(ours, key=lambda c: c.amplitude), expected):
        assert c.amplitude == pytest.approx(A_ref, rel=1e-8)
        assert c.omega == pytest.approx(w_ref, rel=1e-8)  # measured: 0.31814, 1.59138 rad/s
    big = max(ours, key=lambda c: c.amplitude)
    small = min(ours, key=lambda c: c.amplitude)
    assert big.stable and not small.stable
    # our own backlash class gives the same roots
    mine = harmonic_balance(H, FrictionBacklashDF(1.0, 0.25), amp, omegas=np.logspace(-2, 2, 1000))
    assert [round(c.amplitude, 6) for c in mine] == [round(c.amplitude, 6) for c in ours]
    upstream_bug(bool(spurious), "describing_function_response returns no negative-amplitude point "
                                 "for 5/(s(s+1)) with friction_backlash_nonlinearity(0.5)")


def test_no_intersection_gives_no_cycle():
    # H = 1/(s+1)^2 never reaches the negative real axis: no cycle for a dead zone
    res = harmonic_balance(ct.tf([1], [1, 2, 1]), DeadZoneDF(1.0, 0.1), np.geomspace(0.1001, 10, 100))
    assert len(res) == 0 and "no limit cycle" in repr(res)


def test_crossing_finder_closed_form_relay():
    # Hand derivation: G(s) = K/(s (s+1) (s+2)), G(jw) = K/(-3 w^2 + j w (2 - w^2)): Im G = 0 at
    # w = sqrt 2, where G = -K/6.  An ideal relay of height M (CoulombFrictionDF, F_v = 0) has
    # N(A) = 4 M/(pi A), its locus -1/N = -pi A/(4 M) runs along the negative real axis, so the
    # harmonic-balance point is A = 4 M K/(6 pi).  K = 3, M = 1: G = -1/2, A = 2/pi.
    K, M = 3.0, 1.0
    G = ct.tf([K], [1, 3, 2, 0])
    relay = CoulombFrictionDF(M)
    amps = np.geomspace(0.01, 100, 400)
    w = np.geomspace(1e-3, 1e3, 2000)
    locus = np.array([-1 / relay.describing_function(A) for A in amps], dtype=complex)
    nyq = np.asarray(G(1j * w), dtype=complex)
    (i, s, j, t), = _segment_crossings(locus, nyq)          # exactly one crossing
    w_x, g_x = w[j] + t * (w[j + 1] - w[j]), nyq[j] + t * (nyq[j + 1] - nyq[j])
    # the chords' crossing is off the curve by the grid spacing (dw/w = 0.7 %): rel 1e-3
    assert w_x == pytest.approx(math.sqrt(2), rel=1e-3)
    assert g_x.real == pytest.approx(-K / 6, rel=1e-3) and abs(g_x.imag) < 1e-12  # on the locus (real)
    assert amps[i] + s * (amps[i + 1] - amps[i]) == pytest.approx(4 * M * K / (6 * math.pi), rel=1e-3)
    # the root finder started there lands on the closed form (rel 1e-9: a converged root solve)
    res = harmonic_balance(G, relay, amps)
    assert len(res) == 1
    c = res.cycles[0]
    assert c.omega == pytest.approx(math.sqrt(2), rel=1e-9)
    assert c.amplitude == pytest.approx(4 * M * K / (6 * math.pi), rel=1e-9)
    assert c.stable  # the relay-feedback cycle attracts (Astrom & Hagglund's relay auto-tuning)


def test_crossing_finder_no_crossing():
    # H = 1/(s+1)^2 = (1 - w^2 - 2jw)/(1 + w^2)^2: Im H < 0 for every w > 0, so the Nyquist curve
    # never meets the negative real axis, where the dead-zone locus -1/N <= -1 lies
    w = np.geomspace(1e-3, 1e3, 2000)
    nyq = np.asarray(ct.tf([1], [1, 2, 1])(1j * w), dtype=complex)
    locus = -np.geomspace(1, 1e4, 500) + 0j
    assert _segment_crossings(locus, nyq) == []


@pytest.mark.parametrize("b, expected", [
    ([-1.5 - 1j, -1.5 + 0j, -1.5 + 1j], [(1, 0.5, 1, 0.0)]),     # vertex b[1] on a: once, by segment 1
    ([-2 - 1j, -2 + 0j, -2 + 1j], [(1, 0.0, 1, 0.0)]),           # vertex on vertex a[1]: once, not 4 times
    ([-1.5 - 1j, -1.5 + 0j], [(1, 0.5, 0, 1.0)]),                # the curve ends on a: its last segment
    ([-1.5 - 1j, -1.5 + 0j, np.nan], [(1, 0.5, 0, 1.0)]),        # no finite segment follows: likewise
    ([-3 - 1j, -3 + 0j, -3 + 1j], [(0, 0.0, 1, 0.0)]),           # at a's first point
    ([-1 - 1j, -1 + 0j, -1 + 1j], [(1, 1.0, 1, 0.0)]),           # at a's last point
    ([-4 + 0j, -0.5 + 0j], []),                                  # collinear (parallel): no crossing
])
def test_crossing_at_a_shared_point_is_counted_once(b, expected):
    # a: the locus -3 .. -1 on the real axis; hand-placed b, every s, t exact in binary
    a = np.array([-3, -2, -1], dtype=complex)
    assert _segment_crossings(a, np.array(b, dtype=complex)) == expected


def test_crossing_finder_matches_the_pairwise_loop(rng):
    # Independent reference: every pair tested one at a time (plain Python), with the rule of the
    # docstring for shared points.  Random curves, integer ones (many exact vertex hits), NaN
    # gaps, and blocks of 1, 3 and 32 segments: the same rows in the same order, bit for bit.
    def pairwise(a, b):
        fin = lambda z, k: bool(np.isfinite(z[k]) and np.isfinite(z[k + 1]))  # noqa: E731
        rows = []
        for i in range(len(a) - 1):
            for j in range(len(b) - 1):
                if not (fin(a, i) and fin(b, j)):
                    continue
                p, r, q, u = a[i], a[i + 1] - a[i], b[j], b[j + 1] - b[j]
                cross = r.real * u.imag - r.imag * u.real
                if cross == 0:
                    continue
                d = q - p
                s = (d.real * u.imag - d.imag * u.real) / cross
                t = (d.real * r.imag - d.imag * r.real) / cross
                last_a, last_b = i + 2 >= len(a) or not fin(a, i + 1), j + 2 >= len(b) or not fin(b, j + 1)
                if 0 <= s <= 1 and 0 <= t <= 1 and (s < 1 or last_a) and (t < 1 or last_b):
                    rows.append((i, float(s), j, float(t)))
        return rows

    found = 0
    for trial in range(60):
        na, nb = rng.integers(2, 40), rng.integers(2, 70)
        if trial % 3 == 0:
            a, b = (rng.integers(-3, 4, n) + 1j * rng.integers(-3, 4, n) for n in (na, nb))
        else:
            a, b = (np.cumsum(rng.normal(size=n) + 1j * rng.normal(size=n)) for n in (na, nb))
        a, b = a.astype(complex), b.astype(complex)
        if trial % 3 == 2:
            a[rng.random(na) < 0.1] = np.nan
            b[rng.random(nb) < 0.1] = np.nan
        for block in (1, 3, 32):
            rows = _segment_crossings(a, b, block)
            assert rows == pairwise(a, b)
        found += len(rows)
    assert found > 100  # the curves do cross (measured: 3559 rows)


def test_bad_grid():
    with pytest.raises(GtsctlInputError, match="amplitudes"):
        harmonic_balance(ct.tf([1], [1, 1]), DeadZoneDF(1, 0.1), [-1.0, 2.0])


def test_gts_symmetric_case_residuals(params):
    # issue 5 starting case: alpha = 0.05, k = 0.3, Kp = 1, Ki = 0.2, Kd = 0.02, viscous
    p = params.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05)
    loop = PIDLoop(p, PIDGains(1.0, 0.2, 0.02))
    res = predict_pid_loop(loop)
    assert len(res) == 1
    c = res.cycles[0]
    lp = loop.linear_part()
    # residual recomputed independently of the solver
    assert abs(1 + lp(1j * c.omega) * DeadZoneDF(0.3, 0.05).describing_function(c.amplitude)) < 1e-12
    assert c.bias == 0.0 and c.dc_residual == 0.0
    assert abs(lp(1j * c.omega).imag) < 1e-10 * abs(lp(1j * c.omega))  # real DF: on the phase crossover
    assert c.stable
    # Independent expectation: the phase crossover of the hand-derived G(s) (np.roots of
    # Im G(jw) = 0, helper below; measured 2.91669 rad/s), and A from the textbook
    # symmetric dead-zone DF N(A) = -1/G(jw) by brentq (measured 0.147938 rad).
    # Tolerance rel 1e-8: gtsctl's G comes from ct.linearize finite differences of the
    # interconnect (its |Im G|/|G| ~ 1e-11 above), the reference from exact coefficients.
    w_ref, A_ref = hand_starting_case(p, 1.0, 0.2, 0.02)
    assert c.omega == pytest.approx(w_ref, rel=1e-8) and c.amplitude == pytest.approx(A_ref, rel=1e-8)


def test_gts_asymmetric_bias_balances_the_mean(params):
    loop = PIDLoop(params, PIDGains(1.0, 0.2, 0.02))  # Table 1: k_r != k_l, alpha_r != alpha_l
    res = predict_pid_loop(loop)
    assert len(res) == 1
    c = res.cycles[0]
    F = loop.dead_zone_df()
    assert abs(F.mean_output(c.amplitude, c.bias)) < 1e-14  # dc balance: no steady load
    assert c.bias < 0  # weaker, wider left flank
    assert c.residual < 1e-12


@pytest.mark.parametrize("kp, ki", [(0.1, 0.0), (3.0, 0.2)])
def test_gts_gains_without_cycle(params, kp, ki):
    # (0.1, 0): PD, the Nyquist of G does not reach the locus -1/N (measured: no crossing);
    # (3, 0.2): the contact loop 1 + k G is unstable (eigenvalues below), the locus ends
    # at -1/k before the crossing: no cycle, the loop diverges (tests/test_limit_cycle.py)
    loop = PIDLoop(params.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05), PIDGains(kp, ki, 0.02))
    assert len(predict_pid_loop(loop)) == 0
    if ki > 0:
        lp = loop.linear_part()
        A, b, c = (np.asarray(m) for m in (lp.G_ss.A, lp.G_ss.B, lp.G_ss.C))
        assert np.max(np.linalg.eigvals(A - 0.3 * b @ c).real) > 0


def test_gts_friction_continuation(params):
    p = params.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05)
    loop = PIDLoop(p, PIDGains(1.0, 0.2, 0.02), friction="stribeck")
    res = predict_pid_loop(loop)
    assert len(res) == 1
    c = res.cycles[0]
    # the three equations hold: first harmonic (residual), and c_eq = N_f(A_w)
    assert c.residual < 1e-10
    assert c.extra["c_eq"] == pytest.approx(loop.friction_df().describing_function(c.extra["omega_m_amplitude"]),
                                            rel=1e-8)
    # with c_eq frozen the viscous solver finds the same cycle
    lp = loop.linear_part(c_m=c.extra["c_eq"])
    assert abs(1 + lp(1j * c.omega) * DeadZoneDF(0.3, 0.05).describing_function(c.amplitude)) < 1e-8



@pytest.mark.parametrize("friction", ["stribeck", "two-line"])
def test_friction_seed_scan_in_one_solve_is_the_point_by_point_scan(params, friction, monkeypatch):
    """The friction continuation's seed scans G(jw; c) in one batched solve: the same cycles as the
    scan point by point (what it was before), bit for bit (same LAPACK solves, same roots)."""
    from gtsctl.limit_cycles import harmonic_balance as hb

    p = params.replace(alpha_r=0.025, alpha_l=0.025, k_r=0.3, k_l=0.3)  # lab 5's loop (PIDExplorer)
    loop = PIDLoop(p, PIDGains(1.0, 0.2, 0.02), friction=friction)
    fast = predict_pid_loop(loop)
    calls = []
    on_grid = hb._on_grid

    def batched(G, Gf, s):
        calls.append(getattr(G, "takes_arrays", False))
        return on_grid(G, Gf, s)

    monkeypatch.setattr(hb, "_on_grid", batched)
    assert [c.amplitude for c in predict_pid_loop(loop)] == [c.amplitude for c in fast.cycles]
    assert calls == [True], "the seed scan takes the whole grid"
    monkeypatch.setattr(hb, "_on_grid", lambda G, Gf, s: np.array([Gf(si) for si in s]))
    slow = predict_pid_loop(loop)
    assert len(slow) == len(fast) >= 1
    for a, b in zip(slow.cycles, fast.cycles):
        assert (a.amplitude, a.omega, a.bias, a.stable, a.extra["c_eq"]) == (b.amplitude, b.omega, b.bias, b.stable,
                                                                             b.extra["c_eq"])

# --------------------------------------------------------------------------------------
# independent references (not gtsctl code)
# --------------------------------------------------------------------------------------
def _backlash_df(alpha, A):
    """Textbook backlash DF, unit slope, half-width alpha (Gelb & Vander Velde ch. 2): (n_p, n_q)."""
    u = alpha / A
    n_p = (math.pi / 2 + math.asin(1 - 2 * u) + 2 * (1 - 2 * u) * math.sqrt(u * (1 - u))) / math.pi
    return n_p, -(4 * u / math.pi) * (1 - u)


def _backlash_hb_roots(alpha, gain):
    """Roots (A, w) of 1 + gain/(jw(jw+1)) N(A) = 0, by a scan plus brentq."""
    from scipy.optimize import brentq

    def omega(A):
        n_p, n_q = _backlash_df(alpha, A)
        return -n_p / n_q

    def f(A):
        w = omega(A)
        return gain * math.hypot(*_backlash_df(alpha, A)) - w * math.sqrt(1 + w * w)

    grid = np.linspace(alpha * 1.0004, 1.0, 2000)
    vals = [f(A) for A in grid]
    roots = [brentq(f, grid[i], grid[i + 1], xtol=1e-15) for i in range(len(grid) - 1) if vals[i] * vals[i + 1] < 0]
    return [(A, omega(A)) for A in roots]


def hand_G(p, kp, ki, kd):
    """Hand-derived G(s) of q = -G(s) Dead(q) for the PID loop, ascending coefficients (num, den).

    Load: (J_l s^2 + c_l s) theta_l = k_g T.  Motor: (J_m s^2 + (c_m + Kd) s) theta_m =
    -(Kp + Ki/s) theta_l - T.  With q = theta_m - k_g theta_l:
    G = (k_g (Kp s + Ki) + s P_l + k_g^2 s P_m) / (s P_l P_m), P_l = s (J_l s + c_l),
    P_m = s (J_m s + c_m + Kd).
    """
    from numpy.polynomial import polynomial as P

    cm = p.c_m + kd
    num = np.array([p.k_g * ki, p.k_g * kp, p.c_l + p.k_g**2 * cm, p.J_l + p.k_g**2 * p.J_m])
    den = P.polymul([0.0, 0.0, 0.0, 1.0], P.polymul([p.c_l, p.J_l], [cm, p.J_m]))
    return num, den


def phase_crossovers(num, den):
    """Positive real w with Im G(jw) = 0: np.roots of Im(N(jw) conj D(jw)), a polynomial in w."""
    from numpy.polynomial import polynomial as P

    def at_jw(c):
        return np.array([ck * 1j**k for k, ck in enumerate(c)])

    im = P.polymul(at_jw(num), np.conj(at_jw(den))).imag
    return sorted(float(r.real) for r in np.roots(im[::-1]) if abs(r.imag) < 1e-9 and r.real > 0)


def hand_starting_case(p, kp, ki, kd):
    """(w, A): phase crossover of hand_G and the textbook dead-zone DF root (Slotine & Li 5.2)."""
    from numpy.polynomial import polynomial as P
    from scipy.optimize import brentq

    num, den = hand_G(p, kp, ki, kd)
    (w,) = phase_crossovers(num, den)
    G = P.polyval(1j * w, num) / P.polyval(1j * w, den)
    k, a = p.k_r, p.alpha_r

    def N(A):
        return k * (1 - (2 / math.pi) * (math.asin(a / A) + (a / A) * math.sqrt(1 - (a / A) ** 2)))

    return w, brentq(lambda A: N(A) + 1 / G.real, a * (1 + 1e-12), 100.0, xtol=1e-15)


@pytest.mark.parametrize("sym, A, omega, bias", [
    (True, 0.1479, 2.917, 0.0),           # README limit-cycle table, row 1 (symmetric gap 0.05 rad, k = 0.3)
    (False, 0.006695, 2.917, -1.18e-3),   # row 2 (Table 1 gaps), same gains
])
def test_readme_limit_cycle_table_predictions(params, sym, A, omega, bias):
    # The README's predicted column at its stated precision (4 significant digits; bias 3).
    # Guards the vectorized Nyquist scan of issue 12: the same cycles as the per-frequency scan.
    p = params.replace(k_l=0.3, alpha_r=0.05, alpha_l=0.05) if sym else params
    c = predict_pid_loop(PIDLoop(p, PIDGains(1.0, 0.2, 0.02))).cycles[0]
    assert round(c.amplitude, 4 if sym else 6) == A and round(c.omega, 3) == omega and c.stable
    assert round(c.bias, 5) == pytest.approx(bias, abs=1e-12)
