"""gtsctl: model, analyse and control a geared transmission system with backlash and friction.

The map of the package (one idea a module):

* :mod:`gtsctl.params` -- the gearbox parameters (Table 1), TOML I/O, validation
* :mod:`gtsctl.backlash` -- dead zone (eq. 2) and smooth dead zone Ts (eq. 12)
* :mod:`gtsctl.friction` -- Stribeck friction (eq. 3) and its two lines (eqs. 4-7)
* :mod:`gtsctl.dynamics` -- the equations of the three models (one source of truth)
* :mod:`gtsctl.plants` -- the models as ``control.NonlinearIOSystem``
* :mod:`gtsctl.design` -- outer-loop gains k, M for any poles (eqs. 28-31)
* :mod:`gtsctl.fl` -- the feedback-linearizing law (eqs. 19-27, corrected)
* :mod:`gtsctl.fl_symbolic` -- a generic symbolic SISO FL builder (sympy)
* :mod:`gtsctl.closed_loop` -- plant + FL block + outer loop by ``control.interconnect``
* :mod:`gtsctl.simulate` -- runs, metrics, CSV and plots
* :mod:`gtsctl.events` -- event-driven simulation of the hybrid and discontinuous models
* :mod:`gtsctl.fastpath`, :mod:`gtsctl.batch`, :mod:`gtsctl.bench` -- compiled closed loop,
  batch runs, the benchmark
* :mod:`gtsctl.operating_points`, :mod:`gtsctl.linearize` -- trims and linearization
* :mod:`gtsctl.describing`, :mod:`gtsctl.pid_loop`, :mod:`gtsctl.harmonic_balance`,
  :mod:`gtsctl.limit_cycle` -- describing functions and limit cycles of the backlash
* :mod:`gtsctl.cli` -- the ``gtsctl`` command
"""

from .errors import GtsctlError, GtsctlInputError, GtsctlNumericalError
from .params import TABLE1, GearboxParams, load_params
from .plants import hybrid4_plant, make_plant, physical_plant, smooth_plant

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
