"""Lab 7's synthetic rig and what the lab says about it: the truth hidden, the fit and the designs as stated.

The lab's prose (notebooks/make_labs.py, lab7_identification) states what the plans promise, what the
fit's residuals are and how the two designs end on the rig of seed 7; each statement is checked here.
"""

import math

import numpy as np
import pytest

import gtsctl
from gtsctl.identify import excitation, expected_intervals, fit_record
from gtsctl.labs import checks as C
from gtsctl.labs.rig import RANGES, Rig, truth_of

SEED = 7  # the lab's rig
FREE = tuple(RANGES)


def test_rig_hides_its_parameters():
    rig = Rig(seed=SEED)
    truth = truth_of(rig)
    shown = repr(rig) + str(rig)
    for name in FREE:
        value = getattr(truth, name)
        lo, hi = RANGES[name]
        assert lo <= value <= hi
        assert f"{value:.3g}" not in shown and f"{value:g}" not in shown
    # the other parameters are Table 1's, and the truth differs from it in every unknown
    assert truth.replace(**{n: getattr(gtsctl.TABLE1, n) for n in FREE}) == gtsctl.TABLE1
    assert all(getattr(truth, n) != getattr(gtsctl.TABLE1, n) for n in FREE)
    # seeded: the same seed, the same rig and the same record
    t, tau = excitation("chirp", t_final=0.2)
    a, b = rig.measure(t, tau), Rig(seed=SEED).measure(t, tau)
    assert all(np.array_equal(a.measured[k], b.measured[k]) for k in a.measured)
    assert truth_of(Rig(seed=SEED + 1)) != truth
    # a loop tried on the rig: its parameter rows are blanked
    res = rig.run_batch(gtsctl.FastClosedLoop("physical", friction="stribeck"))
    assert np.isnan(res.plant_rows).all() and res.status.tolist() == [0]
    with pytest.raises(gtsctl.GtsctlInputError, match="physical plant with stribeck friction"):
        rig.run_batch(gtsctl.FastClosedLoop("smooth"))


def test_plans_promise_what_the_lab_says():
    # "The gap is the least certain parameter: every kind promises it to under a percent, and every other
    # parameter at least fifty times better"
    for kind in ("chirp", "prbs", "steps"):
        e = expected_intervals(*excitation(kind, t_final=2.0, tau_max=3.0), free=FREE)
        gap = min(e["alpha_r"]["relative"], e["alpha_l"]["relative"])
        others = max(e[n]["relative"] for n in ("J_l", "F_c", "F_s"))
        assert max(e["alpha_r"]["relative"], e["alpha_l"]["relative"]) < 0.01, (kind, e)
        assert 0.0 < others * 50 < gap, (kind, e)


@pytest.fixture(scope="module")
def lab_fit():
    rig = Rig(seed=SEED)
    record = rig.measure(*excitation("chirp", t_final=2.0, tau_max=3.0))
    return rig, fit_record(record, free=FREE)


def test_the_fit_of_the_lab(lab_fit):
    rig, fit = lab_fit
    truth = truth_of(rig)
    # every 95 % interval holds the truth (the rig of seed 7; coverage over 100 rigs: README, about 95 %)
    for i, name in enumerate(fit.free):
        assert fit.ci_low[i] <= getattr(truth, name) <= fit.ci_high[i], name
    # "the residuals are at the level of the encoders' quantization (one count over sqrt(12))"
    step = 2 * math.pi / 2 ** 16
    assert step == pytest.approx(9.6e-5, rel=5e-3)
    for name, rms in fit.rms.items():
        assert 0.7 * step / math.sqrt(12) < rms < 1.5 * step / math.sqrt(12), (name, rms)
    # "here the Coulomb and static levels" are the correlated pair the notes name
    assert any(n.startswith("F_c and F_s: correlation") for n in fit.notes), fit.notes
    # the instructor's answers of exercises 2 and 3 are what the checks expect
    assert C.check_widest_interval("alpha_r", fit).ok
    assert C.check_table1_in_interval(False, fit, "alpha_l").ok


def test_the_designs_on_the_rig(lab_fit):
    rig, fit = lab_fit
    lines = C._lines_by_hand(fit.params)
    # the check's tangents are the library's two_line_from_stribeck at 10 v_s (an independent implementation)
    from gtsctl.params import two_line_from_stribeck

    p = fit.params
    lib = two_line_from_stribeck(p.F_c, p.F_s, p.F_v, p.v_s, v_max=10 * p.v_s)
    assert [lines[k] for k in ("a1", "b1", "a2", "b2")] == pytest.approx(list(lib), rel=1e-12)
    err = {}
    for name, design in (("table1", gtsctl.TABLE1), ("fitted", p.replace(**lines))):
        loop = gtsctl.FastClosedLoop("physical", friction="stribeck", design_params=design, sign_at_rest="torque")
        res = rig.run_batch(loop)
        err[name] = abs(float(res.r[0] - res.theta_l[0, -1]))
    # the summary: "ends within a milliradian of r on the rig; the law designed on Table 1 misses by ten times
    # that or more"
    assert err["fitted"] < 1e-3 and err["table1"] > 10 * err["fitted"], err
    assert C.check_better_design("fitted", rig, fit).ok and not C.check_better_design("table1", rig, fit).ok


def test_lab7_checks_reject_wrong_answers(lab_fit):
    rig, fit = lab_fit
    # exercise 1: below F_s = 1.5 N m the motor stays stuck; at 3 N m it moves (PlanExplorer's info says the same)
    assert C.check_planned_motion(False, tau_max=1.0).ok and not C.check_planned_motion(True, tau_max=1.0).ok
    assert C.check_planned_motion(True, tau_max=3.0).ok
    assert "True or False" in C.check_planned_motion("no", tau_max=1.0).message
    assert not C.check_widest_interval("J_l", fit).ok
    assert "one of the choices" in C.check_widest_interval("gap", fit).message
    assert "one of the choices" in C.check_better_design("both", rig, fit).message

    def right(fit):
        from gtsctl.params import two_line_from_stribeck

        p = fit.params
        lines = two_line_from_stribeck(p.F_c, p.F_s, p.F_v, p.v_s, v_max=10 * p.v_s)
        return p.replace(a1=lines.a1, b1=lines.b1, a2=lines.a2, b2=lines.b2)

    assert C.check_design_code(right, fit).ok, C.check_design_code(right, fit)
    wrongs = {
        "Table 1's lines": (lambda fit: fit.params, "a1 = 1.5 N m"),
        "Table 1": (lambda fit: gtsctl.TABLE1.replace(**C._lines_by_hand(fit.params)), "J_l = 0.5 is not the fitted"),
        "the lines only": (lambda fit: C._lines_by_hand(fit.params), "returned a dict"),
        "not done": (lambda fit: None, "returns None"),
        "called": (right(fit), "not a function"),
    }
    for name, (func, said) in wrongs.items():
        res = C.check_design_code(func, fit)
        assert not res.ok and said in res.message and res.hint, (name, res)
