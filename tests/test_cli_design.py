"""Tests of ``gtsctl design`` through ``gtsctl.cli.main([...])``.

Expected gains: hand-expanded polynomials, as in tests/test_design.py:
(s+3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81;
(s^2 + 4 s + 5)(s^2 + 10 s + 25) = s^4 + 14 s^3 + 70 s^2 + 150 s + 125.
"""

import json

import pytest

from gtsctl.cli import main


def _run(capsys, *argv):
    code = main(["design", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv", [["--poles", "-3"], ["--poles=-3"], ["--poles=-3,-3,-3,-3"], []])
def test_paper_design_text(capsys, argv):
    code, out, err = _run(capsys, *argv)
    assert code == 0 and err == ""
    assert "k        : [81, 108, 54, 12]" in out
    assert "M        : 81 " in out
    assert "charpoly : s^4 + 12 s^3 + 54 s^2 + 108 s + 81" in out
    assert "check    :" in out and "ok" in out


def test_space_separated_negative_decimal(capsys):
    """argparse takes '-3.5' as a value (it looks like a negative number): (s+3.5)^4."""
    code, out, _ = _run(capsys, "--poles", "-3.5")
    assert code == 0
    # 3.5^4 = 150.0625, 4*3.5^3 = 171.5, 6*3.5^2 = 73.5, 4*3.5 = 14
    assert "k        : [150.0625, 171.5, 73.5, 14]" in out


def test_complex_poles_json(capsys):
    code, out, err = _run(capsys, "--poles=-2+1j,-2-1j,-5,-5", "--json")
    assert code == 0 and err == ""
    assert out.count("\n") == 1  # one JSON object on one line
    obj = json.loads(out)
    assert obj["poles"] == [[-2.0, 1.0], [-2.0, -1.0], [-5.0, 0.0], [-5.0, 0.0]]
    assert obj["k"] == [125.0, 150.0, 70.0, 14.0]
    assert obj["M"] == 125.0
    assert obj["charpoly"] == [1.0, 14.0, 70.0, 150.0, 125.0]
    assert 0.0 <= obj["check_residual"] <= obj["check_tol"]


def test_spaces_inside_the_list(capsys):
    code, out, _ = _run(capsys, "--poles=-2 + 1j, -2 - 1j, -5, -5", "--json")
    assert code == 0 and json.loads(out)["k"] == [125.0, 150.0, 70.0, 14.0]


@pytest.mark.parametrize("argv, words", [
    (["--poles=-2+1j,-5,-5,-5"], "no conjugate"),
    (["--poles=1,2"], "not 2"),
    (["--poles=-1,-2,-3,-4,-5"], "not 5"),
    (["--poles=nan"], "not finite"),
    (["--poles=-1,-2,inf,-3"], "not finite"),
    (["--poles=abc"], "'abc' is not a number"),
    (["--poles=-1,,-2,-3"], "'' is not a number"),
    (["--poles=0,-1,-2,-3"], "s = 0"),
    (["--poles"], "expected at least one argument"),
])
def test_bad_input_one_line_exit_2(capsys, argv, words):
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and words in err
    assert "Traceback" not in err


def test_right_half_plane_warns_one_line_exit_0(capsys):
    code, out, err = _run(capsys, "--poles=1j,-1j,-1,-2", "--json")
    assert code == 0
    assert err.count("\n") == 1 and err.startswith("gtsctl design: warning:") and "Re >= 0" in err
    # (s^2 + 1)(s^2 + 3 s + 2) = s^4 + 3 s^3 + 3 s^2 + 3 s + 2
    assert json.loads(out)["k"] == [2.0, 3.0, 3.0, 3.0]


def test_help_has_example(capsys):
    code, out, _ = _run(capsys, "--help")
    assert code == 0
    assert "gtsctl design --poles -3" in out
    assert "--poles=-2+1j,-2-1j,-5,-5" in out


def test_listed_in_top_level_help(capsys):
    assert main(["--help"]) == 0
    assert "design" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [["--poles", "-2", "-3", "-4", "-5"], ["--poles=-2,-3,-4,-5"],
                                  ["--poles", "-2,-3", "-4", "-5"], ["--json", "--poles", "-2", "-3", "-4", "-5"]])
def test_space_separated_poles(capsys, argv):
    """Space- and comma-separated poles give the same design: prod(s + i) for i = 2..5
    = s^4 + 14 s^3 + 71 s^2 + 154 s + 120 (hand expansion), so k = [120, 154, 71, 14], M = 120."""
    code, out, _ = _run(capsys, *argv, *([] if "--json" in argv else ["--json"]))
    assert code == 0
    obj = json.loads(out)
    assert obj["k"] == [120.0, 154.0, 71.0, 14.0] and obj["M"] == 120.0


def test_space_separated_complex_poles(capsys):
    code, out, _ = _run(capsys, "--poles", "-2+1j", "-2-1j", "-5", "-5", "--json")
    assert code == 0
    assert json.loads(out)["poles"] == [[-2.0, 1.0], [-2.0, -1.0], [-5.0, 0.0], [-5.0, 0.0]]


def test_design_imports_neither_control_nor_scipy():
    """gtsctl design computes a polynomial: it must not pay for python-control's import."""
    import subprocess
    import sys

    code = ("import sys; from gtsctl.cli import main; rc = main(['design', '--poles', '-3']); "
            "print('heavy', sorted(m for m in ('control', 'scipy', 'matplotlib') if m in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "heavy []" in res.stdout
