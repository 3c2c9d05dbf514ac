"""Tests of gtsctl.design.fl_symbolic: the generic symbolic FL builder and the smooth GTS model.

Two independent derivations of the FL law must agree: sympy's (from f, g, h typed in
gtsctl.design.fl_symbolic) and the hand-derived closed form of gtsctl.models.fl_law.  The symbolic model
itself is checked against gtsctl.models.dynamics.smooth_rhs (the source of truth for the
equations), so both derivations are of the same model.
"""

import math
import sys

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

from gtsctl.models.backlash import (logistic, smooth_dead_zone, smooth_dead_zone_d1, smooth_dead_zone_d2,  # noqa: E402
                             softplus)
from gtsctl.models.dynamics import smooth_rhs  # noqa: E402
from gtsctl.errors import GtsctlInputError  # noqa: E402
from gtsctl.models.fl_law import fl_alpha_beta, fl_torque, smooth_fl_terms  # noqa: E402
from gtsctl.design.fl_symbolic import (MissingDependencyError, _sympy, build_fl, smooth_functions,  # noqa: E402
                                smooth_model_symbolic)
from gtsctl.params import TABLE1  # noqa: E402

RHOS = [1.0, 20.0, 200.0, 2000.0, 1e4]


@pytest.fixture(scope="module")
def models():
    """branch -> (SymbolicModel, SymbolicFL, NumericFL); derived once (about 1 s each)."""
    out = {}
    for branch in (1, 2):
        m = smooth_model_symbolic(TABLE1, branch)
        fl = m.fl()
        out[branch] = (m, fl, fl.numeric())
    return out


def _states(rng, p, branch, n):
    """n random states on one friction branch, q within a few 1/(rho k) of the gap."""
    v_sw = (p.a1 - p.a2) / (p.b2 - p.b1)
    x1, x2 = rng.uniform(-3, 3, n), rng.uniform(-2, 2, n)
    q = rng.uniform(-1, 1, n) * max(0.01, 5 / (p.rho * min(p.k_r, p.k_l)))
    mag = rng.uniform(1e-3, v_sw, n) if branch == 1 else rng.uniform(v_sw * 1.001, 20, n)
    x4 = mag * rng.choice([-1.0, 1.0], n)
    return np.array([x1, x2, q + p.k_g * x1, x4])


def _values(m, params, x4):
    """The symbolic model's parameter values for GearboxParams ``params`` (any rho)."""
    return smooth_model_symbolic(params, m.branch).param_values(x4)


# --------------------------------------------------------------------------------------
# the building blocks
# --------------------------------------------------------------------------------------
def test_declared_derivatives_match_exponential_forms():
    """Softplus' = Logistic and Logistic' = Logistic (1 - Logistic), proved on the exp forms."""
    Softplus, Logistic = smooth_functions()
    u = sp.Symbol("u", real=True)
    for fn in (Softplus(u), Logistic(u)):
        lhs = sp.diff(fn.rewrite(sp.exp), u)
        rhs = sp.diff(fn, u).rewrite(sp.exp)
        assert sp.simplify(lhs - rhs) == 0


def test_ts_is_eq12():
    """The symbolic Ts, rewritten with exp, is eq. 12 (symbolic identity)."""
    m = smooth_model_symbolic(None, 1)
    J_m, J_l, k_g, c_l, k_r, k_l, a_r, a_l, rho = m.params[:9]
    x1, x2, x3, _ = m.states
    q = x3 - k_g * x1
    Ts = (m.f[1] * J_l + c_l * x2) / k_g  # x2' = (-c_l x2 + k_g Ts) / J_l
    eq12 = sp.log((1 + sp.exp(rho * k_r * (q - a_r))) / (1 + sp.exp(-rho * k_l * (q + a_l)))) / rho
    diff = sp.expand_log(Ts.rewrite(sp.exp) - eq12, force=True)
    assert sp.simplify(diff) == 0


