"""gtsctl: model, analyse and control a geared transmission system with backlash and friction.

The map of the package (one idea a module):

* :mod:`gtsctl.params` -- the gearbox parameters (Table 1), TOML I/O, validation
* :mod:`gtsctl.models.backlash` -- dead zone (eq. 2) and smooth dead zone Ts (eq. 12)
* :mod:`gtsctl.models.friction` -- Stribeck friction (eq. 3) and its two lines (eqs. 4-7)
* :mod:`gtsctl.models.dynamics` -- the equations of the three models (one source of truth)
* :mod:`gtsctl.systems.plants` -- the models as ``control.NonlinearIOSystem``
* :mod:`gtsctl.design.outer_loop` -- outer-loop gains k, M for any poles (eqs. 28-31)
* :mod:`gtsctl.models.fl_law` -- the feedback-linearizing law (eqs. 19-27, corrected)
* :mod:`gtsctl.design.fl_symbolic` -- a generic symbolic SISO FL builder (sympy)
* :mod:`gtsctl.systems.closed_loop` -- plant + FL block + outer loop by ``control.interconnect``
* :mod:`gtsctl.simulation.simulator` -- runs, metrics, CSV and plots
* :mod:`gtsctl.simulation.events` -- event-driven simulation of the hybrid and discontinuous models
* :mod:`gtsctl.simulation.fastpath`, :mod:`gtsctl.simulation.batch`, :mod:`gtsctl.simulation.bench` -- compiled closed loop,
  batch runs, the benchmark
* :mod:`gtsctl.linearization.operating_points`, :mod:`gtsctl.linearization.linearize` -- trims and linearization
* :mod:`gtsctl.limit_cycles.describing`, :mod:`gtsctl.limit_cycles.pid_loop`, :mod:`gtsctl.limit_cycles.harmonic_balance`,
  :mod:`gtsctl.limit_cycles.detection` -- describing functions and limit cycles of the backlash
* :mod:`gtsctl.cli` -- the ``gtsctl`` command
"""

from gtsctl.errors import GtsctlError, GtsctlInputError, GtsctlNumericalError
from gtsctl.params import TABLE1, GearboxParams, load_params
from gtsctl.systems.plants import hybrid4_plant, make_plant, physical_plant, smooth_plant

__version__ = "0.1.0"

__all__ = [
    "GtsctlError",
    "GtsctlInputError",
    "GtsctlNumericalError",
    "GearboxParams",
    "TABLE1",
    "load_params",
    "physical_plant",
    "hybrid4_plant",
    "smooth_plant",
    "make_plant",
]
