"""The old home of :func:`gtsctl.simulation.events.simulate_events`'s result, for one release.

``EventSimResult`` is the one time result now, :class:`gtsctl.simulation.response.GtsResponse`
(docs/vocabulary.md); :class:`~gtsctl.simulation.response.Event` lives with it.  Both names
still import from here.
"""

from __future__ import annotations

from gtsctl.simulation.response import Event, GtsResponse

__all__: list[str] = []

EventSimResult = GtsResponse
"""The old name of the event engine's result: the one class (docs/vocabulary.md)."""
_ = Event  # re-exported for the old import path
