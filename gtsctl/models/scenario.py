"""The paper's simulation scenario (Section 5, Figs. 4-7): one place for its constants."""

PAPER_X0 = (2.0, 0.5, 10.0, 1.0)
"""Initial state x0 = (theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s])."""
PAPER_REFERENCE = 2.0
"""Step reference r for the load angle theta_l [rad]."""
PAPER_T_FINAL = 10.0
"""Simulated time [s]."""
PAPER_POLES = (-3.0, -3.0, -3.0, -3.0)
"""Closed-loop poles of the outer loop (eq. 28): all four at -3 [1/s]."""

__all__ = ["PAPER_X0", "PAPER_REFERENCE", "PAPER_T_FINAL", "PAPER_POLES"]
