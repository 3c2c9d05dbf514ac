"""What the GTS engine cannot integrate, said before or after a run: the causes behind a failure.

:func:`stiffness_problem` (and :func:`loop_stiffness_problem` for a loop's plant and FL design
model): a mesh contact oscillating faster than :data:`RESOLVABLE_PERIOD` of the run is refused
before it (k_r = 1e12 with J_m = 1e-12, or a stiffness of 1e100).  :func:`fl_law_problem`: the FL
law's slope Ts'(q) (eq. 12) underflowed, so Lg Lf^3 h = 0 (rho = 1e9, or k_r = k_l = 1e12): named
where a run with the law diverged (issue 21).  Pure functions of the parameters; no run.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["RESOLVABLE_PERIOD", "stiffness_problem", "loop_stiffness_problem", "fl_law_problem"]


RESOLVABLE_PERIOD = 1e-9
"""A contact oscillation faster than this fraction of ``t_final`` is refused as numerical trouble:
RK45 cannot resolve it within the float resolution of the time axis (issue 21)."""


def stiffness_problem(p, t_final: float, whose: str = "") -> str:
    """Why the mesh stiffness of ``p`` cannot be integrated over ``t_final``, or ``''`` if it can.

    The contact oscillation (:func:`gtsctl.models.dynamics.contact_frequency`) must last at
    least :data:`RESOLVABLE_PERIOD` of ``t_final``; a faster one (a stiffness of 1e100, or
    k_r = 1e12 with J_m = 1e-12) makes the run crawl, underflow its step or overflow.

    Parameters
    ----------
    p : ParamVector or GearboxParams
        Gearbox parameters (:meth:`gtsctl.params.GearboxParams.vector`).
    t_final : float
        Length of the run [s].
    whose : str
        Words before "the mesh stiffness" (e.g. ``"in the FL law's design model, "``).

    Returns
    -------
    str
        One line naming the stiffness, the contact period and the remedy; ``''`` if resolvable.

    See Also
    --------
    failure_message, fl_law_problem
    gtsctl.limit_cycles.detection.simulate_pid_loop : refuses such a loop before its run.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> stiffness_problem(TABLE1.vector(), 10.0)                    # period 2 pi/sqrt(45) = 0.94 s
    ''
    >>> stiffness_problem(TABLE1.replace(k_r=1e12, J_m=1e-12).vector(), 10.0)
    'the mesh stiffness k_r = 1e+12, k_l = 0.2 [N m/rad] (with J_m = 1e-12, J_l = 0.5, k_g = 5) gives a contact period of 6.28e-12 s, too fast to integrate over t_final = 10 s (below 1e-09 of it): lower the stiffness'
    """
    from gtsctl.models.dynamics import contact_frequency

    w_c = contact_frequency(p)
    period = 2.0 * math.pi / w_c if w_c > 0.0 else math.inf
    if period >= RESOLVABLE_PERIOD * t_final:  # False for an overflow too (w_c = inf: period 0)
        return ""
    return (f"{whose}the mesh stiffness k_r = {p.k_r:g}, k_l = {p.k_l:g} [N m/rad] (with J_m = {p.J_m:g}, "
            f"J_l = {p.J_l:g}, k_g = {p.k_g:g}) gives a contact period of {period:.3g} s, too fast to integrate "
            f"over t_final = {t_final:g} s (below {RESOLVABLE_PERIOD:g} of it): lower the stiffness")


def loop_stiffness_problem(plant: str, p, pd, t_final: float) -> str:
    """:func:`stiffness_problem` of a loop: the plant's stiffness (not hybrid4's, whose contact is rigid),
    then the FL law's design model's (``pd``, if the loop has the law), or ``''``.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
        The plant.
    p : ParamVector or GearboxParams
        The plant's parameters.
    pd : ParamVector or GearboxParams or None
        The parameters the FL law is designed on; None for a loop without it.
    t_final : float
        Length of the run [s].

    Returns
    -------
    str
        The first problem found, or ``''``.

    See Also
    --------
    stiffness_problem

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> stiff = TABLE1.replace(k_r=1e12, J_m=1e-12).vector()
    >>> loop_stiffness_problem("hybrid4", stiff, None, 10.0)         # a rigid contact: nothing to resolve
    ''
    >>> loop_stiffness_problem("hybrid4", stiff, stiff, 10.0)[:51]   # but the FL law's model is this stiff
    "in the FL law's design model, the mesh stiffness k_"
    """
    why = "" if plant == "hybrid4" else stiffness_problem(p, t_final)
    if not why and pd is not None:
        why = stiffness_problem(pd, t_final, "in the FL law's design model, ")
    return why


def fl_law_problem(pd, x=None) -> str:
    """Why the FL law designed on ``pd`` is singular at ``x`` (or, ``x`` None, in the gap), or ``''``.

    The law divides by Lg Lf^3 h = (k_g/J_l) Ts'(q)/B (eq. 23); in the gap Ts'(q) (eq. 12)
    is the flanks' stiffness times logistic terms of rho k (q - alpha).  Once rho k times the
    distance to both flanks is above -ln(eps) ~ 36, Ts' is below eps k: the law is
    ill-conditioned (a torque of ~1/eps), and at ~745 Ts' underflows to 0 and the law is
    singular (rho = 1e9, or k_r = k_l = 1e12 with rho = 20, at the paper's state).

    Parameters
    ----------
    pd : ParamVector or GearboxParams
        The design model's parameters.
    x : sequence of 4 floats, optional
        The state [rad, rad/s, rad, rad/s]; default: the middle of the gap,
        q = (alpha_r - alpha_l)/2.

    Returns
    -------
    str
        One line naming rho, k_r, k_l, q and the remedy; ``''`` if Ts'(q) > eps max(k_r, k_l).

    See Also
    --------
    failure_message, stiffness_problem
    gtsctl.models.fl_law.fl_torque : reports FL_SINGULAR there.

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> fl_law_problem(TABLE1.vector(), [2.0, 0.5, 10.0, 1.0])      # the paper: Ts'(0) = 0.247 N m/rad
    ''
    >>> fl_law_problem(TABLE1.replace(rho=1e9).vector(), [2.0, 0.5, 10.0, 1.0])
    "the FL law is singular at q = 0 rad: the smooth dead zone's slope Ts'(q) = 0 N m/rad (eq. 12 with rho = 1e+09 1/(N m), k_r = 0.3, k_l = 0.2 N m/rad: rho k_r (alpha_r - q) = 3e+05, rho k_l (q + alpha_l) = 4e+05, above 36) makes Lg Lf^3 h = 0 (eq. 23); give a finite tau_max, or a smaller rho or stiffness"
    """
    from gtsctl.models.backlash import smooth_dead_zone_d1

    q = 0.5 * (pd.alpha_r - pd.alpha_l) if x is None else float(x[2]) - pd.k_g * float(x[0])
    slope = float(smooth_dead_zone_d1(q, pd.k_r, pd.k_l, pd.alpha_r, pd.alpha_l, pd.rho))
    eps = float(np.finfo(float).eps)
    if slope > eps * max(pd.k_r, pd.k_l):
        return ""
    kind = "singular" if slope == 0.0 else "ill-conditioned"
    where = "in the gap, at q" if x is None else "at q"
    return (f"the FL law is {kind} {where} = {q:.6g} rad: the smooth dead zone's slope Ts'(q) = {slope:.3g} N m/rad "
            f"(eq. 12 with rho = {pd.rho:g} 1/(N m), k_r = {pd.k_r:g}, k_l = {pd.k_l:g} N m/rad: rho k_r (alpha_r - q) "
            f"= {pd.rho * pd.k_r * (pd.alpha_r - q):.3g}, rho k_l (q + alpha_l) = {pd.rho * pd.k_l * (q + pd.alpha_l):.3g}, "
            f"above {-math.log(eps):.0f}) makes Lg Lf^3 h {'= 0' if slope == 0.0 else '~ 0'} (eq. 23); give a finite "
            "tau_max, or a smaller rho or stiffness")
