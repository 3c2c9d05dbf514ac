"""Simulators of the closed and open loops.

* :mod:`~gtsctl.simulation.simulator` -- :func:`simulate` and its result (the paper's scenario by default)
* :mod:`~gtsctl.simulation.metrics` -- settling time and the other step-response metrics
* :mod:`~gtsctl.simulation.output` -- CSV export and plots of a run
* :mod:`~gtsctl.simulation.events` -- event-driven simulation of the hybrid and discontinuous models
* :mod:`~gtsctl.simulation.rk45` -- the compiled Dormand-Prince 5(4) integrator (a kernel)
* :mod:`~gtsctl.simulation.compile` -- numba copies of the kernels (one source of truth)
* :mod:`~gtsctl.simulation.fastpath` -- :class:`FastClosedLoop`, the compiled closed loop
* :mod:`~gtsctl.simulation.batch` -- many runs over parameter sets, with an executor hook
* :mod:`~gtsctl.simulation.bench` -- the benchmark behind ``gtsctl bench``
"""
