"""Tests of gtsctl.simulation.batch: batch runs equal single runs, no per-run compile, executors, errors."""

import pickle
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from gtsctl.simulation import fastpath
from gtsctl.simulation.batch import BatchTask, run_batch, run_chunk, sample_params
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.simulation.fastpath import FastClosedLoop
from gtsctl.models.scenario import PAPER_X0
from gtsctl.params import FIELDS, TABLE1
from gtsctl.models.registry import OUTPUT_NAMES

pytest.importorskip("numba")

T = np.linspace(0.0, 3.0, 61)


@pytest.fixture(scope="module")
def plants():
    rng = np.random.default_rng(7)
    return sample_params(TABLE1, 6, rng, J_l=(0.4, 0.6), alpha_r=(0.0005, 0.002), alpha_l=(0.001, 0.003))


def test_sample_params_draws_within_ranges(rng):
    sets = sample_params(TABLE1, 50, rng, J_l=(0.4, 0.6), alpha_l=(0.001, 0.003))
    J = np.array([s.J_l for s in sets])
    a = np.array([s.alpha_l for s in sets])
    assert np.all((J >= 0.4) & (J <= 0.6)) and np.all((a >= 0.001) & (a <= 0.003))
    assert len(set(J)) == 50  # really drawn, not repeated
    assert all(s.k_g == TABLE1.k_g for s in sets)  # the other fields keep the base values
    again = sample_params(TABLE1, 50, np.random.default_rng(20261213), J_l=(0.4, 0.6), alpha_l=(0.001, 0.003))
    assert [s.J_l for s in again] == list(J)  # same seed as the rng fixture -> same draws


@pytest.mark.parametrize("kw,match", [
    ({"J_x": (1, 2)}, "unknown gearbox parameter 'J_x'"),
    ({"J_l": (2, 1)}, "low <= high"),
    ({"J_l": 3}, r"\(low, high\) pair"),
    ({"J_l": (-1, -0.5)}, "J_l = -"),
])
def test_sample_params_bad_input(rng, kw, match):
    with pytest.raises(GtsctlInputError, match=match):
        sample_params(TABLE1, 3, rng, **kw)


@pytest.mark.parametrize("plant, friction", [("smooth", "viscous"), ("hybrid4", "viscous"), ("physical", "stribeck")])
@pytest.mark.parametrize("design", ["nominal", "matched"])
def test_batch_equals_single_runs(plants, design, plant, friction):
    """Consistency check, not a reference: each run of a batch is the same computation as
    FastClosedLoop.simulate (one run at a time), so states, torques and event timelines are equal
    to rounding (bound 1e-12 rad, 1e-10 N m; measured 0).  The suite's one batch-vs-single check;
    the batch's numbers against an independent integrator: test_event_and_switch_counts_match_scipy."""
    loop = FastClosedLoop(plant, friction=friction)
    x0 = np.array([PAPER_X0, (1.0, 0.0, 5.0, 0.0), (0.0, 0.0, 0.0, 0.0), PAPER_X0, (2.0, -1.0, 10.0, 2.0),
                   (3.0, 0.0, 15.0, 0.0)])
    r = np.array([2.0, 1.0, 0.5, -1.0, 2.0, 3.0])
    res = run_batch(loop, params=plants, x0=x0, r=r, t_eval=T, design=design)
    assert res.n_runs == 6 and np.all(res.ok)
    events = []
    for i, prm in enumerate(plants):
        single = FastClosedLoop(plant, friction=friction, params=prm,
                                design_params=TABLE1 if design == "nominal" else prm)
        one = single.simulate(x0[i], r[i], t_eval=T)
        assert np.max(np.abs(res.x[i] - one.x)) <= 1e-12
        assert np.max(np.abs(res.outputs["tau"][i] - one.tau)) <= 1e-10  # N m
        assert res.event_count[i] == len(one.events) and res.switch_count[i] == one.switch_count
        events.append(len(one.events))
    assert max(events) > 0  # the timelines compared are not all empty


def test_matched_design_tracks_exactly(plants):
    """With the controller designed on each plant, every run is the exact linear chain:
    after 10 s with poles at -3 the tracking error is ~1e-9 rad (closed form of the chain);
    1e-6 rad allowed."""
    res = run_batch(FastClosedLoop(), params=plants, design="matched")
    assert np.max(np.abs(res.final_error)) <= 1e-6
    assert np.all(res.peak_torque > 0)
    np.testing.assert_array_equal(res.param("J_l"), [p.J_l for p in plants])


