"""One name per concept across the public API (issue 23; the table is ``docs/vocabulary.md``).

The walk: every public callable of ``tests/test_docstrings.py`` (the top level's ``__all__`` and the
``__all__`` of every documented module), its parameters, and for a class its public attributes,
methods, properties and dataclass fields.  It fails on any retired name of
:data:`gtsctl.vocabulary.RENAMED` (the FL law's five names, OUT_NAMES/STATES, mode_switches,
points/samples_per_second, max_rhs_evals/max_steps, SolverOptions.integrator), on a ``method``
that names the engine, on tolerances with other defaults, and on an entry point whose arguments
are not in the one order (plant, controller, scenario x0, r, t_final, then keyword-only
params= and options).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import gtsctl
from gtsctl.models.registry import ENGINES
from gtsctl.vocabulary import RENAMED
from test_docstrings import NOT_PUBLIC_PACKAGES, public_callables

DISTINCT = {
    # (callable, name): why the name is another concept, not the retired one
    ("harmonic_balance", "integrator"): "whether G has a pole at s = 0 (a pure integrator), not the ODE integrator",
    ("SweepSpec", "points"): "the sweep's points in parameter space, not output times",
    # the compiled RK45 loop's own step count, below the entry points (which take max_nfev and
    # convert with fastpath.steps_of); left as it is while that loop is being reworked
    ("BatchTask", "max_steps"): "the plumbing of run_batch (its chunks), in step attempts",
    ("dense_trace", "max_steps"): "the plumbing of run_batch's dense metrics, in step attempts",
    ("check_status", "max_steps"): "the compiled loop's status check, in step attempts",
    ("run_failure_message", "max_steps"): "the compiled loop's failure line, in step attempts",
}


def _members(name: str, obj) -> list[tuple[str, str]]:
    """(where, name) of the object, its parameters and, for a class, its public members."""
    out = [(name, name)]
    targets = [(name, obj)]
    if inspect.isclass(obj):
        for m, v in vars(obj).items():
            if m.startswith("_"):
                continue
            out.append((f"{name}.{m}", m))
            if inspect.isfunction(v):
                targets.append((f"{name}.{m}", v))
        if dataclasses.is_dataclass(obj):
            out += [(f"{name}.{f.name}", f.name) for f in dataclasses.fields(obj) if not f.name.startswith("_")]
        targets[0] = (name, obj.__init__)
    for where, fn in targets:
        try:
            sig = inspect.signature(fn)
        except (TypeError, ValueError):
            continue
        out += [(f"{where}({p})", p) for p in sig.parameters if p not in ("self", "cls")]
    return out


def _walk():
    for module, name, obj in public_callables():
        for where, word in _members(name, obj):
            yield module, name, where, word


def test_no_public_callable_uses_a_retired_name():
    bad = [f"{module}.{where}: {word!r} is now {RENAMED[word]!r}" for module, name, where, word in _walk()
           if word in RENAMED and (name, word) not in DISTINCT]
    assert not bad, "\n".join(bad)


def test_no_public_constant_has_a_retired_name():
    bad = []
    for info in pkgutil.walk_packages(gtsctl.__path__, "gtsctl."):
        if info.name.startswith(NOT_PUBLIC_PACKAGES):
            continue
        module = importlib.import_module(info.name)
        bad += [f"{info.name}.{n} is now {RENAMED[n]!r}" for n in getattr(module, "__all__", ()) if n in RENAMED]
    assert not bad, "\n".join(bad)


def test_the_walk_sees_what_it_looks_for():
    # not vacuous: the walk reaches the parameters and members it judges
    seen = {(name, word) for _, name, _, word in _walk()}
    assert ("simulate", "engine") in seen and ("SolverOptions", "method") in seen
    assert ("simulate_events", "method") in seen and ("harmonic_balance", "integrator") in seen
    assert ("GtsResponse", "switch_count") in seen and ("GtsResponse", "metrics") in seen


SOLVE_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


def _signatures(skip=()):
    """(module, where, parameters) of every public callable and public method (its signature's parameters),
    leaving out the callables named in ``skip``."""
    for module, name, obj in public_callables():
        if name in skip:
            continue
        fns = [(name, obj.__init__ if inspect.isclass(obj) else obj)]
        if inspect.isclass(obj):
            fns += [(f"{name}.{m}", v) for m, v in vars(obj).items() if inspect.isfunction(v) and not m.startswith("_")]
        for where, fn in fns:
            try:
                params = inspect.signature(fn).parameters
            except (TypeError, ValueError):
                continue
            yield module, where, params


def test_method_is_the_integrator_and_engine_the_engine():
    for module, where, params in _signatures():
        if "method" in params:  # a solve_ivp method, or None (the entry point's choice)
            default = params["method"].default
            assert default in (inspect.Parameter.empty, None) or default in SOLVE_IVP_METHODS, \
                f"{module}.{where}: method = {default!r} is not an integrator"
        if "engine" in params:
            default = params["engine"].default
            # None: not known (a GtsResponse built from arrays)
            assert default in (inspect.Parameter.empty, None) or default in ENGINES, f"{module}.{where}: engine = {default!r}"


def test_the_old_engine_keyword_names_the_new_one():
    with pytest.raises(TypeError, match=r"method is now engine; the new form is simulate\("):
        gtsctl.simulate(method="ivp")


def test_a_retired_top_level_name_names_its_successor():
    with pytest.raises(AttributeError, match="it is now 'fl_law_system'"):
        gtsctl.fl_controller  # noqa: B018


NOT_AN_INTEGRATOR = {
    "run_bench": "the benchmark's measured setting (rtol 1e-8, the tables of docs/fastpath.md)",
    "run_events_bench": "the benchmark's measured setting (rtol 1e-8, the tables of docs/fastpath.md)",
    "verdict_gains": "the tolerance of a comparison of gains, not of an integrator",
}


def test_the_tolerances_have_one_default():
    from gtsctl.models.registry import DEFAULT_ATOL, DEFAULT_RTOL

    assert (DEFAULT_RTOL, DEFAULT_ATOL) == (1e-10, 1e-12)  # docs/vocabulary.md
    seen = 0
    for module, where, params in _signatures(skip=NOT_AN_INTEGRATOR):
        for tol, default in (("rtol", DEFAULT_RTOL), ("atol", DEFAULT_ATOL)):
            if tol in params and params[tol].default is not inspect.Parameter.empty:
                seen += 1
                assert params[tol].default == default, f"{module}.{where}: {tol} = {params[tol].default!r}"
    assert seen >= 14  # simulate's SolverOptions, simulate_events, FastClosedLoop, run_batch, simulate_pid_loop, ...


ONE_ORDER = {
    # the positional arguments of each entry point: plant (or the loop: plant and controller),
    # controller, the scenario (x0, r, t_final); params= and the options are keyword-only
    "simulate": ["plant", "controller", "x0", "r", "t_final"],
    "simulate_events": ["plant", "controller", "x0", "t_final"],  # r is the controller's (fl_feedback)
    "build_closed_loop": ["plant", "controller"],
    "FastClosedLoop": ["plant"],
    "FastClosedLoop.simulate": ["self", "x0", "r", "t_final"],
    "run_batch": ["loop", "x0", "r", "t_final"],
    "simulate_pid_loop": ["loop", "x0", "t_final"],  # r is the loop's (PIDLoop)
    "find_trim": ["plant"],
    "linearize": ["plant", "x", "tau"],  # the scenario is the operating point
    "fl_feedback": ["poles", "r"],  # a controller: its design, the reference; params= the design model
    "DeadZoneDF": ["self", "k", "alpha"],
    "FrictionBacklashDF": ["self", "k", "alpha"],  # gain first, then the gap, as DeadZoneDF
}


def _entry(path):
    name, _, method = path.partition(".")
    obj = getattr(gtsctl, name)
    if method:
        return getattr(obj, method)
    return obj.__init__ if name.endswith("DF") else obj


@pytest.mark.parametrize("path", ONE_ORDER)
def test_one_argument_order(path):
    params = inspect.signature(_entry(path)).parameters
    positional = [n for n, p in params.items() if p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD]
    assert positional == ONE_ORDER[path]
    if "params" in params:
        assert params["params"].kind is inspect.Parameter.KEYWORD_ONLY


X0 = [2.0, 0.5, 10.0, 1.0]


@pytest.mark.parametrize("call, new_form", [
    (lambda: gtsctl.simulate("smooth", "fl", X0, 2.0, 10.0, -3.0), "simulate(plant, controller, x0, r, t_final, *,"),
    (lambda: gtsctl.simulate_events("smooth", 0.0, X0, 1.0, gtsctl.TABLE1), "simulate_events(plant, controller, x0, "
                                                                            "t_final, *, params="),
    (lambda: gtsctl.build_closed_loop("smooth", gtsctl.TABLE1), "build_closed_loop(plant, controller, *, params="),
    (lambda: gtsctl.FastClosedLoop("smooth", gtsctl.TABLE1), "FastClosedLoop(plant, *, params="),
    (lambda: gtsctl.FastClosedLoop().simulate(X0, 2.0, [0.0, 1.0]), "simulate(x0, r, t_final, *, t_eval="),
    (lambda: gtsctl.run_batch(gtsctl.FastClosedLoop(), X0, 2.0, 10.0, [gtsctl.TABLE1]), "run_batch(loop, x0, r, "
                                                                                      "t_final, *, params="),
    (lambda: gtsctl.FrictionBacklashDF(0.25), "FrictionBacklashDF(k, alpha)"),
    (lambda: gtsctl.FrictionBacklashDF(0.25, k=2.0), "FrictionBacklashDF(k, alpha)"),
    (lambda: gtsctl.SolverOptions(integrator="RK45"), "SolverOptions(method="),
    (lambda: gtsctl.linearize("smooth", [0, 0, 0, 1.0], 0.0, gtsctl.TABLE1), "linearize(plant, x, tau, *, params="),
    (lambda: gtsctl.find_trim("physical", gtsctl.TABLE1), "find_trim(plant, *, params="),
    (lambda: gtsctl.fl_feedback(gtsctl.TABLE1, -3.0, 2.0), "fl_feedback(poles, r, *, params="),
    (lambda: gtsctl.fl_feedback(gtsctl.TABLE1), "fl_feedback(poles, r, *, params="),
])
def test_an_old_form_is_one_line_naming_the_new_one(call, new_form):
    with pytest.raises(TypeError) as info:
        call()
    message = str(info.value)
    assert new_form in message and "\n" not in message, message


@pytest.mark.parametrize("module, old, new", [
    ("gtsctl.simulation.events", "FLController", "FLFeedback"),
    ("gtsctl.systems.closed_loop", "fl_controller", "fl_law_system"),
    ("gtsctl.systems.plants", "STATES", "STATE_NAMES"),
    ("gtsctl.systems.plants", "OUTPUTS", "PLANT_OUTPUT_NAMES"),
    ("gtsctl.simulation.simulator", "SIMULATE_METHODS", "ENGINES"),
    ("gtsctl.simulation.exact", "FAST_METHODS", "ENGINES"),
    ("gtsctl.linearization.linearize", "LINEARIZE_METHODS", "JACOBIANS"),
])
def test_a_retired_module_name_names_its_successor(module, old, new):
    with pytest.raises(AttributeError, match=f"it is now '{new}'"):
        getattr(importlib.import_module(module), old)


# --------------------------------------------------------------------------------------
# one time-result class (issue 23, item 3): every time-domain entry point returns GtsResponse
# --------------------------------------------------------------------------------------
def _pid_run():
    loop = gtsctl.PIDLoop(gtsctl.TABLE1, gtsctl.PIDGains(1.0, 0.2, 0.02), r=1.0)
    return gtsctl.simulate_pid_loop(loop, t_final=2.0, t_eval=21)


TIME_ENTRY_POINTS = {
    # entry point -> a short run of it (1-2 s of simulated time, 11-21 samples)
    "simulate": lambda: gtsctl.simulate("hybrid4", t_final=1.0, t_eval=11),
    "simulate(engine='ivp')": lambda: gtsctl.simulate("smooth", t_final=1.0, t_eval=11, engine="ivp"),
    "FastClosedLoop.simulate": lambda: gtsctl.FastClosedLoop("hybrid4").simulate(X0, 2.0, 1.0, t_eval=11),
    "FastClosedLoop.simulate(engine='ivp')": lambda: gtsctl.FastClosedLoop().simulate(X0, 2.0, 1.0, t_eval=11,
                                                                                      engine="ivp"),
    "simulate_events": lambda: gtsctl.simulate_events("hybrid4", gtsctl.fl_feedback(-3.0, 2.0), X0, 1.0, t_eval=11),
    "simulate_pid_loop": _pid_run,
    "run_batch[i]": lambda: gtsctl.run_batch(gtsctl.FastClosedLoop(), X0, [1.0, 2.0], 1.0, t_eval=11),
}


@pytest.mark.parametrize("entry", list(TIME_ENTRY_POINTS))
def test_every_time_entry_point_returns_the_one_class(entry):
    from gtsctl.simulation.batch import BatchResult
    from gtsctl.simulation.response import GtsResponse, Metrics

    got = TIME_ENTRY_POINTS[entry]()
    runs = list(got) if entry.startswith("run_batch") else [got]
    if entry.startswith("run_batch"):
        assert type(got) is BatchResult and len(runs) == 2 and type(got[1]) is GtsResponse
    for run in runs:
        assert type(run) is GtsResponse, f"{entry} returned {type(run).__name__}, not the one class GtsResponse"
        assert type(run.metrics) is Metrics and {"settling_time", "switch_count", "metrics_from"} <= set(run.metrics)
        assert run.engine in ENGINES and run.success and run.status == "ok" and run.nfev > 0
        assert run.state_labels[:4] == list(gtsctl.simulation.response.STATE_NAMES)


def test_the_entry_points_are_annotated_with_the_one_class():
    # the signatures say so too (a static check of what the runs above show)
    for fn in (gtsctl.simulate, gtsctl.FastClosedLoop.simulate, gtsctl.simulate_events, gtsctl.simulate_pid_loop):
        assert inspect.signature(fn).return_annotation in ("GtsResponse", gtsctl.GtsResponse), fn.__qualname__


@pytest.mark.parametrize("module, old", [
    ("gtsctl.simulation.result", "SimulationResult"),
    ("gtsctl.simulation.event_result", "EventSimResult"),
    ("gtsctl.simulation.fastpath", "FastResult"),
    ("gtsctl.limit_cycles.detection", "LoopSimulation"),
])
def test_the_old_result_names_are_the_one_class_for_one_release(module, old):
    assert getattr(importlib.import_module(module), old) is gtsctl.GtsResponse


@pytest.mark.parametrize("old, new", [
    ("settling_time", "metrics['settling_time']"),
    ("max_abs_tau", "metrics['max_abs_tau']"),
    ("n_segments", "stats['segments']"),
    ("mode_switches", "switch_count"),
])
def test_a_retired_result_attribute_is_one_line_naming_its_successor(old, new):
    from gtsctl.simulation.response import time_response

    resp = time_response([0.0, 1.0], [[2, 2], [0, 0], [10, 10], [0, 0]], {"tau": [0.0, 0.0]}, r=2.0)
    with pytest.raises(AttributeError) as info:
        getattr(resp, old)
    assert f"it is now {new}" in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(TypeError, match=r"metrics is a property now .*res\.metrics\['settling_time'\]"):
        resp.metrics()  # the old method form
