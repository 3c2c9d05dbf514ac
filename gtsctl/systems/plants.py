"""The three GTS plants as ``control.NonlinearIOSystem`` objects.

=============  ======================================================  =============
factory        model                                                   paper
=============  ======================================================  =============
``physical``   two inertias, exact dead-zone spring, selectable friction  eqs. 1-3, 7
``hybrid4``    four rules: backlash/contact x low/high speed            eqs. 8-11
``smooth``     two rules with the smooth dead zone Ts                   eqs. 12-18
=============  ======================================================  =============

Every plant has the input ``tau`` [N m], the states ``theta_l, omega_l, theta_m,
omega_m`` (x1..x4 of eq. 16, [rad] and [rad/s]) and the outputs: the four states,
``q = theta_m - k_g theta_l`` [rad], the mesh (transmitted) torque ``T_mesh`` [N m,
motor side] and ``mode`` (bit flags of :mod:`gtsctl.models.dynamics`).

The equations live in :mod:`gtsctl.models.dynamics`; this module only wraps them.  The
system's ``params`` are the :class:`~gtsctl.params.GearboxParams` fields, so they can
be overridden per simulation the python-control way (``params={'J_l': 1.0}``).
"""

from __future__ import annotations

from typing import Callable

import control as ct
import numpy as np

from gtsctl.models import dynamics as dyn
from gtsctl.models.registry import DEFAULT_V_STICK, FRICTION_MODELS, PLANT_KINDS, STATE_NAMES
from gtsctl.errors import GtsctlInputError
from gtsctl.params import FIELDS, TABLE1, GearboxParams, ParamVector
from gtsctl.validation import choice, instance, real_scalar
from gtsctl.vocabulary import retired

__all__ = [
    "STATE_NAMES",
    "PLANT_OUTPUT_NAMES",
    "PLANT_KINDS",
    "FRICTION_MODELS",
    "physical_plant",
    "hybrid4_plant",
    "smooth_plant",
    "make_plant",
    "param_vector",
]

PLANT_OUTPUT_NAMES = (*STATE_NAMES, "q", "T_mesh", "mode")
"""The outputs of every plant system: the states (:data:`~gtsctl.models.registry.STATE_NAMES`), then
the mesh angle q [rad], the mesh torque [N m] and the mode code."""


def param_vector(params: dict) -> ParamVector:
    """The python-control ``params`` dict as the kernels' :class:`ParamVector`.

    Parameters
    ----------
    params : dict
        Field name -> value, as python-control passes ``params`` to ``updfcn``.

    Returns
    -------
    ParamVector

    See Also
    --------
    gtsctl.params.GearboxParams.vector : the same from a GearboxParams.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> param_vector(TABLE1.to_dict()) == TABLE1.vector()
    True
    """
    return ParamVector._make(params[k] for k in FIELDS)


def _wrap(name: str, rhs: Callable, out: Callable, params: GearboxParams) -> ct.NonlinearIOSystem:
    """A ``ct.nlsys`` from a kernel pair ``rhs(x, tau, p)`` / ``out(x, tau, p)``."""

    def updfcn(t, x, u, prm):
        return np.array(rhs(x, u[0], param_vector(prm)), dtype=float)

    def outfcn(t, x, u, prm):
        q, T, mode = out(x, u[0], param_vector(prm))
        return np.array([x[0], x[1], x[2], x[3], q, T, mode], dtype=float)

    instance("params", params, GearboxParams)
    return ct.nlsys(
        updfcn, outfcn, name=name, inputs=["tau"], states=list(STATE_NAMES), outputs=list(PLANT_OUTPUT_NAMES),
        params=params.to_dict(),
    )


