"""Gearbox parameters: Table 1 preset, dict/TOML round trips and validation."""

import dataclasses
import math

import pytest

from gtsctl.errors import GtsctlInputError
from gtsctl.params import FIELDS, TABLE1, GearboxParams, load_params


def test_table1_values():
    # Source: Table 1 of the paper, copied value by value (exact).
    expected = dict(J_m=0.01, J_l=0.5, k_g=5.0, c_m=0.1, c_l=0.12, k_r=0.3, k_l=0.2,
                    alpha_r=0.001, alpha_l=0.002, rho=20.0, a1=1.5, b1=-2.2, a2=0.5567, b2=0.1)
    for key, value in expected.items():
        assert getattr(TABLE1, key) == value, key


def test_v_sw_from_eq6():
    # Hand: (a1 - a2)/(b2 - b1) = 0.9433/2.3 = 0.410130434... (eq. 6, erratum E5); rel 1e-12.
    assert TABLE1.v_sw == pytest.approx(0.9433 / 2.3, rel=1e-12)
    assert TABLE1.v_sw == pytest.approx(0.41013043478, rel=1e-10)


def test_reflected_inertia():
    # Hand: J_m + J_l/k_g^2 = 0.01 + 0.5/25 = 0.03 (erratum E4); rel 1e-12.
    assert TABLE1.J_reflected == pytest.approx(0.03, rel=1e-12)


def test_dict_round_trip_and_vector_order():
    d = TABLE1.to_dict()
    assert list(d) == list(FIELDS)
    assert GearboxParams.from_dict(d) == TABLE1
    assert tuple(TABLE1.vector()) == tuple(d.values())


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        TABLE1.J_m = 1.0  # type: ignore[misc]


def test_toml_partial_keeps_table1(tmp_path):
    f = tmp_path / "g.toml"
    f.write_text("J_l = 0.8\nalpha_r = 0.004\nk_g = 7\n")
    prm = load_params(f)
    assert (prm.J_l, prm.alpha_r, prm.k_g) == (0.8, 0.004, 7.0)
    assert prm.replace(J_l=0.5, alpha_r=0.001, k_g=5.0) == TABLE1


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("J_x = 1\n", "'J_x'"),                 # unknown key
        ('J_m = "heavy"\n', "J_m = 'heavy'"),   # not a number
        ("J_m = true\n", "J_m = True"),         # bool is not a number
        ("J_l = nan\n", "J_l = nan"),           # NaN
        ("k_r = inf\n", "k_r = inf"),           # inf
        ("J_m = 0\n", "J_m = 0.0"),             # non-positive inertia
        ("J_l = -1\n", "J_l = -1.0"),
        ("k_g = 0\n", "k_g = 0.0"),             # non-positive gear ratio
        ("k_l = -0.2\n", "k_l = -0.2"),         # non-positive stiffness
        ("rho = 0\n", "rho = 0.0"),             # non-positive rho
        ("alpha_l = -0.001\n", "alpha_l = -0.001"),  # negative gap
        ("J_m = [\n", "TOML syntax error"),
        ("b2 = -2.2\n", "v_sw"),                # lines parallel: eq. 6 undefined
    ],
)
def test_toml_bad_values_name_the_field(tmp_path, text, fragment):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(GtsctlInputError) as err:
        load_params(f)
    msg = str(err.value)
    assert fragment in msg
    assert "\n" not in msg


def test_range_is_named():
    with pytest.raises(GtsctlInputError, match=r"must be > 0"):
        GearboxParams(J_m=-1.0)
    with pytest.raises(GtsctlInputError, match=r"must be >= 0"):
        GearboxParams(alpha_r=-1e-3)


def test_zero_gap_is_allowed():
    assert GearboxParams(alpha_r=0.0, alpha_l=0.0).alpha_r == 0.0


def test_missing_file_and_unknown_preset(tmp_path):
    with pytest.raises(GtsctlInputError, match="cannot read"):
        load_params(tmp_path / "nope.toml")
    with pytest.raises(GtsctlInputError, match="unknown preset"):
        load_params(None, preset="nope")


def test_integers_become_floats():
    prm = GearboxParams(k_g=3)
    assert isinstance(prm.k_g, float) and math.isclose(prm.k_g, 3.0)
