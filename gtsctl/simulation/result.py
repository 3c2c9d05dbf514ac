"""The old home of :func:`gtsctl.simulation.simulator.simulate`'s result, for one release.

``SimulationResult`` is the one time result now, :class:`gtsctl.simulation.response.GtsResponse`
(docs/vocabulary.md); the name still imports from here.  Its methods ``settling_time()``,
``max_abs_tau()`` and ``overshoot()`` are entries of ``.metrics``; ``metrics()`` is the
property ``.metrics`` (each old form raises one line naming the new one).
"""

from __future__ import annotations

from gtsctl.simulation.response import GtsResponse

__all__: list[str] = []

SimulationResult = GtsResponse
"""The old name of :func:`simulate`'s result: the one class (docs/vocabulary.md)."""
