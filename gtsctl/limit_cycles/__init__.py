"""Describing functions and limit cycles of the backlash.

* :mod:`~gtsctl.limit_cycles.describing` -- describing functions (dead zones, backlash, friction)
* :mod:`~gtsctl.limit_cycles.pid_loop` -- the PID loop on the load angle and its linear part G(s)
* :mod:`~gtsctl.limit_cycles.harmonic_balance` -- harmonic balance with Loeb's stability test
* :mod:`~gtsctl.limit_cycles.pid_prediction` -- the harmonic-balance prediction for the PID loop
* :mod:`~gtsctl.limit_cycles.detection` -- limit cycles found by simulation (Poincare section)
"""
