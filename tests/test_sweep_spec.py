"""gtsctl.sweep.spec: validation names the key; points are the grid product and seeded draws."""

import math

import numpy as np
import pytest

from gtsctl.errors import GtsctlInputError
from gtsctl.params import TABLE1
from gtsctl.sweep.spec import apply_parameters, first_difference, parse_spec


def _spec(**over):
    data = {"study": {"kind": "closed-loop", "plant": "hybrid4"},
            "parameters": {"gap": [0.001, 0.002]}}
    for k, v in over.items():
        data[k] = v
    return data


BAD = [
    # (what is wrong, spec, key the message must name)
    ("unknown top-level key", {**_spec(), "sweep": {}}, "sweep"),
    ("unknown study key", _spec(study={"kind": "closed-loop", "plannt": "hybrid4"}), "study.plannt"),
    ("unknown study kind", _spec(study={"kind": "open-loop"}), "study.kind"),
    ("unknown plant", _spec(study={"kind": "closed-loop", "plant": "rigid"}), "study.plant"),
    ("unknown parameter", _spec(parameters={"J_x": [1.0]}), "parameters.J_x"),
    ("unknown key in a parameter", _spec(parameters={"J_l": {"grid": [0.5], "step": 1}}), "parameters.J_l.step"),
    ("unknown base key", _spec(base={"Jl": 0.4}), "base.Jl"),
    ("empty grid", _spec(parameters={"J_l": []}), "parameters.J_l.grid"),
    ("empty linspace", _spec(parameters={"J_l": {"linspace": [0.4, 0.6, 0]}}), "parameters.J_l.linspace"),
    ("no parameters", _spec(parameters={}), "parameters"),
    ("grid value out of range", _spec(parameters={"J_l": [0.5, -0.1]}), "parameters.J_l.grid"),
    ("uniform below the valid range", _spec(parameters={"J_l": {"distribution": "uniform", "low": -0.1, "high": 1}},
                                            sampling={"seed": 1, "samples": 3}), "parameters.J_l.low"),
    ("uniform reaching 0 of a positive field", _spec(parameters={"k_r": {"distribution": "uniform", "low": 0.0,
                                                                          "high": 1}},
                                                     sampling={"seed": 1, "samples": 3}), "parameters.k_r.low"),
    ("relative error below -100 %", _spec(parameters={"J_l_error": {"distribution": "uniform", "low": -1.5,
                                                                     "high": 0.2}},
                                          sampling={"seed": 1, "samples": 3}), "parameters.J_l_error.low"),
    ("untruncated normal on a positive field", _spec(parameters={"J_l": {"distribution": "normal", "mean": 0.5,
                                                                          "std": 0.05}},
                                                     sampling={"seed": 1, "samples": 3}), "parameters.J_l.low"),
    ("low above high", _spec(parameters={"J_l": {"distribution": "uniform", "low": 0.6, "high": 0.4}},
                             sampling={"seed": 1, "samples": 3}), "parameters.J_l"),
    ("negative seed", _spec(parameters={"J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6}},
                            sampling={"seed": -1, "samples": 3}), "sampling.seed"),
    ("fractional seed", _spec(parameters={"J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6}},
                              sampling={"seed": 1.5, "samples": 3}), "sampling.seed"),
    ("text seed", _spec(parameters={"J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6}},
                        sampling={"seed": "abc", "samples": 3}), "sampling.seed"),
    ("boolean seed", _spec(parameters={"J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6}},
                           sampling={"seed": True, "samples": 3}), "sampling.seed"),
    ("missing seed", _spec(parameters={"J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6}},
                           sampling={"samples": 3}), "sampling.seed"),
    ("samples without a distribution", _spec(sampling={"samples": 3}), "sampling.samples"),
    ("two parameters setting one field", _spec(parameters={"gap": [0.001], "alpha_r": [0.002]}),
     "parameters.alpha_r"),
    ("unknown metric", _spec(study={"kind": "closed-loop", "metrics": ["overshoot"]}), "study.metrics"),
    ("plot of a parameter not swept", _spec(plot={"x": "J_l"}), "plot.x"),
    # the ends of a linspace are checked, and the valid values of one field are an interval:
    # b1 must stay below b2 = 0.1 (v_sw > 0, eq. 6), and 0.5 is the end beyond it
    ("linspace crossing b1 = b2", _spec(parameters={"b1": {"linspace": [-3.0, 0.5, 8]}}), "parameters.b1.linspace"),
    ("limit cycle without a gain", {"study": {"kind": "limit-cycle", "kp": 1.0, "ki": 0.2},
                                    "parameters": {"gap": [0.05]}}, "study.kd"),
    ("limit-cycle metric needing a simulation", {"study": {"kind": "limit-cycle", "kp": 1, "ki": 0.2, "kd": 0.02,
                                                           "metrics": ["sim_omega"]},
                                                 "parameters": {"gap": [0.05]}}, "study.metrics"),
]


@pytest.mark.parametrize("what, data, key", BAD, ids=[b[0] for b in BAD])
def test_a_malformed_spec_is_one_line_naming_the_key(what, data, key):
    with pytest.raises(GtsctlInputError) as exc:
        parse_spec(data)
    text = str(exc.value)
    assert "\n" not in text
    assert text.startswith(key + ":"), text


def test_grid_points_are_the_product_in_the_order_given():
    spec = parse_spec(_spec(parameters={"gap": [0.001, 0.002, 0.003], "J_l": {"linspace": [0.4, 0.6, 2]}}))
    pts = spec.points()
    assert spec.n_points == 6
    # gap varies slowest (numpy.meshgrid indexing='ij'), J_l fastest: written out by hand
    np.testing.assert_array_equal(pts["gap"], [0.001, 0.001, 0.002, 0.002, 0.003, 0.003])
    np.testing.assert_array_equal(pts["J_l"], [0.4, 0.6, 0.4, 0.6, 0.4, 0.6])


def test_draws_are_those_of_default_rng_with_the_seed():
    spec = parse_spec(_spec(parameters={"gap": [0.001, 0.002],
                                        "J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6},
                                        "k_r": {"distribution": "loguniform", "low": 0.1, "high": 1.0}},
                            sampling={"seed": 7, "samples": 5}))
    pts = spec.points()
    assert spec.n_points == 10
    rng = np.random.default_rng(7)  # the documented order: one parameter after the other
    np.testing.assert_array_equal(pts["J_l"], rng.uniform(0.4, 0.6, 10))
    np.testing.assert_array_equal(pts["k_r"], np.exp(rng.uniform(math.log(0.1), math.log(1.0), 10)))
    np.testing.assert_array_equal(pts["gap"], [0.001] * 5 + [0.002] * 5)
    np.testing.assert_array_equal(spec.points()["J_l"], pts["J_l"])  # same spec, same values


def test_truncated_normal_stays_inside_its_bounds():
    spec = parse_spec(_spec(parameters={"J_l": {"distribution": "normal", "mean": 0.5, "std": 0.2, "low": 0.3,
                                                "high": 0.7}}, sampling={"seed": 3, "samples": 2000}))
    v = spec.points()["J_l"]
    assert v.min() >= 0.3 and v.max() <= 0.7
    assert abs(np.mean(v) - 0.5) < 0.01  # symmetric truncation keeps the mean; 2000 draws: sd of mean ~0.003


def test_digest_ignores_the_plot_and_follows_the_seed():
    a = parse_spec(_spec(parameters={"J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6}},
                         sampling={"seed": 1, "samples": 3}))
    b = parse_spec(_spec(parameters={"J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6}},
                         sampling={"seed": 1, "samples": 3}, plot={"x": "J_l"}))
    c = parse_spec(_spec(parameters={"J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6}},
                         sampling={"seed": 2, "samples": 3}))
    assert a.digest == b.digest != c.digest
    assert first_difference(a.canonical(), c.canonical()) == "sampling.seed"
    # a default written out is the same spec
    d = parse_spec(_spec(study={"kind": "closed-loop", "plant": "hybrid4", "design": "nominal"},
                         parameters={"J_l": {"distribution": "uniform", "low": 0.4, "high": 0.6}},
                         sampling={"seed": 1, "samples": 3}))
    assert d.digest == a.digest


def test_derived_parameters_set_their_fields():
    prm, other = apply_parameters("closed-loop", TABLE1, {"gap": 0.004, "J_l_error": -0.2, "r": 1.5})
    assert prm.alpha_r == prm.alpha_l == 0.004
    assert prm.J_l == pytest.approx(0.5 * 0.8, rel=1e-15)  # Table 1 J_l = 0.5 kg m^2
    assert other == {"r": 1.5}
    prm, other = apply_parameters("limit-cycle", TABLE1, {"stiffness": 0.3, "kp": 1.0})
    assert prm.k_r == prm.k_l == 0.3 and other == {"kp": 1.0}


TOO_MANY = [
    # (what, parameters, the point count the message must state); MAX_POINTS_TOTAL = 10_000_000
    ("issue 21: linspace = [0, 0.01, 1e9]", {"gap": {"linspace": [0.0, 0.01, 1_000_000_000]}}, "1_000_000_000"),
    ("issue 21: count 2e7", {"gap": {"linspace": [0.001, 0.01, 20_000_000]}}, "20_000_000"),
    ("a geomspace after a grid", {"gap": [0.001, 0.002], "J_l": {"geomspace": [0.1, 1.0, 6_000_000]}},
     "12_000_000"),
    ("a count of 10**30", {"gap": {"linspace": [0.0, 0.01, 10**30]}}, f"{10**30:_}"),
]


@pytest.mark.parametrize("what, parameters, count", TOO_MANY, ids=[t[0] for t in TOO_MANY])
def test_a_sweep_too_large_is_refused_from_its_numbers(what, parameters, count):
    """Issue 21: the count comes from the spec's numbers; no grid is built (7.45 GiB before, for 1e9)."""
    import time
    import tracemalloc

    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(GtsctlInputError) as exc:
            parse_spec(_spec(parameters=parameters))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    text = str(exc.value)
    assert "\n" not in text and count in text and "10_000_000" in text, text
    assert peak < 1_000_000, peak  # bytes: nothing the size of a grid (20e6 floats would be 160 MB)
    assert time.perf_counter() - t0 < 1.0  # seconds (19 min of validation before, for 2e7)


def test_a_large_linspace_is_checked_at_its_ends_only():
    """10**6 values accepted in well under a second (58 s per 10**6 values before: a GearboxParams each)."""
    import time

    t0 = time.perf_counter()
    spec = parse_spec(_spec(parameters={"gap": {"linspace": [0.001, 0.01, 1_000_000]}}))
    assert time.perf_counter() - t0 < 5.0  # seconds; measured 0.09 s
    assert spec.n_points == 1_000_000
    # the values are numpy.linspace's, as before
    np.testing.assert_array_equal(np.asarray(spec.parameters[0].values), np.linspace(0.001, 0.01, 1_000_000))
