"""Switching surfaces near a point: where a model is not differentiable, and the sides to linearize on."""

from __future__ import annotations

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from gtsctl.models import dynamics as dyn
from gtsctl.models.backlash import dead_zone, smooth_dead_zone
from gtsctl.params import TABLE1, GearboxParams

__all__ = ['smooth_ts_zero']


# --------------------------------------------------------------------------------------
# switching surfaces
# --------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Side:
    label: str
    move: Callable  # (x, tau, contact) -> (x, tau, contact)


@dataclasses.dataclass(frozen=True)
class Surface:
    reason: str
    sides: tuple[_Side, ...]


def smooth_ts_zero(params: GearboxParams = TABLE1) -> float:
    """The q where Ts(q) = 0 (eq. 12), i.e. where eq. 15 gives B = J_m [rad].

    Ts is strictly increasing, negative at q = -alpha_l - 1 and positive at alpha_r + 1.

    Parameters
    ----------
    params : GearboxParams

    Returns
    -------
    float
        q0 with Ts(q0) = 0 [rad].

    See Also
    --------
    gtsctl.models.backlash.smooth_dead_zone : Ts of eq. 12.

    Examples
    --------
    >>> from gtsctl.models.backlash import smooth_dead_zone
    >>> p = TABLE1
    >>> q0 = smooth_ts_zero(p)
    >>> -p.alpha_l < q0 < p.alpha_r, abs(float(smooth_dead_zone(q0, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho))) < 1e-15
    (True, True)
    """
    p = params.vector()

    def ts(q):
        return float(smooth_dead_zone(q, p.k_r, p.k_l, p.alpha_r, p.alpha_l, p.rho))

    return float(brentq(ts, -p.alpha_l - 1.0, p.alpha_r + 1.0, xtol=1e-15, rtol=4 * np.finfo(float).eps))


def _set_q(q_new: float, k_g: float):
    def move(x, tau, contact):
        y = np.array(x, dtype=float)
        y[2] = q_new + k_g * y[0]
        return y, tau, contact
    return move


def _set_w(w_new: float):
    def move(x, tau, contact):
        y = np.array(x, dtype=float)
        y[3] = w_new
        return y, tau, contact
    return move


def _force_contact(flag: bool):
    def move(x, tau, contact):
        return x, tau, flag
    return move


def _cluster(value: float, candidates: list[tuple[float, str]], reach: float, step: float, name: str,
             make_move: Callable) -> Surface | None:
    """One surface for all candidate switching values within ``reach`` of ``value``."""
    near = sorted((v, sym, why) for v, sym, why in candidates if abs(value - v) <= reach)
    if not near:
        return None
    (lo, lo_sym, _), (hi, hi_sym, _) = near[0], near[-1]
    reason = "; ".join(f"{why} ({name} = {value:.6g}, within {reach:.2g} of {v:.6g})" for v, _, why in near)
    return Surface(reason, (_Side(f"{name}<{lo_sym}", make_move(lo - step)),
                             _Side(f"{name}>{hi_sym}", make_move(hi + step))))


def surfaces_near(plant: str, friction: str, x: np.ndarray, tau: float, params: GearboxParams,
                  v_stick: float, band: float) -> list[Surface]:
    p = params.vector()
    k_g = p.k_g
    q = x[2] - k_g * x[0]
    reach_q = band * (1.0 + k_g)      # ||ds/dx||_1 of s = q - const
    out: list[Surface] = []
    if plant in ("physical", "hybrid4"):
        cands = [(p.alpha_r, "alpha_r", "q = alpha_r: right corner of the exact dead zone (eq. 2)"),
                 (-p.alpha_l, "-alpha_l", "q = -alpha_l: left corner of the exact dead zone (eq. 2)")]
        s = _cluster(q, cands, reach_q, 2 * reach_q, "q", lambda v: _set_q(v, k_g))
    else:
        cands = [(smooth_ts_zero(params), "q0", "Ts(q) = 0: eq. 15 gives B = J_m at this single q, "
                                          "J_m + J_l/k_g^2 on both sides")]
        s = _cluster(q, cands, reach_q, 2 * reach_q, "q", lambda v: _set_q(v, k_g))
    if s is not None:
        out.append(s)
    w = x[3]
    if friction == "two-line":
        cands = [(0.0, "0", "omega_m = 0: Coulomb jump a1 sign(omega_m) of the two-line friction (eq. 7)"),
                 (params.v_sw, "v_sw", "omega_m = v_sw: friction line d1 -> d2, slope b1 -> b2 (eqs. 6-7)"),
                 (-params.v_sw, "-v_sw", "omega_m = -v_sw: friction line d1 -> d2, slope b1 -> b2 (eqs. 6-7)")]
        s = _cluster(w, cands, band, 2 * band, "omega_m", _set_w)
        if s is not None:
            out.append(s)
    elif friction == "stribeck":
        reach = band + v_stick
        s = _cluster(w, [(0.0, "0", f"omega_m = 0: Stribeck jump F_s sign(omega_m) and stiction "
                               f"(Karnopp band {v_stick:.2g} rad/s, eq. 3)")], reach, 2 * reach, "omega_m", _set_w)
        if s is not None:
            q_now = x[2] - k_g * x[0]
            applied = tau - float(dead_zone(q_now, p.k_r, p.k_l, p.alpha_r, p.alpha_l))
            sides = s.sides
            if abs(applied) <= p.F_s:
                sides = sides + (_Side("stuck", _set_w(0.0)),)
            out.append(Surface(s.reason, sides))
    if plant == "hybrid4" and (q >= p.alpha_r - reach_q or q <= -p.alpha_l + reach_q):
        T = float(dyn.hybrid4_contact_torque(x, tau, p)[1])
        Jr = dyn.rigid_pair_inertia(p)
        Jlr = dyn.reflected_load_inertia(p)
        fw = max(abs(p.b1), abs(p.b2))
        grad = Jlr / Jr + abs(p.c_l / k_g - Jlr * p.c_l / (k_g * Jr)) + Jlr * fw / Jr
        if abs(T) <= band * grad:
            out.append(Surface(
                f"T_mesh = 0 on a flank: hybrid4 contact <-> release (constraint torque {T:.3g} N m, "
                f"within {band * grad:.2g})",
                (_Side("contact", _force_contact(True)), _Side("released", _force_contact(False)))))
    return out
