"""gtsctl.identify and `gtsctl fit` / `gtsctl experiment` (issue 20, items 2-4).

References: synthetic records from known parameters (gtsctl.identify.design.synthesize: the
truth is drawn away from the fit's start, Table 1); the encoders' quantization noise
2 pi / 65536 / sqrt(12) = 2.77e-5 rad, the residual RMS a correct model reaches; the
record's own torque sign (a torque that never reverses never sends q to the left flank).
"""

import json
import math

import numpy as np
import pytest

from gtsctl.cli import main
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.identify import excitation, fit_record, load_record, record_from_arrays, synthesize
from gtsctl.params import FIELDS, TABLE1, load_params

pytest.importorskip("numba")

QUANT_SD = 2 * math.pi / 2 ** 16 / math.sqrt(12.0)  # rad
TRUE = TABLE1.replace(J_l=0.45, c_l=0.1, alpha_r=0.0012, alpha_l=0.0025, F_s=1.6)


@pytest.fixture(scope="module")
def chirp_record():
    t, tau = excitation("chirp", t_final=2.0, tau_max=3.0, rate=1000.0)
    return synthesize(t, tau, TRUE, rng=np.random.default_rng(7))


@pytest.fixture(scope="module")
def fitted(chirp_record):
    return fit_record(chirp_record)  # default 8 free parameters, start Table 1


def test_round_trip_recovers_the_gap(fitted):
    p = fitted.params
    # the bound on the gap: relative error <= 5 % at the default experiment
    assert abs(p.alpha_r - TRUE.alpha_r) / TRUE.alpha_r <= 0.05
    assert abs(p.alpha_l - TRUE.alpha_l) / TRUE.alpha_l <= 0.05
    for name in ("J_l", "F_s", "c_l"):
        assert getattr(p, name) == pytest.approx(getattr(TRUE, name), rel=0.01)
    # a correct model leaves the quantization noise: RMS within 20 % of 2.77e-5 rad
    for name, rms in fitted.rms.items():
        assert rms == pytest.approx(QUANT_SD, rel=0.2), name
    assert fitted.notes == ()  # every free parameter determined by this record


def test_result_table_and_json(fitted):
    d = fitted.to_dict()
    assert set(d["parameters"]) == set(fitted.free) and len(fitted.free) == 8
    for name, e in d["parameters"].items():
        assert e["ci95"][0] < e["estimate"] < e["ci95"][1] and e["stderr"] > 0
    corr = np.array(d["correlation"])
    np.testing.assert_allclose(corr, corr.T, atol=1e-6)
    np.testing.assert_allclose(np.diag(corr), 1.0)
    assert "alpha_r" in fitted.table()
    json.dumps(d, allow_nan=False)


def test_to_toml_is_what_simulate_reads(fitted, tmp_path):
    path = tmp_path / "fitted.toml"
    path.write_text(fitted.to_toml())
    back = load_params(path)
    assert all(getattr(back, f) == getattr(fitted.params, f) for f in FIELDS)  # repr floats: exact


def test_a_record_that_never_breaks_away_names_what_it_misses():
    # a torque ramp to 1.2 N m < F_s = 1.6 N m: the motor never leaves rest, q stays 0, in the gap
    t = np.arange(501) * 1e-3
    rec = synthesize(t, 1.2 * t / t[-1], TRUE, torque_noise=0.0, rng=np.random.default_rng(1))
    res = fit_record(rec, free=("alpha_r", "alpha_l", "F_s"))
    text = " ".join(res.notes)
    assert "alpha_l: the record never crosses the gap to the left flank" in text
    assert "alpha_r: the record never reaches the right flank" in text
    assert "F_s: " in text and not np.isfinite(res.stderr).any()  # no column of the Jacobian moves


def test_two_line_model_on_stribeck_data_shows_its_misfit(chirp_record):
    # the Stribeck rig fitted with the two-line friction: the residual is well above the noise
    res = fit_record(chirp_record, friction="two-line", free=("J_l", "c_l", "alpha_r", "alpha_l", "a1", "b1"))
    assert res.rms["theta_m"] > 5 * QUANT_SD


