"""One set of status codes for every run (issue 18): the event engine's, the state-decided
fast path's and a batch's failure codes are the same integers with the same names (the
state-decided path is a declaration on the same engine since issue 18 item 4: the retired
loop's own code names, rk45._OK ..., are gone)."""

import numpy as np
import pytest

from gtsctl.simulation.hybrid import stepper
from gtsctl.simulation.hybrid.model import STATUS_NAMES as MODEL_NAMES
from gtsctl.simulation.status import STATUS_NAMES

pytest.importorskip("numba")


def test_the_fast_path_codes_are_the_engines():
    assert MODEL_NAMES is STATUS_NAMES
    assert [STATUS_NAMES[c] for c in (stepper.ST_OK, stepper.ST_BUDGET, stepper.ST_STEP_TOO_SMALL,
                                      stepper.ST_DIVERGED)] == ["ok", "budget", "step too small", "diverged"]


@pytest.mark.parametrize("engine", ["ivp", "events"])
def test_a_spent_budget_has_the_same_code_on_both_methods(engine):
    """A budget far below what the paper run needs (5 steps / 30 evaluations) ends both engines
    with 'budget', not with an engine-specific number."""
    from gtsctl.simulation.batch import run_batch
    from gtsctl.simulation.fastpath import FastClosedLoop

    res = run_batch(FastClosedLoop("smooth"), r=[2.0, 1.0], t_eval=np.linspace(0.0, 10.0, 3), max_nfev=32,
                    on_error="record", engine=engine)
    assert [STATUS_NAMES[s] for s in res.status] == ["budget", "budget"]
