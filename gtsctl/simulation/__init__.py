"""Simulators of the closed and open loops.

* :mod:`~gtsctl.simulation.simulator` -- :func:`simulate` and its result (the paper's scenario by default)
* :mod:`~gtsctl.simulation.metrics` -- settling time and the other step-response metrics
* :mod:`~gtsctl.simulation.output` -- CSV export and plots of a run
* :mod:`~gtsctl.simulation.events` -- event-driven simulation of the hybrid and discontinuous models
* :mod:`~gtsctl.simulation.compile` -- the numba helpers of the one compiled engine (:mod:`~gtsctl.simulation.hybrid`)
* :mod:`~gtsctl.simulation.fastpath` -- :class:`FastClosedLoop`, the compiled closed loop
* :mod:`~gtsctl.simulation.batch` -- many runs over parameter sets, with an executor hook
* :mod:`~gtsctl.simulation.bench` -- the benchmark behind ``gtsctl bench``
"""