@pytest.mark.parametrize("branch", [1, 2])
def test_symbolic_model_is_smooth_rhs(models, branch, rng):
    """f + g tau lambdified == gtsctl.models.dynamics.smooth_rhs at random states (rounding only)."""
    m, _, _ = models[branch]
    field = sp.lambdify([m.states, m.params, sp.Symbol("tau")],
                        [fi + gi * sp.Symbol("tau") for fi, gi in zip(m.f, m.g)],
                        modules=[{"Softplus": softplus, "Logistic": logistic}, "numpy"])
    for rho in (20.0, 2000.0):
        prm = TABLE1.replace(rho=rho)
        p = prm.vector()
        X = _states(rng, p, branch, 50)
        tau = rng.uniform(-5, 5, 50)
        got = np.array(field(list(X), list(_values(m, prm, X[3])), tau), dtype=float)
        want = np.array([smooth_rhs(X[:, i], tau[i], p) for i in range(50)]).T
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)  # same formulas, rounding only


# --------------------------------------------------------------------------------------
# the FL identities of issue 3: relative degree 4 and symbolic law == closed form
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("branch", [1, 2])
def test_relative_degree_four_no_internal_dynamics(models, branch):
    _, fl, _ = models[branch]
    assert fl.relative_degree == 4
    assert fl.internal_dynamics_order == 0
    # Lg Lf^k h == 0 for k = 0, 1, 2: simplified to exactly 0 (a proof, not a sample)
    assert all(e == 0 for e in fl.lg_lie_f[:3])
    for k in range(3):
        assert sp.simplify(sum(sp.diff(fl.lie_f[k], x) * gi for x, gi in zip(fl.states, fl.g))) == 0
    # Lg Lf^3 h > 0 for every admissible parameter and state, proved by sympy's assumptions
    assert fl.decoupling_nonzero is True
    assert fl.decoupling.is_positive is True


