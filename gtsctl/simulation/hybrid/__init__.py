"""One hybrid-simulation core: models declared as data, one engine, two back ends.

* :mod:`~gtsctl.simulation.hybrid.model` -- :class:`HybridModel` (a declaration's kernels + names), :class:`RawRun`
* :mod:`~gtsctl.simulation.hybrid.engine` -- the generic event engine (RK45, dense output, root finding), a kernel
* :mod:`~gtsctl.simulation.hybrid.stepper` -- its integrator: scipy's RK45 step and dense output, a kernel
* :mod:`~gtsctl.simulation.hybrid.compiled` -- the engine compiled against a declaration (numba, globals rewired)
* :mod:`~gtsctl.simulation.hybrid.scipy_backend` -- the same declaration on ``scipy.integrate.solve_ivp``
* :mod:`~gtsctl.simulation.hybrid.state_decided` -- the state-decided closed loop (``engine='ivp'``): one mode, no guards
* :mod:`~gtsctl.simulation.hybrid.gts` -- the GTS declarations (:mod:`gtsctl.models.hybrid_gts`) and their runner
* :mod:`~gtsctl.simulation.hybrid.trouble` -- what the GTS runs cannot integrate (a too-fast contact, a singular FL law), in words
* :mod:`~gtsctl.simulation.hybrid.worker` -- the compiled call that Ctrl-C and a wall-clock budget stop at once
"""
