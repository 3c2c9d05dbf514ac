"""gtsctl: model, analyse and control a geared transmission system with backlash and friction.

The map of the package, layer by layer (an import never runs back up):

* :mod:`gtsctl.params`, :mod:`gtsctl.errors` -- the gearbox parameters (Table 1), TOML I/O,
  validation; the error classes
* :mod:`gtsctl.models` -- the equations as kernels (numpy and math only, compiled as they are):
  backlash (eqs. 2, 12), friction (eqs. 3-7), dynamics (eqs. 1, 8-18), fl_law (eqs. 19-29),
  loop, registry, scenario
* :mod:`gtsctl.design` -- outer-loop gains for any poles (eqs. 28-31), the symbolic FL check
* :mod:`gtsctl.systems` -- the models as ``control.NonlinearIOSystem``, the closed loop by
  ``control.interconnect``
* :mod:`gtsctl.simulation` -- ``simulate``, the event-driven engine, the compiled fast path,
  batch runs, the benchmark
* :mod:`gtsctl.linearization` -- trims and linearization at operating points
* :mod:`gtsctl.limit_cycles` -- describing functions, harmonic balance, limit cycles
* :mod:`gtsctl.identify` -- grey-box identification of the gearbox from a measured record (a fit on the event engine)
* :mod:`gtsctl.sweep` -- parameter sweeps and Monte Carlo runs from a TOML spec (process pool or Dask, resumable)
* :mod:`gtsctl.paper` -- the paper's figures and claims; :mod:`gtsctl.cli` -- the ``gtsctl`` command
"""

from __future__ import annotations

import importlib

from gtsctl.errors import GtsctlError, GtsctlInputError, GtsctlNumericalError
from gtsctl.params import TABLE1, GearboxParams, load_params

__version__ = "0.1.0"

_LAZY = {
    # name: module it lives in (imported on first use, so `import gtsctl` stays light and the
    # CLI does not pay for python-control or scipy unless a command needs them).  What a user
    # reaches for, in the one vocabulary of docs/vocabulary.md.
    # plants and the loop as python-control systems
    "physical_plant": "gtsctl.systems.plants",
    "hybrid4_plant": "gtsctl.systems.plants",
    "smooth_plant": "gtsctl.systems.plants",
    "make_plant": "gtsctl.systems.plants",
    "design_outer_loop": "gtsctl.design.outer_loop",
    "fl_law_system": "gtsctl.systems.closed_loop",
    "build_closed_loop": "gtsctl.systems.closed_loop",
    # simulation
    "simulate": "gtsctl.simulation.simulator",
    "GtsResponse": "gtsctl.simulation.response",  # the one time result of every entry point
    "SolverOptions": "gtsctl.simulation.simulator",
    "simulate_events": "gtsctl.simulation.events",
    "fl_feedback": "gtsctl.simulation.events",
    "FLFeedback": "gtsctl.simulation.events",
    "FastClosedLoop": "gtsctl.simulation.fastpath",
    "run_batch": "gtsctl.simulation.batch",
    "TabulatedInput": "gtsctl.simulation.tabulated",
    "fit_record": "gtsctl.identify.fit",
    "load_record": "gtsctl.identify.record",
    "excitation": "gtsctl.identify.design",
    "synthesize": "gtsctl.identify.design",
    "run_sweep": "gtsctl.sweep.run",
    # linearization
    "find_trim": "gtsctl.linearization.operating_points",
    "linearize": "gtsctl.linearization.linearize",
    # limit cycles
    "AsymmetricDeadZoneDF": "gtsctl.limit_cycles.describing",
    "DeadZoneDF": "gtsctl.limit_cycles.describing",
    "FrictionBacklashDF": "gtsctl.limit_cycles.describing",
    "harmonic_balance": "gtsctl.limit_cycles.harmonic_balance",
    "PIDLoop": "gtsctl.limit_cycles.pid_loop",
    "PIDGains": "gtsctl.limit_cycles.pid_loop",
    "predict_pid_loop": "gtsctl.limit_cycles.pid_prediction",
    "simulate_pid_loop": "gtsctl.limit_cycles.detection",
}

__all__ = [
    "GtsctlError",
    "GtsctlInputError",
    "GtsctlNumericalError",
    "GearboxParams",
    "TABLE1",
    "load_params",
    *_LAZY,
]


def __getattr__(name: str):
    """The curated entry points, imported on first use (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        from gtsctl.vocabulary import renamed_attribute

        raise renamed_attribute("gtsctl", name)  # a retired name is answered with its successor
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
