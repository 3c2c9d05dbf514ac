"""`gtsctl params`: validated parameters at the shell, one-line errors with exit status 2."""

import json

from gtsctl.cli import main


def test_params_json(capsys):
    assert main(["params", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # Source: Table 1 (J_l) and eq. 6 (v_sw = 0.9433/2.3); rel 1e-9.
    assert out["J_l"] == 0.5
    assert abs(out["v_sw"] - 0.9433 / 2.3) < 1e-9


def test_params_bad_toml_exit_2_one_line(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text("J_m = -0.01\n")
    assert main(["params", "--params", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "J_m" in err and "Traceback" not in err


def test_params_toml_syntax_error_exit_2(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text("J_m = = 1\n")
    assert main(["params", "--params", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "TOML syntax error" in err


def test_unknown_subcommand_exit_2(capsys):
    assert main(["no-such-command"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
