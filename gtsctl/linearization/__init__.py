"""Operating points and linearization of the three models.

* :mod:`~gtsctl.linearization.operating_points` -- equilibria and steady-rotation trims
* :mod:`~gtsctl.linearization.jacobians` -- analytic Jacobians of the three models
* :mod:`~gtsctl.linearization.switching` -- non-differentiable points and one-sided models
* :mod:`~gtsctl.linearization.realization` -- tau -> theta_l transfer functions, poles, zeros
* :mod:`~gtsctl.linearization.linearize` -- :func:`linearize` and its result
"""
