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


def _load_analysis(name):
    """Import ``analysis/<name>.py`` (the studies are scripts, not part of the package)."""
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "analysis" / f"{name}.py"
    module_name = f"analysis_{name}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = mod  # dataclasses in the script look their module up here
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def load_analysis():
    """Loader of an analysis script by name, e.g. ``load_analysis('reproduce_paper')``."""
    return _load_analysis


def upstream_bug(present: bool, description: str) -> None:
    """A canary for a python-control bug: pass while the bug is there, report when it is gone.

    Call it after the workaround's own assertions, so they run either way.  When the
    installed control no longer has the bug, the test is skipped with a message that says
    so (shown by ``-ra`` in the summary): the suite stays green and the canary can go.
    """
    if not present:
        import control

        pytest.skip(f"UPSTREAM FIXED in control {control.__version__}: {description}; "
                    "gtsctl's workaround still works, this canary can be removed")


_SLOW = frozenset(line.strip() for line in
                  (__import__("pathlib").Path(__file__).with_name("slow_tests.txt")).read_text().splitlines()
                  if line.strip() and not line.startswith("#"))


def pytest_collection_modifyitems(config, items):
    """Mark the tests of tests/slow_tests.txt (measured >= 1 s, tools/slow_tests.py) as slow, so that
    ``pytest -m "not slow"`` is the contributor's inner loop (README, Tests)."""
    for item in items:
        if item.nodeid.split("[", 1)[0] in _SLOW:
            item.add_marker(pytest.mark.slow)


# The compiled roots, split in two groups of about equal compile time (gtsctl warmup's figures:
# the event engine and its batch kernel ~38 s, the fast path and its batch ~18 s, idle).
_WARMUP_GROUPS = (("event engine", "event engine batch kernel"), ("fast path", "fast path batch"))


def pytest_configure(config):
    """Under pytest-xdist, compile the engine once for all workers before they start.

    Without it every worker compiles every root it meets (the cache is per process until the
    first write), so a fresh clone paid each compile once per worker.  The controller runs
    :func:`gtsctl.simulation.warmup.warmup` in two processes side by side (one group each, one
    per core), the workers then load from the disk cache.  With a warm cache it costs the
    two loads (~3 s).  ``GTSCTL_SUITE_WARMUP=0`` turns it off.
    """
    import os
    import time

    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return  # a worker, or no xdist: each process compiles what it meets
    if os.environ.get("GTSCTL_SUITE_WARMUP", "1") == "0":
        return
    from gtsctl.simulation.compile import numba_available

    if not numba_available():
        return
    capture = config.pluginmanager.getplugin("capturemanager")
    with capture.global_and_fixture_disabled():
        _warm_up(time.perf_counter())


def _warm_up(t0):
    import subprocess
    import sys
    import time

    sys.stderr.write("suite: compiling (or loading) the engine once for every worker ...\n")
    procs = [subprocess.Popen([sys.executable, "-c", "import sys; from gtsctl.simulation.warmup import warmup; "
                               f"warmup({list(group)!r})"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for group in _WARMUP_GROUPS]
    for group, proc in zip(_WARMUP_GROUPS, procs):
        _, err = proc.communicate()
        if proc.returncode != 0:  # the tests will fail on their own, with their names
            last = (err.strip().splitlines() or ["no message"])[-1]
            sys.stderr.write(f"suite: warm-up of {', '.join(group)} failed: {last}\n")
    sys.stderr.write(f"suite: warm-up done in {time.perf_counter() - t0:.0f} s\n")
