"""Control design: the outer-loop gains for any poles and the symbolic check of the FL law.

* :mod:`~gtsctl.design.outer_loop` -- k and M from the characteristic polynomial (eqs. 28-31)
* :mod:`~gtsctl.design.fl_symbolic` -- a generic SISO feedback-linearization builder (sympy)
"""
