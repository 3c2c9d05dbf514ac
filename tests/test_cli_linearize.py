"""``gtsctl linearize``: exit codes, JSON contents, human output.

Expected numbers are hand values with Table 1 (see tests/test_linearize.py for derivations).
"""

import json

import numpy as np
import pytest

from gtsctl.cli import main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_json_contact_point(capsys):
    d = _json(capsys, ["linearize", "--plant", "physical", "--at", "0,0.2,0.017,1", "--tau", "0.1048", "--json"])
    assert d["nondifferentiable"] is False and d["one_sided"] is None
    # Hand (eq. 1, right flank): A[1] = [-15, -0.24, 3, 0], A[3] = [150, 0, -30, -10], B[3] = 100 (rtol 1e-12).
    np.testing.assert_allclose(d["A"][1], [-15, -0.24, 3, 0], rtol=1e-12)
    np.testing.assert_allclose(d["A"][3], [150, 0, -30, -10], rtol=1e-12, atol=1e-12)
    assert d["B"] == [[0.0], [0.0], [0.0], [100.0]]
    assert np.shape(d["C"]) == (6, 4) and np.shape(d["D"]) == (6, 1)
    assert d["outputs"] == ["theta_l", "omega_l", "theta_m", "omega_m", "q", "T_mesh"]
    ev = np.array(d["eigenvalues"])
    assert ev.shape == (4, 2)
    # Hand: roots of (J_m s^2 + c_m s + k_r)(J_l s^2 + c_l s + k_g^2 k_r) - k_g^2 k_r^2 (np.roots), atol 1e-9.
    den = np.polysub(np.polymul([0.01, 0.1, 0.3], [0.5, 0.12, 7.5]), [2.25])
    np.testing.assert_allclose(np.sort_complex(ev[:, 0] + 1j * ev[:, 1]), np.sort_complex(np.roots(den)), atol=1e-9)
    assert d["tau_to_theta_l"]["responds"] is True
    assert d["tau_to_theta_l"]["gain"] == pytest.approx(300.0, rel=1e-12)  # k_g k_r/(J_m J_l)


def test_json_nondifferentiable_point_has_one_sided(capsys):
    d = _json(capsys, ["linearize", "--plant", "smooth", "--at", "0,0,0,0", "--json"])
    assert isinstance(d["nondifferentiable"], list) and d["nondifferentiable"][0].startswith("omega_m = 0")
    assert d["A"] is None and d["eigenvalues"] is None
    assert set(d["one_sided"]) == {"omega_m<0", "omega_m>0"}
    for side in d["one_sided"].values():
        # Hand: -b1/B = 2.2/0.03 = 73.33 on both sides (no -5e7 finite-difference spike).
        assert side["A"][3][3] == pytest.approx(2.2 / 0.03, rel=1e-12)
        assert np.shape(side["eigenvalues"]) == (4, 2)


def test_json_numeric_method_flags_too(capsys):
    d = _json(capsys, ["linearize", "--plant", "hybrid4", "--at", "0,0,0,0", "--jacobian", "numeric", "--json"])
    assert d["jacobian"] == "numeric" and d["nondifferentiable"]


def test_trim_option(capsys):
    d = _json(capsys, ["linearize", "--plant", "hybrid4", "--at", "0,0,0.01,1", "--trim", "--json"])
    assert d["trim"]["kind"] == "steady rotation"
    assert d["tau"] == pytest.approx(0.6615, abs=1e-10)  # hand: a2 + b2 + c_l/k_g^2
    # hand (E4): poles 0 and -(b2 + c_l/k_g^2)/J_r = -(0.1 + 0.0048)/0.03 = -3.49333...; rel 1e-12: rounding
    assert d["tau_to_theta_l"]["poles"] == [[0.0, 0.0], [pytest.approx(-0.1048 / 0.03, rel=1e-12), 0.0]]


def test_trim_failure_is_exit_3(capsys):
    # Trim guessed inside the gap: find_operating_point returns None states -> numerical failure.
    assert main(["linearize", "--plant", "physical", "--at", "0,0,0,1", "--trim"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "returned None" in err and "physical plant" in err


def test_human_output_gap_and_contact(capsys):
    assert main(["linearize", "--plant", "physical", "--at", "0,0,0,0"]) == 0
    out = capsys.readouterr().out
    assert "differentiable here" in out and "theta_l/tau = 0" in out and "does not respond" in out
    assert main(["linearize", "--plant", "physical", "--at", "0,0.2,0.017,1", "--tau", "0.1048"]) == 0
    out = capsys.readouterr().out
    assert "eigenvalues [1/s]:" in out and "theta_l/tau = (300)" in out and "T_mesh" in out


def test_human_output_nondifferentiable(capsys):
    assert main(["linearize", "--plant", "physical", "--friction", "two-line", "--at", "0,0,0.001,0.5",
                 "--tau", "0.6"]) == 0
    out = capsys.readouterr().out
    assert "NOT differentiable here:" in out and "right corner of the exact dead zone" in out
    assert "[q<alpha_r]" in out and "[q>alpha_r]" in out


@pytest.mark.parametrize("argv,needle", [
    (["--plant", "smooth", "--at", "1,2,3"], "must be 4 comma-separated numbers"),
    (["--plant", "smooth", "--at", "0,0,0,nan"], "not a finite number"),
    (["--plant", "nope", "--at", "0,0,0,0"], "invalid choice"),
    (["--plant", "smooth", "--at", "0,0,0,0", "--friction", "stribeck"], "friction = 'stribeck'"),
    (["--plant", "smooth", "--at", "0,0,0,0", "--tau", "x"], "'x' is not a number"),
    (["--plant", "smooth", "--at", "0,0,0,0", "--params", "/nonexistent.toml"], "cannot read parameter file"),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, needle):
    assert main(["linearize", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_help_has_epilog_example(capsys):
    assert main(["linearize", "--help"]) == 0
    out = capsys.readouterr().out
    assert "gtsctl linearize --plant physical --at" in out


@pytest.mark.parametrize("fmt", [[], ["--json"]])
def test_numeric_jacobian_lost_to_cancellation_is_exit_3(capsys, fmt):
    # Issue 21: at tau = 1e200 xdot[omega_m] = tau/J_m = 1e202, and a step of ~1e-5 in the state changes it
    # far below its rounding (eps * 1e202 ~ 2e186): the omega_m row of A came out as zeros, exit 0, where the
    # hand value (eq. 1, right flank, tests/test_linearize.py) is [150, 0, -30, -10].  Now one line, exit 3,
    # naming the torque, --tau and the cancellation; nothing on stdout.  The analytic method is exact there.
    argv = ["linearize", "--plant", "physical", "--at", "0,0,0.01,1", "--tau", "1e200"]
    assert main([*argv, "--jacobian", "numeric", *fmt]) == 3
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err.count("\n") == 1 and "Traceback" not in cap.err
    assert "numerical failure" in cap.err and "cancellation" in cap.err and "tau = 1e+200" in cap.err
    assert "--tau" in cap.err and "analytic" in cap.err
    d = _json(capsys, [*argv, "--json"])
    np.testing.assert_allclose(d["A"][3], [150, 0, -30, -10], rtol=1e-12, atol=1e-12)  # hand, exact in floats
