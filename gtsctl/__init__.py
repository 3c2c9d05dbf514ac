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
* :mod:`gtsctl.paper` -- the paper's figures and claims; :mod:`gtsctl.cli` -- the ``gtsctl`` command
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