def _term_scales(x, p):
    """Sum of |terms| of z3, z4, Lf^4 h (hand formulas of gtsctl.models.fl_law's docstring).

    The sums cancel at some states (|Lf^4 h| << its terms), where a relative error of the
    result is meaningless; 1e-10 of the term scale is the honest relative measure.
    """
    q, qd = x[2] - p.k_g * x[0], x[3] - p.k_g * x[1]
    args = (q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
    Ts, Ts1, Ts2 = smooth_dead_zone(*args), smooth_dead_zone_d1(*args), smooth_dead_zone_d2(*args)
    a, b = (p.a1, p.b1) if abs(x[3]) <= (p.a1 - p.a2) / (p.b2 - p.b1) else (p.a2, p.b2)
    B = p.J_m + p.J_l / p.k_g**2
    s3 = (p.c_l * abs(x[1]) + p.k_g * abs(Ts)) / p.J_l
    s4 = p.c_l / p.J_l * s3 + p.k_g / p.J_l * abs(Ts1 * qd)
    s5 = p.c_l / p.J_l * s4 + p.k_g / p.J_l * (abs(Ts2) * qd**2 + Ts1 * ((abs(b * x[3]) + abs(a)) / B + p.k_g * s3))
    return s3, s4, s5


@pytest.mark.parametrize("branch", [1, 2])
@pytest.mark.parametrize("rho", RHOS)
def test_symbolic_law_equals_closed_form(models, branch, rho, rng):
    """At 200 random states: z, Lf^4 h, Lg Lf^3 h, alpha, beta and tau agree to 1e-10.

    Relative to the magnitude of each quantity's terms (see _term_scales); Lg Lf^3 h and
    beta are products, compared purely relatively.  Measured worst over both branches and
    all rho: 2e-11 of the scale for Lf^4 h, 1.3e-12 for Lg Lf^3 h.  The floor is the
    conditioning of q = x3 - k_g x1 (x3 ~ 15 rad rounds at ~2e-15 rad), which the two
    implementations form in different orders; rho k amplifies it inside the logistics.
    """
    m, _, num = models[branch]
    prm = TABLE1.replace(rho=rho)
    p = prm.vector()
    X = _states(rng, p, branch, 200)
    V = rng.uniform(-50, 50, 200)
    pv = _values(m, prm, X[3])
    sym = np.array(num.terms(list(X), pv))
    alpha_s, beta_s = num.alpha_beta(list(X), pv)
    tau_s = num.control(list(X), V, pv)
    for i in range(200):
        x = X[:, i]
        z1, z2, z3, z4, lf4, dec = smooth_fl_terms(x, p)
        s3, s4, s5 = _term_scales(x, p)
        assert (sym[0, i], sym[1, i]) == (z1, z2)
        assert abs(sym[2, i] - z3) <= 1e-10 * s3
        assert abs(sym[3, i] - z4) <= 1e-10 * s4
        assert abs(sym[4, i] - lf4) <= 1e-10 * s5
        assert sym[5, i] == pytest.approx(dec, rel=1e-10)
        alpha, beta = fl_alpha_beta(x, p)
        assert abs(alpha_s[i] - alpha) <= 1e-10 * s5 / dec
        assert beta_s[i] == pytest.approx(beta, rel=1e-10)
        tau, _ = fl_torque(x, V[i], p, math.inf)
        assert abs(tau_s[i] - tau) <= 1e-10 * (abs(V[i]) + s5) / dec


@pytest.mark.parametrize("branch", [1, 2])
def test_symbolic_lf_gives_v(models, branch, rng):
    """y'''' = Lf^4 h + Lg Lf^3 h tau (symbolic Lie derivatives) equals v for tau = fl_torque."""
    m, _, num = models[branch]
    p = TABLE1.vector()
    X = _states(rng, p, branch, 50)
    V = rng.uniform(-50, 50, 50)
    *_, lf4, dec = num.terms(list(X), m.param_values(X[3]))
    for i in range(50):
        tau, _ = fl_torque(X[:, i], V[i], p, math.inf)
        # tolerance: rounding of two independent evaluations, relative to |Lf^4 h| + |v|
        assert lf4[i] + dec[i] * tau == pytest.approx(V[i], abs=1e-11 * (abs(lf4[i]) + abs(V[i])))


# --------------------------------------------------------------------------------------
# errata: the printed eqs. 21 and 24/26 against the symbolic derivation
# --------------------------------------------------------------------------------------
def _paper_symbols(m):
    J_m, J_l, k_g, c_l, k_r, k_l, a_r, a_l, rho, a, b, sigma = m.params
    x1, x2, x3, x4 = m.states
    _, Logistic = smooth_functions()
    q = x3 - k_g * x1
    s1 = Logistic(rho * k_r * (q - a_r))  # eq. 22: e^u/(1 + e^u) = Logistic(u)
    s2 = Logistic(-rho * k_l * (q + a_l))
    s3, s4 = s1 * (1 - s1), s2 * (1 - s2)  # eq. 22: s1/(1 + e^u) = s1 (1 - s1)
    Ts = (m.f[1] * J_l + c_l * x2) / k_g
    B = J_m + J_l / k_g**2
    return dict(J_l=J_l, k_g=k_g, c_l=c_l, k_r=k_r, k_l=k_l, rho=rho, a=a, b=b, sigma=sigma,
                x2=x2, x4=x4, s1=s1, s2=s2, s3=s3, s4=s4, Ts=Ts, B=B)


def _zero(expr):
    """Proved identically zero: over a common denominator the expanded numerator (a
    polynomial in the parameters, states and Logistic/Softplus atoms) cancels to 0."""
    return sp.expand(sp.numer(sp.together(sp.expand(expr)))) == 0


def _nonzero(expr, m):
    """Proved NOT identically zero: a witness point where |expr| > 1e-3 (Table 1, rho = 20)."""
    point = dict(zip(m.states, (0.3, -0.7, 1.6, 0.25)))
    point.update(zip(m.params, (*smooth_model_symbolic(TABLE1, m.branch).values, 1.0)))
    return abs(float(expr.subs(point).rewrite(sp.exp).evalf(30))) > 1e-3


def test_erratum_eq21_z3_z4(models):
    """Eq. 21 prints z3 with -k_g Ts and z4 with 1/J_l on the c_l terms and +c_l k_g Ts."""
    m, fl, _ = models[1]
    s = _paper_symbols(m)
    J_l, k_g, c_l, Ts, x2, x4 = s["J_l"], s["k_g"], s["c_l"], s["Ts"], s["x2"], s["x4"]
    Ts1 = s["k_r"] * s["s1"] + s["k_l"] * s["s2"]
    z3_printed = (-c_l / J_l) * x2 + (-k_g / J_l) * Ts
    z4_printed = (-k_g**2 * x2 * Ts1 + c_l**2 * x2) / J_l + (c_l * k_g * Ts + k_g * Ts1 * x4) / J_l
    assert _nonzero(fl.lie_f[2] - z3_printed, m)
    assert _zero(fl.lie_f[2] - ((-c_l / J_l) * x2 + (k_g / J_l) * Ts))  # sign of Ts fixed
    assert _nonzero(fl.lie_f[3] - z4_printed, m)
    z4_fixed = (c_l**2 * x2 - c_l * k_g * Ts) / J_l**2 + (k_g * Ts1 * x4 - k_g**2 * x2 * Ts1) / J_l
    assert _zero(fl.lie_f[3] - z4_fixed)


@pytest.mark.parametrize("branch", [1, 2])
def test_erratum_eq24_26_is_lf4h_with_slips(models, branch):
    """The printed alpha_1 (eq. 24) / alpha_2 (eq. 26) is an attempt at Lf^4 h, not at alpha.

    Printed as is it differs from Lf^4 h; with exactly these fixes it equals Lf^4 h:
    term 1 k_g -> k_g^3; term 3 (k_r s1 - k_l s2) -> (k_r s1 + k_l s2); a missing term
    -c_l k_g Ts' x4 / J_l^2; term 7 x4 -> x4^2 with sign + (eq. 24 prints -, eq. 26 +).
    The law is then alpha = -Lf^4 h / Lg Lf^3 h (eq. 23 corrected), beta = eq. 25/27.
    """
    m, fl, _ = models[branch]
    s = _paper_symbols(m)
    J_l, k_g, c_l, rho, Ts, B = s["J_l"], s["k_g"], s["c_l"], s["rho"], s["Ts"], s["B"]
    x2, x4, s1, s2, s3, s4 = s["x2"], s["x4"], s["s1"], s["s2"], s["s3"], s["s4"]
    k_r, k_l, a, b, sigma = s["k_r"], s["k_l"], s["a"], s["b"], s["sigma"]
    D2 = k_r**2 * s3 - k_l**2 * s4
    Ts1 = k_r * s1 + k_l * s2
    sign7 = -1 if branch == 1 else 1  # eq. 24 prints "- rho kg x4 (...)", eq. 26 "+"
    common = [
        rho * k_g**2 * x4 * (-D2) * x2 / J_l,  # term 2
        -k_g**2 * Ts1 * (-c_l * x2 + k_g * Ts) / J_l**2,  # term 4
        (-c_l**3 * x2 + c_l**2 * k_g * Ts) / J_l**3,  # term 5
        rho * k_g**2 * x2 * x4 * (-D2) / J_l,  # term 6
        -Ts1 * k_g * (b * x4 + a * sigma) / (J_l * B),  # term 8
    ]
    printed = sum(common) + rho * k_g * x2**2 * D2 / J_l + k_g**2 * x2 * c_l * (k_r * s1 - k_l * s2) / J_l**2 \
        + sign7 * rho * k_g * x4 * D2 / J_l
    fixed = sum(common) + rho * k_g**3 * x2**2 * D2 / J_l + k_g**2 * x2 * c_l * Ts1 / J_l**2 \
        - c_l * k_g * Ts1 * x4 / J_l**2 + rho * k_g * x4**2 * D2 / J_l
    lf4 = fl.lie_f[4]
    assert _nonzero(lf4 - printed, m)
    assert _zero(lf4 - fixed)
    # eq. 25/27: beta = J_l B / ((k_r s1 + k_l s2) k_g) is right
    assert _zero(fl.beta - J_l * B / (Ts1 * k_g))


# --------------------------------------------------------------------------------------
# the generic builder on textbook systems
# --------------------------------------------------------------------------------------
def test_builder_pendulum():
    """x1' = x2, x2' = -a sin x1 - b x2 + c u, y = x1: r = 2, alpha = (a sin x1 + b x2)/c, beta = 1/c."""
    x1, x2 = sp.symbols("x1 x2", real=True)
    a, b, c = sp.symbols("a b c", positive=True)
    fl = build_fl([x2, -a * sp.sin(x1) - b * x2], [0, c], x1, [x1, x2], [a, b, c])
    assert fl.relative_degree == 2 and fl.internal_dynamics_order == 0
    assert sp.simplify(fl.alpha - (a * sp.sin(x1) + b * x2) / c) == 0
    assert sp.simplify(fl.beta - 1 / c) == 0
    num = fl.numeric()
    alpha, beta = num.alpha_beta([0.3, -0.2], [9.81, 0.5, 2.0])
    assert float(alpha) == pytest.approx((9.81 * math.sin(0.3) + 0.5 * -0.2) / 2.0, rel=1e-15)
    assert float(beta) == 0.5
    assert num.transform([np.array([0.1, 0.2]), np.array([1.0, 2.0])], [9.81, 0.5, 2.0]).shape == (2, 2)


def test_builder_van_der_pol_output_choice():
    """Controlled van der Pol (the example of Khalil, Nonlinear Systems, Sec. 13.2).

    By hand: y = x1 -> Lg h = 0, Lg Lf h = 1, r = 2; y = x2 -> Lg h = 1, r = 1 with one
    internal state, alpha = -Lf h = x1 - eps (1 - x1^2) x2.
    """
    x1, x2 = sp.symbols("x1 x2", real=True)
    eps = sp.Symbol("epsilon", positive=True)
    f = [x2, -x1 + eps * (1 - x1**2) * x2]
    g = [0, 1]
    assert build_fl(f, g, x1, [x1, x2], [eps]).relative_degree == 2
    fl = build_fl(f, g, x2, [x1, x2], [eps])
    assert fl.relative_degree == 1 and fl.internal_dynamics_order == 1
    assert sp.simplify(fl.alpha - (x1 - eps * (1 - x1**2) * x2)) == 0


def test_builder_linear_chain_relative_degree():
    """x' = A x + b u with A = shift(3), b = e3: y = x1 -> r = 3, y = x2 -> 2, y = x3 -> 1 (c A^k b)."""
    x = sp.symbols("x1:4", real=True)
    f = [x[1], x[2], 0]
    g = [0, 0, 1]
    assert [build_fl(f, g, x[i], x).relative_degree for i in range(3)] == [3, 2, 1]


def test_builder_hidden_zero_is_proved_by_simplify():
    """L_g h = cos^2 + sin^2 - 1 is structurally non-zero but simplifies to 0: r must be 2."""
    x1, x2 = sp.symbols("x1 x2", real=True)
    h = x1 + (sp.cos(x2) ** 2 + sp.sin(x2) ** 2) * x2 - x2  # = x1, written awkwardly
    fl = build_fl([x2, 0], [0, 1], h, [x1, x2])
    assert fl.relative_degree == 2


def test_builder_rejects_bad_input():
    x1, x2 = sp.symbols("x1 x2", real=True)
    with pytest.raises(GtsctlInputError, match="no relative degree"):
        build_fl([x2, 0], [0, 0], x1, [x1, x2])  # g = 0: u never reaches y
    with pytest.raises(GtsctlInputError, match="2 states"):
        build_fl([x2], [0, 1], x1, [x1, x2])
    fl = build_fl([x2, 0], [0, 1], x1, [x1, x2])
    with pytest.raises(GtsctlInputError, match="x has 3 entries"):
        fl.numeric().terms([1.0, 2.0, 3.0], [])


def test_smooth_model_rejects_bad_branch():
    with pytest.raises(GtsctlInputError, match="branch = 3"):
        smooth_model_symbolic(TABLE1, 3)
    with pytest.raises(GtsctlInputError, match="not a GearboxParams"):
        smooth_model_symbolic({"rho": 20.0}, 1)
    with pytest.raises(GtsctlInputError, match="without params"):
        smooth_model_symbolic(None, 1).param_values(0.1)


def test_missing_sympy_message(monkeypatch):
    """Without sympy the builder says how to install it (one line, a GtsctlInputError)."""
    monkeypatch.setitem(sys.modules, "sympy", None)  # makes `import sympy` raise ImportError
    with pytest.raises(MissingDependencyError, match=r"pip install 'gtsctl\[symbolic\]'") as info:
        _sympy()
    assert isinstance(info.value, GtsctlInputError) and isinstance(info.value, ImportError)
    assert "\n" not in str(info.value)


def test_numeric_ts_matches_backlash(models):
    """The lambdified z3 = (-c_l x2 + k_g Ts)/J_l uses the overflow-free Ts (rho = 1e4, |q| = 1)."""
    m, _, num = models[1]
    prm = TABLE1.replace(rho=1e4)
    p = prm.vector()
    for q in (-1.0, -0.0015, 0.0, 0.0005, 1.0):
        x = [0.0, 0.0, q, 0.1]
        z3 = float(num.terms(x, _values(m, prm, 0.1))[2])
        Ts = smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho)
        assert z3 == pytest.approx(p.k_g * Ts / p.J_l, rel=1e-14, abs=1e-300)
