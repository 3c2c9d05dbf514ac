"""The models as python-control systems.

* :mod:`~gtsctl.systems.plants` -- ``physical``, ``hybrid4``, ``smooth`` as ``control.NonlinearIOSystem``
* :mod:`~gtsctl.systems.closed_loop` -- plant + FL block + outer loop by ``control.interconnect``
"""
