"""Shared fixtures: the Table 1 parameters and a seeded random generator."""

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from gtsctl.params import TABLE1  # noqa: E402


@pytest.fixture
def params():
    """Table 1 of the paper (the default preset)."""
    return TABLE1


@pytest.fixture
def pvec():
    """Table 1 as the kernels' ParamVector."""
    return TABLE1.vector()


@pytest.fixture
def rng():
    """A seeded generator: random test points are reproducible."""
    return np.random.default_rng(20261213)
