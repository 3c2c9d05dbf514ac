"""gtsctl: model, analyse and control a geared transmission system with backlash and friction.

The map of the package (one idea a module):

* :mod:`gtsctl.params` -- the gearbox parameters (Table 1), TOML I/O, validation
* :mod:`gtsctl.backlash` -- dead zone (eq. 2) and smooth dead zone Ts (eq. 12)
* :mod:`gtsctl.friction` -- Stribeck friction (eq. 3) and its two lines (eqs. 4-7)
* :mod:`gtsctl.dynamics` -- the equations of the three models (one source of truth)
* :mod:`gtsctl.plants` -- the models as ``control.NonlinearIOSystem``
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