def _batch_dispatcher(engine):
    """The compiled batch kernel run_batch calls for ``engine`` (the one run_chunk uses)."""
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.hybrid.gts import gts_model
    from gtsctl.simulation.hybrid.state_decided import STATE_DECIDED

    return compile_model(gts_model("smooth") if engine == "events" else STATE_DECIDED).many


@pytest.mark.parametrize("engine", ["events", "ivp"])
def test_no_compile_per_run(plants, engine):
    """Parameters, x0, r and the design are run-time values: a second batch with other
    values adds no signature to the dispatcher run_batch calls (it has one after the first)."""
    loop = FastClosedLoop("smooth")  # the state-decided engine is exact on it (no warning)
    run_batch(loop, params=plants[:2], t_eval=T, engine=engine)
    dispatcher = _batch_dispatcher(engine)
    before = len(dispatcher.signatures)
    assert before >= 1  # this is the dispatcher the first batch compiled
    run_batch(loop, params=plants, x0=PAPER_X0, r=np.linspace(1, 2, 6), t_eval=T, design="matched", engine=engine)
    assert len(dispatcher.signatures) == before


def test_executor_and_chunks(plants):
    serial = run_batch(FastClosedLoop(), params=plants, t_eval=T)

    class CountingExecutor:
        """The smallest concurrent.futures-like executor: map(fn, iterable)."""

        def __init__(self):
            self.tasks = []

        def map(self, fn, tasks):
            tasks = list(tasks)
            self.tasks.extend(tasks)
            return [fn(t) for t in reversed(tasks)]  # out of order on purpose

    ex = CountingExecutor()
    chunked = run_batch(FastClosedLoop(), params=plants, t_eval=T, executor=ex, chunksize=4)
    assert [t.first_index for t in ex.tasks] == [0, 4]
    np.testing.assert_array_equal(chunked.x, serial.x)
    with ThreadPoolExecutor(2) as pool:
        threaded = run_batch(FastClosedLoop(), params=plants, t_eval=T, executor=pool)
    np.testing.assert_array_equal(threaded.x, serial.x)


def test_tasks_pickle_and_run_in_a_process_pool(plants):
    loop = FastClosedLoop()
    rows = np.array([p.vector() for p in plants[:2]])
    task = BatchTask(loop=loop, x0=np.array([PAPER_X0] * 2), plant_rows=rows, design_rows=rows,
                     r=np.array([2.0, 1.0]), t=T)
    direct = run_chunk(task)
    again = run_chunk(pickle.loads(pickle.dumps(task)))
    np.testing.assert_array_equal(direct.x, again.x)
    assert direct.x.shape == (2, 4, T.size) and direct.out.shape == (2, len(OUTPUT_NAMES), T.size)
    serial = run_batch(loop, params=plants[:3], t_eval=T)
    with ProcessPoolExecutor(1) as pool:
        pooled = run_batch(loop, params=plants[:3], t_eval=T, executor=pool)
    np.testing.assert_array_equal(pooled.x, serial.x)


def test_failed_run_raise_or_record():
    # run 1 has rho = 1e7: Ts' underflows in the gap and the FL law is singular at t = 0
    sets = [TABLE1, TABLE1.replace(rho=1e7), TABLE1]
    with pytest.raises(GtsctlNumericalError, match="run 1: .*non-finite"):
        run_batch(FastClosedLoop(), params=sets, t_eval=T, design="matched")
    res = run_batch(FastClosedLoop(), params=sets, t_eval=T, design="matched", on_error="record")
    assert res.status.tolist()[0] == 0 and res.status.tolist()[2] == 0 and res.status[1] != 0
    assert len(res.messages) == 1 and res.messages[0].startswith("run 1:")
    assert np.all(np.isfinite(res.x[[0, 2]]))
    assert "failed=1" in repr(res)


@pytest.mark.parametrize("kw,match", [
    ({"x0": np.zeros((2, 4))}, r"x0 has shape \(2, 4\)"),
    ({"r": [1.0, 2.0]}, r"r has shape \(2,\)"),
    ({"design": "robust"}, "design = 'robust'"),
    ({"on_error": "ignore"}, "on_error = 'ignore'"),
    ({"chunksize": 0}, "chunksize = 0"),
    ({"x0": [0, 0, 0, np.nan]}, "non-finite"),
])
def test_bad_batch_arguments(plants, kw, match):
    with pytest.raises(GtsctlInputError, match=match):
        run_batch(FastClosedLoop(), params=plants[:3], t_eval=T, **kw)