@pytest.mark.parametrize("text, words", [
    ("t,theta_m\n" + "".join(f"{k},0\n" for k in range(30)), "no column 'tau'"),
    ("t,tau,theta_m\n" + "".join(f"{k % 25},0,0\n" for k in range(30)), "time does not increase at row 26"),
    ("t,tau,theta_m\n" + "".join(f"{k},{'nan' if k == 3 else 0},0\n" for k in range(30)),
     "column 'tau' row 4 is nan"),
    ("t,tau,theta_m\n" + "".join(f"{k},0,0\n" for k in range(5)), "5 samples is too short"),
    ("t,tau\n" + "".join(f"{k},0\n" for k in range(30)), "no measured signal"),
])
def test_bad_records_are_one_line(tmp_path, text, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(GtsctlInputError, match=words):
        load_record(path)


def test_cli_bad_record_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text("t,theta_m\n" + "".join(f"{k},0\n" for k in range(30)))
    assert main(["fit", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no column 'tau'" in err[0]


def test_cli_fit_json_out_and_no_convergence(tmp_path, capsys, chirp_record):
    path = tmp_path / "rig.csv"
    cols = {"t": chirp_record.t, "tau": chirp_record.tau, **chirp_record.measured}
    rows = "\n".join(",".join(repr(float(v)) for v in row) for row in zip(*cols.values()))
    path.write_text(",".join(cols) + "\n" + rows + "\n")
    out = tmp_path / "p.toml"
    assert main(["fit", str(path), "--free", "alpha_r,alpha_l", "--json", "--out", str(out)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d["parameters"]) == {"alpha_r", "alpha_l"}
    assert load_params(out).alpha_l == pytest.approx(d["parameters"]["alpha_l"]["estimate"], rel=1e-15)
    assert main(["fit", str(path), "--free", "alpha_r,alpha_l", "--max-nfev", "1"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "did not converge" in err[0]


def test_cli_experiment_writes_an_input_and_a_record(tmp_path, capsys):
    a = tmp_path / "input.csv"
    assert main(["experiment", "--kind", "steps", "--t-final", "0.8", "--out", str(a), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["columns"] == ["t", "tau"] and d["samples"] == 801
    b = tmp_path / "rig.csv"
    assert main(["experiment", "--kind", "prbs", "--t-final", "0.5", "--out", str(b), "--simulate"]) == 0
    rec = load_record(b)
    assert rec.outputs == ("theta_l", "theta_m") and rec.n == 501
    step = 2 * math.pi / 2 ** 16
    np.testing.assert_allclose(rec.measured["theta_m"] / step, np.round(rec.measured["theta_m"] / step), atol=1e-6)


def test_fit_refuses_a_parameter_the_plant_does_not_use(chirp_record):
    with pytest.raises(GtsctlInputError, match="free parameter 'k_r' does not act on the hybrid4 plant"):
        fit_record(chirp_record, plant="hybrid4", free=("k_r",))


def test_record_from_arrays_names_the_length():
    with pytest.raises(GtsctlInputError, match="column 'theta_m' has 19 values, t has 20"):
        record_from_arrays(np.arange(20.0), np.zeros(20), theta_m=np.zeros(19))


def test_non_convergence_is_a_numerical_error(chirp_record):
    with pytest.raises(GtsctlNumericalError, match="did not converge"):
        fit_record(chirp_record, free=("alpha_r",), max_nfev=1)


def test_expected_intervals_match_the_fit(fitted, chirp_record):
    # planned at the truth with the quantization noise 2.77e-5 rad, before "measuring", against the
    # fit's half-widths from the residual variance: the same Jacobian idea from independent noise
    # levels; they must agree within a factor 2 (measured: within 25 % on a 3 s chirp)
    from gtsctl.identify import expected_intervals

    e = expected_intervals(chirp_record.t, chirp_record.tau, TRUE)
    for i, name in enumerate(fitted.free):
        fit_half = 0.5 * (fitted.ci_high[i] - fitted.ci_low[i])
        assert 0.5 <= fit_half / e[name]["ci95_halfwidth"] <= 2.0, name


# ---- the singular-value note on combinations (hand-built Jacobians: the SVD by hand) ----------------


def test_two_parameters_acting_through_their_sum_leave_their_difference_open():
    # equal columns c: J = [c, c] has singular values sqrt(2)|c| along (1, 1)/sqrt(2) and 0 along
    # (1, -1)/sqrt(2): the difference is the open combination, components 0.71
    from gtsctl.identify.result import combination_notes

    c = np.linspace(0.0, 30.0, 50)
    sv, notes = combination_notes(["J_m", "J_l"], np.column_stack([c, c]))
    assert sv[0] == pytest.approx(math.sqrt(2.0) * np.linalg.norm(c), rel=1e-12) and sv[1] < 1e-9
    assert len(notes) == 1 and notes[0].startswith("the combination 0.71 J_m - 0.71 J_l (relative changes)")


def test_three_parameters_where_one_is_the_sum_of_the_others():
    # columns a, b, a + b with a, b orthogonal: the null vector is (1, 1, -1)/sqrt(3), components 0.58;
    # each pair alone is determined (no other note)
    from gtsctl.identify.result import combination_notes

    a, b = np.zeros(40), np.zeros(40)
    a[:20], b[20:] = 5.0, 7.0
    sv, notes = combination_notes(["F_c", "F_s", "F_v"], np.column_stack([a, b, a + b]))
    assert sv[-1] < 1e-9 and len(notes) == 1
    assert notes[0].startswith("the combination 0.58 F_c + 0.58 F_s - 0.58 F_v")


def test_a_well_determined_record_has_no_combination_note():
    # orthogonal columns of norms 3 and 40 (above SINGULAR_LIMIT = 1): singular values 40, 3, nothing open;
    # a column of norm 0.5 alone is one parameter, not a combination (identifiability_notes reports it)
    from gtsctl.identify.result import SINGULAR_LIMIT, combination_notes

    J = np.zeros((30, 3))
    J[0, 0], J[1, 1], J[2, 2] = 3.0, 40.0, 0.5
    sv, notes = combination_notes(["J_l", "c_l", "k_r"], J)
    assert sv.tolist() == [40.0, 3.0, 0.5] and sv[2] < SINGULAR_LIMIT and notes == ()


def test_a_plan_that_never_moves_the_motor_determines_nothing():
    # a 1 N m chirp against Stribeck's breakaway F_s = 1.5 N m (Table 1): the motor never leaves rest,
    # the record is the same for every nearby parameter set, so every interval is infinite (was 0:
    # "perfectly determined", from the pseudo-inverse of a zero matrix)
    from gtsctl.identify.design import expected_intervals

    e = expected_intervals(*excitation("chirp", t_final=0.5, tau_max=1.0), free=("J_l", "alpha_r", "F_s"))
    assert all(math.isinf(v["relative"]) and math.isinf(v["stderr"]) for v in e.values()), e
    moving = expected_intervals(*excitation("chirp", t_final=0.5, tau_max=3.0), free=("J_l", "alpha_r", "F_s"))
    assert all(math.isfinite(v["relative"]) for v in moving.values()), moving
