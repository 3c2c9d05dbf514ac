"""The scipy back end's scalar copies of the kernels: numpy's values, without numpy's call cost.

The kernels are written for numba, on scalars.  Run as plain Python by the scipy back end,
their numpy calls on floats cost more than the arithmetic, so the back end runs copies whose
``np.where``, ``abs``, ``sign``, ``maximum``, ``minimum``, ``exp``, ``log1p`` and ``sqrt`` are
Python scalar forms (``plain_copy(scalar=True)``).  The reference is numpy itself: each form
against its numpy function on special values, and the copied declaration against the original
kernels at random states of every plant and friction law.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtsctl.design.outer_loop import design_outer_loop
from gtsctl.params import TABLE1
from gtsctl.simulation.hybrid.compiled import SCALAR_NUMPY
from gtsctl.simulation.hybrid.gts import gts_config, gts_data, gts_model
from gtsctl.simulation.hybrid.scipy_backend import _scalar_model

TOL, ATOL = 1e-12, 1e-15
"""Rounding: math.exp and numpy's exp may differ by 1 ulp, and the smooth dead zone inside the
gap is a difference of two softplus terms (measured: T_mesh 2.5e-5 N m differing by 5.6e-18,
2e-13 relative); 1e-15 absolute is far below any unit the outputs carry."""

SPECIAL = [0.0, -0.0, 1.0, -1.0, -1.0 + 1e-16, 2.5, -2.5, 1e-300, -1e-300, 709.0, 710.0, 1e308, -1e308, math.inf,
           -math.inf, math.nan]


def _same(a, b) -> bool:
    a, b = float(a), float(b)
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1.0, a) == math.copysign(1.0, b))


@pytest.mark.parametrize("name", sorted(set(SCALAR_NUMPY) - {"where"}))
def test_each_scalar_form_is_numpys(name):
    fn, ref = SCALAR_NUMPY[name], getattr(np, name)
    with np.errstate(all="ignore"):
        if name in ("maximum", "minimum"):
            cases = [(a, b) for a in SPECIAL for b in SPECIAL]
            bad = [(a, b) for a, b in cases if not _same(fn(a, b), ref(a, b))]
        else:
            bad = [u for u in SPECIAL if not _same(fn(u), ref(u))]
    # exp(u) may differ from numpy's by 1 ulp (libm against numpy's SIMD exp): compared to 2 ulp
    if name == "exp":
        bad = [u for u in bad if not (math.isfinite(u) and abs(fn(u) - float(np.exp(u))) <= 2 * math.ulp(fn(u)))]
    assert bad == []


def test_where_takes_the_branch():
    where = SCALAR_NUMPY["where"]
    assert where(True, 1.0, 2.0) == 1.0 and where(False, 1.0, 2.0) == 2.0


@pytest.mark.parametrize("plant, friction", [("hybrid4", "two-line"), ("physical", "viscous"), ("physical", "stribeck"),
                                             ("physical", "two-line"), ("smooth", "two-line")])
def test_the_copied_declaration_gives_the_kernels_values(plant, friction, rng):
    model = gts_model(plant)
    fast = _scalar_model(model)
    c = gts_config(plant, friction, design=design_outer_loop(-3.0), r=2.0)
    d = gts_data(TABLE1.vector(), TABLE1.vector(), c)
    checked = 0
    with np.errstate(all="ignore"):
        for _ in range(200):
            theta_l = float(rng.uniform(-2, 2))
            q = float(rng.uniform(-1.5 * TABLE1.alpha_l, 1.5 * TABLE1.alpha_r))  # in the gap, on a flank
            x = (theta_l, float(rng.uniform(-2, 2)), TABLE1.k_g * theta_l + q, float(rng.normal(0.0, 0.5)), np.zeros(0))
            st, mode, *y = model.initial(x, d)
            assert (st, mode, *y) == tuple(fast.initial(x, d))
            if st != 0:
                continue
            xs = (*y, np.zeros(0))
            t = float(rng.uniform(0.0, 10.0))
            a, b = model.field(t, xs, mode, d), fast.field(t, xs, mode, d)
            assert np.allclose(a, b, rtol=TOL, atol=ATOL), (x, mode)
            a, b = model.outputs(t, xs, mode, d), fast.outputs(t, xs, mode, d)
            assert np.allclose(a, b, rtol=TOL, atol=ATOL, equal_nan=True), (x, mode)
            for i in range(model.n_guards):
                assert model.direction(i, mode, d) == fast.direction(i, mode, d)
                if model.direction(i, mode, d) != 0:
                    assert math.isclose(model.guard(i, t, xs, mode, d), fast.guard(i, t, xs, mode, d),
                                        rel_tol=TOL, abs_tol=ATOL)
            checked += 1
    assert checked > 50  # most random states have a consistent mode