def test_batch_over_initial_states_only():
    x0 = np.array([[2.0, 0.5, 10.0, 1.0], [1.0, 0.0, 5.0, 0.0]])
    res = run_batch(FastClosedLoop(), x0=x0, t_eval=T)
    assert res.n_runs == 2
    assert np.allclose(res.plant_rows, np.array(TABLE1.vector())[None, :].repeat(2, axis=0))
    assert res.plant_rows.shape == (2, len(FIELDS))
    ax = res.plot().axes[0, 0]
    assert len([ln for ln in ax.lines if ln.get_label().startswith("run")]) == 2


def test_bad_params_entry():
    with pytest.raises(GtsctlInputError, match=r"params\[1\]"):
        run_batch(FastClosedLoop(), params=[TABLE1, {"J_l": 1.0}], t_eval=T)


@pytest.mark.parametrize("plant, friction", [("hybrid4", None), ("physical", "stribeck"), ("smooth", None)])
def test_event_and_switch_counts_match_scipy(plant, friction):
    # independent reference: the scipy back end of the engine with DOP853 (another integrator,
    # scipy's own event location; tests/test_engine_agreement.py) from each initial state, same law,
    # tolerances and chatter limit.  Counts are integers: they must be equal (an integration error
    # far below the 1e-8 s between events could not change them).  The batch runs the compiled RK45.
    from gtsctl.simulation.events import fl_feedback, simulate_events
    from gtsctl.simulation.fastpath import DEFAULT_ATOL, DEFAULT_RTOL

    loop = FastClosedLoop(plant, **({"friction": friction} if friction else {}))
    x0 = np.array([PAPER_X0, [2.0, 0.0, 10.0, 0.0], [1.0, -0.3, 5.0, 2.0]])
    batch = run_batch(loop, x0=x0, t_eval=np.linspace(0.0, 10.0, 101))
    want_ev, want_sw = [], []
    for row in x0:
        ref = simulate_events(plant, fl_feedback(-3, 2.0, params=TABLE1), row, 10.0, params=TABLE1, method="DOP853",
                              backend="scipy", friction=friction, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL, t_eval=3)
        assert ref.backend == "scipy"
        want_ev.append(len(ref.events))
        want_sw.append(ref.switch_count)
    assert batch.event_count.tolist() == want_ev and batch.switch_count.tolist() == want_sw
    assert max(want_ev) > 0  # not vacuous
    m = batch.metrics
    assert m["events"].tolist() == want_ev and m["switch_count"].tolist() == want_sw
    per_run = batch.to_pandas().groupby("trace")[["switch_count", "events"]].first()
    assert per_run.loc[[f"run {i}" for i in range(3)], "events"].tolist() == want_ev
    assert per_run.loc[[f"run {i}" for i in range(3)], "switch_count"].tolist() == want_sw


def test_ivp_batch_has_no_event_count():
    batch = run_batch(FastClosedLoop("smooth"), r=[1.0, 2.0], t_eval=np.linspace(0.0, 10.0, 51), engine="ivp")
    assert batch.event_count is None and batch.metrics["events"] is None
    df = batch.to_pandas()
    # an ivp run's switches are counted on the output grid: the mode changes between samples
    assert df["events"].isna().all()
    want = [int(np.count_nonzero(np.diff(batch.outputs["mode"][i]))) for i in range(2)]
    assert df.groupby("trace")["switch_count"].first().loc[["run 0", "run 1"]].tolist() == want


@pytest.mark.parametrize("engine", ["events", "ivp"])
def test_a_stiff_row_names_the_stiffness_not_chattering(engine):
    # issue 21: a row with k_r = 1e12, J_m = 1e-12 was recorded as "more than max_steps ... the loop may be
    # chattering"; its contact period 6.28e-12 s (hand: 2 pi/sqrt(1e12 (1e12 + 50))) is below 1e-9 of the
    # 10 s run (trouble.RESOLVABLE_PERIOD), and the reason says so.  The Table 1 row still runs (status 0).
    stiff = TABLE1.replace(k_r=1e12, J_m=1e-12)
    res = run_batch(FastClosedLoop("physical"), params=[TABLE1, stiff], on_error="record", engine=engine,
                    max_nfev=120_002)
    assert res.status[0] == 0 and res.status[1] != 0 and len(res.messages) == 1
    assert res.messages[0].startswith("run 1: the mesh stiffness k_r = 1e+12")
    assert "contact period of 6.28e-12 s" in res.messages[0] and "chattering" not in res.messages[0]
