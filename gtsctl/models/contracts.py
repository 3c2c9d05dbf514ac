"""The kernels' contract types: the data ``d`` every kernel of the engine and the fast path reads.

NamedTuples of scalars, parameter vectors and one float64 buffer: numba passes them to the
compiled kernels as structs, and Python reads them by name.  The kernels of this folder only
read their fields (``d.p.k_g``, ``d.c.plant``); the simulation layer builds them
(:func:`gtsctl.simulation.hybrid.gts.gts_config`, :func:`~gtsctl.simulation.hybrid.gts.gts_data`,
:meth:`gtsctl.simulation.fastpath.FastClosedLoop.config`).

- :class:`GtsConfig`, :class:`GtsData`: the event-exact declaration (:mod:`gtsctl.models.hybrid_gts`);
- :class:`LoopConfig`, :class:`LoopData`: the state-decided loop (:mod:`gtsctl.models.loop`).

The one kernel module that imports ``typing`` (for ``NamedTuple``; ``tests/test_layout.py``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gtsctl.models.hybrid_gts import buffer_parts, data_buffer

__all__ = ["GtsConfig", "GtsData", "LoopConfig", "LoopData", "NO_LINEAR", "NO_TABLE", "NO_AUX"]


class GtsConfig(NamedTuple):
    """The loop around the plant, as scalars (understood by Python and numba).

    Build it with :func:`gts_config` (names, validated) rather than by position.

    Parameters
    ----------
    plant : int
        Plant code, a value of :data:`gtsctl.models.registry.PLANT_CODES`.
    friction : int
        Motor-friction code, a value of :data:`gtsctl.models.registry.FRICTION_CODES` (the
        physical plant; hybrid4 and smooth use the two lines, ``FRICTION_TWO_LINE``).
    ctrl : int
        Controller kind (:mod:`gtsctl.models.hybrid_gts`): ``CTRL_CONSTANT`` (torque ``tau0``),
        ``CTRL_FL`` (the FL law designed on the design parameters, outer loop
        v = M r - k z of eq. 29), ``CTRL_LINEAR`` (the data's linear controller gives the
        torque) or ``CTRL_FL_LINEAR`` (the FL law with the data's linear outer loop).
    tau0 : float
        Constant motor torque of ``CTRL_CONSTANT`` [N m].
    r : float
        Constant reference for theta_l [rad].
    k1, k2, k3, k4 : float
        Outer-loop gains k of eq. 29 [1/s^4, 1/s^3, 1/s^2, 1/s on z1..z4].
    M : float
        Reference gain of eq. 29 [1/s^4].
    tau_max : float
        Torque limit [N m] (``inf``: none).
    sliding : int
        ``SLIDE_STICK`` (default behaviour: the motor may stick or slide at omega_m = 0) or
        ``SLIDE_CROSS`` (a diagnostic that never holds the motor in Filippov sliding).
    sign_at_rest : int
        The FL law's sign(omega_m) with the motor held at 0 (``SIGN_ZERO`` / ``SIGN_TORQUE``
        of :mod:`gtsctl.models.hybrid_gts`; see :data:`SIGN_AT_REST`).

    See Also
    --------
    gts_config : builds it from names and a design.
    GtsData : the config with the parameter vectors.

    Examples
    --------
    >>> from gtsctl.design.outer_loop import design_outer_loop
    >>> from gtsctl.models import hybrid_gts as hg
    >>> from gtsctl.simulation.hybrid.gts import gts_config
    >>> c = gts_config("hybrid4", "viscous", design=design_outer_loop(-3.0), r=2.0)
    >>> (c.k1, c.k2, c.k3, c.k4, c.M)   # (s + 3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81 (eq. 31)
    (81.0, 108.0, 54.0, 12.0, 81.0)
    >>> c.ctrl == hg.CTRL_FL, c.friction   # hybrid4 always runs the two-line friction (code 2)
    (True, 2)
    """

    plant: int
    friction: int
    ctrl: int
    tau0: float
    r: float
    k1: float
    k2: float
    k3: float
    k4: float
    M: float
    tau_max: float
    sliding: int
    sign_at_rest: int = 0


NO_LINEAR = (np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((1, 0)), np.zeros((1, 5)))
"""The (A, B, C, D) of "no linear controller" (no states, zero output)."""
NO_TABLE = np.zeros((0, 3))
"""The table of "no tabulated input"."""
NO_AUX = data_buffer(NO_LINEAR, NO_TABLE)
"""The buffer of "no linear controller, no table" (every configuration has the same field types for numba)."""


class GtsData(NamedTuple):
    """Everything the declaration reads (the ``d`` argument of every kernel and of the engine).

    Build it with :func:`gts_data` (the linear controller and the table packed into one
    contiguous float64 buffer, as the compiled engine takes it).

    Parameters
    ----------
    p : ParamVector
        Plant parameters (:meth:`gtsctl.params.GearboxParams.vector`, SI units of Table 1).
    pd : ParamVector
        Parameters the FL law is designed on (the plant's, unless studying a mismatch).
    c : GtsConfig
        The loop around the plant.
    aux : ndarray, optional
        One float64 buffer (:func:`gtsctl.models.hybrid_gts.data_buffer`) holding the linear
        controller (A, B, C, D) of the ``CTRL_LINEAR`` / ``CTRL_FL_LINEAR`` kinds, shapes
        (n_c, n_c), (n_c, 5), (1, n_c), (1, 5), inputs r [rad] and x1..x4 (``CTRL_LINEAR``:
        output the torque [N m]) or z1..z4 (``CTRL_FL_LINEAR``: output v), and the tabulated
        torque of the ``CTRL_TABLE`` kind, rows (t_k [s], tau_k [N m], slope s_k [N m/s])
        (:func:`gtsctl.models.hybrid_gts.table_torque`).  Default :data:`NO_AUX` (n_c = 0, zero
        output; no table).  One array rather than five: numba passes every array at every
        kernel call as seven to nine machine words with a reference count (docs/compile-time.md).

    Attributes
    ----------
    lc : tuple of 4 ndarray
        The linear controller (A, B, C, D), read back from ``aux`` (Python only).
    tab : ndarray, shape (n, 3)
        The table, read back from ``aux`` (Python only).

    See Also
    --------
    gtsctl.simulation.hybrid.gts.gts_data : builds it.
    gtsctl.simulation.hybrid.gts.run_gts : runs a declaration on it.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.hybrid.gts import gts_config, gts_data
    >>> d = gts_data(TABLE1.vector(), TABLE1.vector(), gts_config("physical", "viscous"))
    >>> d.p.alpha_r, d.p.alpha_l   # Table 1: the asymmetric gap [rad]
    (0.001, 0.002)
    >>> [m.shape for m in d.lc]    # NO_LINEAR: no controller states
    [(0, 0), (0, 5), (1, 0), (1, 5)]
    """

    p: tuple
    pd: tuple
    c: GtsConfig
    aux: np.ndarray = NO_AUX

    @property
    def lc(self) -> tuple:
        return buffer_parts(self.aux)[0]

    @property
    def tab(self) -> np.ndarray:
        return buffer_parts(self.aux)[1]


class LoopConfig(NamedTuple):
    """Everything the closed-loop right-hand side needs besides x and the parameters.

    A NamedTuple of scalars, understood by both Python and numba (the ``c`` argument of the
    kernels of :mod:`gtsctl.models.loop`).  Build it with
    :meth:`gtsctl.simulation.fastpath.FastClosedLoop.config` rather than by position.

    Parameters
    ----------
    r : float
        Constant reference for theta_l [rad].
    k1, k2, k3, k4 : float
        Outer-loop gains k of eq. 29, v = M r - k z [1/s^4, 1/s^3, 1/s^2, 1/s on z1..z4].
    M : float
        Reference gain of eq. 29 [1/s^4].
    tau_max : float
        Torque limit [N m] (``inf``: none).
    plant : int
        A :data:`gtsctl.models.registry.PLANT_CODES` value.
    friction : int
        A :data:`gtsctl.models.registry.FRICTION_CODES` value (physical plant).
    v_stick : float
        Karnopp band of the Stribeck friction [rad/s] (physical plant).

    See Also
    --------
    gtsctl.simulation.fastpath.FastClosedLoop : builds it (``.config(r)``).
    gtsctl.models.loop.closed_loop_rhs : reads it.

    Examples
    --------
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> c = FastClosedLoop("physical", friction="stribeck").config(2.0)
    >>> (c.k1, c.k2, c.k3, c.k4, c.M)    # poles -3: (s + 3)^4 = s^4 + 12 s^3 + 54 s^2 + 108 s + 81 (eq. 31)
    (81.0, 108.0, 54.0, 12.0, 81.0)
    >>> c.plant, c.friction              # PLANT_CODES['physical'], FRICTION_CODES['stribeck']
    (2, 1)
    """

    r: float
    k1: float
    k2: float
    k3: float
    k4: float
    M: float
    tau_max: float
    plant: int
    friction: int
    v_stick: float


class LoopData(NamedTuple):
    """What the state-decided declaration reads (its ``d``): parameter vectors and the loop.

    Parameters
    ----------
    p : ParamVector
        The plant's parameters.
    pd : ParamVector
        The parameters the FL law is designed on.
    c : LoopConfig
        Reference, gains, torque limit, plant and friction codes.

    See Also
    --------
    loop_data : builds it for a FastClosedLoop.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> from gtsctl.simulation.fastpath import FastClosedLoop
    >>> d = LoopData(TABLE1.vector(), TABLE1.vector(), FastClosedLoop().config(2.0))
    >>> d.c.r, d.p.alpha_r       # Table 1 gap [rad]
    (2.0, 0.001)
    """

    p: tuple
    pd: tuple
    c: LoopConfig
