"""The model layer: the equations of the GTS as plain scalar kernels.

The rule of this layer: a kernel module imports nothing but ``numpy`` and ``math``
(``contracts`` also ``typing``, for its NamedTuples; ``tests/test_layout.py`` checks it), takes its parameters as a
:class:`~gtsctl.params.ParamVector` (a NamedTuple of floats) and uses only numpy
ufuncs, ``if`` on scalars and calls to other kernels.  That is what lets
:mod:`gtsctl.simulation.hybrid.compiled` hand the very same functions to numba, while
:mod:`gtsctl.systems` wraps them for python-control and :mod:`gtsctl.simulation.events`
calls them from Python.  Each derived quantity (v_sw of eq. 6, the reflected inertia
J_m + J_l/k_g^2, the outer-loop law v = M r - k z) is defined here once.

* :mod:`~gtsctl.models.backlash` -- dead zone Dead (eq. 2) and smooth dead zone Ts (eq. 12)
* :mod:`~gtsctl.models.friction` -- Stribeck friction (eq. 3), the two lines (eqs. 4-7)
* :mod:`~gtsctl.models.dynamics` -- the right-hand sides of the three models (eqs. 1, 8-18)
* :mod:`~gtsctl.models.fl_law` -- the feedback-linearizing law (eqs. 19-27) and the outer loop (eq. 29)
* :mod:`~gtsctl.models.loop` -- the FL closed loop (plant + law + outer loop) as kernels
* :mod:`~gtsctl.models.hybrid_gts` -- the GTS as a hybrid declaration (guards, transitions, field) for the event engine
* :mod:`~gtsctl.models.contracts` -- the data the kernels read (GtsConfig, GtsData, LoopConfig, LoopData)
* :mod:`~gtsctl.models.registry` -- plant and friction names and their integer codes
* :mod:`~gtsctl.models.scenario` -- the paper's simulation scenario (x0, r, t_final, poles)
"""

KERNEL_MODULES = ("backlash", "friction", "dynamics", "fl_law", "loop", "registry", "scenario", "hybrid_gts",
                  "contracts")
"""The modules of this layer; every one of them imports numpy and math only (``contracts``: and typing)."""