def physical_plant(
    params: GearboxParams = TABLE1,
    friction: str = "viscous",
    v_stick: float = DEFAULT_V_STICK,
    name: str = "physical",
) -> ct.NonlinearIOSystem:
    """Two-inertia model of eq. 1 with the exact dead zone of eq. 2.

    Parameters
    ----------
    params : GearboxParams
        Gearbox parameters (default Table 1).
    friction : {'viscous', 'stribeck', 'two-line'}
        Motor friction: ``c_m w`` only; Stribeck with stiction (eq. 3); or the lines of eq. 7.
        The load always has viscous friction ``c_l``.
    v_stick : float
        Karnopp stick band for ``'stribeck'`` [rad/s]: ``|omega_m| <= v_stick`` counts as v = 0.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``tau`` [N m]; states and first outputs ``theta_l, omega_l, theta_m, omega_m``
        [rad, rad/s]; outputs ``q`` [rad], ``T_mesh`` [N m], ``mode`` (bit flags of
        :mod:`gtsctl.models.dynamics`).

    See Also
    --------
    hybrid4_plant, smooth_plant, make_plant

    Examples
    --------
    >>> sys = physical_plant(friction="stribeck")
    >>> sys.input_labels, sys.nstates
    (['tau'], 4)
    """
    if friction not in dyn.FRICTION_CODES:
        choice("friction", friction, FRICTION_MODELS)
    if not (np.isfinite(real_scalar("v_stick", v_stick, unit="rad/s")) and v_stick >= 0.0):
        raise GtsctlInputError(f"v_stick = {v_stick!r} must be a finite speed >= 0 [rad/s]")
    code = dyn.FRICTION_CODES[friction]

    def rhs(x, tau, p):
        return dyn.physical_rhs(x, tau, p, code, v_stick)

    def out(x, tau, p):
        return dyn.physical_out(x, tau, p, code, v_stick)

    return _wrap(name, rhs, out, params)


def hybrid4_plant(params: GearboxParams = TABLE1, name: str = "hybrid4") -> ct.NonlinearIOSystem:
    """Four-rule hybrid model of eqs. 8-11 (rigid contact, two-line friction).

    The mode is decided from the state: contact while the gap is closed and the mesh
    torque presses the flanks together (see :func:`gtsctl.models.dynamics.hybrid4_rhs`).
    ``input_output_response`` cannot apply the impact reset at the gap closing;
    :mod:`gtsctl.simulation.events` can.

    Parameters
    ----------
    params : GearboxParams
        Gearbox parameters (default Table 1).
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Signals as :func:`physical_plant`.

    See Also
    --------
    physical_plant : the exact dead zone with the friction models.
    smooth_plant : the smooth model the FL law is designed on.
    gtsctl.simulation.events.simulate_events : the same model with plastic impacts.

    Examples
    --------
    >>> sys = hybrid4_plant()
    >>> [float(v) for v in sys.output(0.0, [0.0, 0.0, 0.0, 0.0], [0.0])][-1]  # mode 0: backlash, low speed
    0.0
    """
    return _wrap(name, dyn.hybrid4_rhs, dyn.hybrid4_out, params)


def smooth_plant(params: GearboxParams = TABLE1, name: str = "smooth") -> ct.NonlinearIOSystem:
    """The paper's proposed two-rule model, eqs. 13-18, with errata E6-E8.

    Parameters
    ----------
    params : GearboxParams
        Gearbox parameters (default Table 1); ``rho`` sets the softness of Ts (eq. 12).
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Signals as :func:`physical_plant`; ``T_mesh`` is Ts(q).

    See Also
    --------
    hybrid4_plant, physical_plant
    gtsctl.systems.closed_loop.fl_law_system : the law designed on this model.

    Examples
    --------
    >>> sys = smooth_plant()
    >>> print(f"{float(sys.output(0.0, [0.0, 0.0, 0.0, 0.0], [0.0])[5]):.3g}")  # Ts(0) [N m]: not 0, the gap is asymmetric
    4.98e-05
    """
    return _wrap(name, dyn.smooth_rhs, dyn.smooth_out, params)


def make_plant(kind: str, params: GearboxParams = TABLE1, **options) -> ct.NonlinearIOSystem:
    """Plant by name: ``'smooth'``, ``'hybrid4'`` or ``'physical'`` (options go to its factory).

    Parameters
    ----------
    kind : {'smooth', 'hybrid4', 'physical'}
        The model (:data:`gtsctl.models.registry.PLANT_KINDS`).
    params : GearboxParams
        Gearbox parameters (default Table 1).
    **options
        Keywords of the factory, e.g. ``friction='stribeck'`` for the physical plant.

    Returns
    -------
    control.NonlinearIOSystem

    See Also
    --------
    physical_plant, hybrid4_plant, smooth_plant

    Examples
    --------
    >>> make_plant("physical", friction="two-line").name
    'physical'
    """
    factories = {"smooth": smooth_plant, "hybrid4": hybrid4_plant, "physical": physical_plant}
    if kind not in factories:
        choice("plant", kind, PLANT_KINDS)
    return factories[kind](params, **options)


__getattr__ = retired(__name__)  # a retired name answers with its successor (docs/vocabulary.md)
