"""Self-checking exercises of the labs: each function says right or wrong, with a hint.

Longer than 500 lines: the twenty-eight exercises of the seven labs, each a short function
with its hand derivation and its numpydoc sections (the code is under 600 lines; the code
tasks' checks, ``check_*_code``, walk several cases each).

Every check computes its expected answer itself, from a closed form or a hand derivation
that its docstring names, with the tolerance it states; it never calls the library function
that the learner is asked to reproduce.  A check returns a :class:`CheckResult`, which
prints (and renders in Jupyter) as one line, and is truthy when the answer is right.

Examples
--------
>>> check_switching_speed(0.41)
right: v_sw = (a1 - a2)/(b2 - b1) = 0.41013 rad/s (eq. 6)
>>> bool(check_switching_speed(-0.41))
False
"""

from __future__ import annotations

import dataclasses
import html
import math
from typing import Any, Sequence

import numpy as np

from gtsctl.models.registry import STATE_NAMES
from gtsctl.params import TABLE1, GearboxParams

__all__ = [
    "CheckResult",
    "check_dead_zone",
    "check_smooth_kink_error",
    "check_switching_speed",
    "check_breakaway_torque",
    "check_update_code",
    "check_relative_degree",
    "check_gains",
    "check_gains_code",
    "check_place_repeated",
    "check_settling_ratio",
    "check_impact_speed",
    "check_exact_switch_count",
    "check_impact_code",
    "check_gap_eigenvalues",
    "check_contact_frequency",
    "check_jacobian_code",
    "check_dead_zone_df",
    "check_df_quadrature",
    "check_cycle_exists",
    "check_df_fails",
    "check_compensation_jump",
    "check_zero_error_plant",
    "check_sweep_code",
    "check_planned_motion",
    "check_widest_interval",
    "check_table1_in_interval",
    "check_design_code",
    "check_better_design",
]


@dataclasses.dataclass(frozen=True)
class CheckResult:
    """Verdict of one exercise.

    Attributes
    ----------
    ok : bool
        True when the answer is right (within the stated tolerance).
    message : str
        What was expected, or what was wrong with the answer.
    hint : str
        A pointer for a wrong answer ('' when right).

    See Also
    --------
    check_switching_speed : one of the exercises that return it.

    Examples
    --------
    >>> result = CheckResult(False, "v_sw = 0.41013 rad/s expected", hint="eq. 6")
    >>> bool(result), result
    (False, not yet: v_sw = 0.41013 rad/s expected Hint: eq. 6)
    """

    ok: bool
    message: str
    hint: str = ""

    def __bool__(self) -> bool:
        return self.ok

    def __repr__(self) -> str:
        if self.ok:
            return f"right: {self.message}"
        return f"not yet: {self.message}" + (f" Hint: {self.hint}" if self.hint else "")

    def _repr_html_(self) -> str:
        colour = "#1a7f37" if self.ok else "#b35900"
        hint = f" <i>Hint:</i> {_link_errata(html.escape(self.hint))}" if not self.ok and self.hint else ""
        return f'<p style="color:{colour}"><b>{"right" if self.ok else "not yet"}</b>: ' \
               f'{_link_errata(html.escape(self.message))}{hint}</p>'


#: where a lab's notebook finds the errata (notebooks/ and docs/ are siblings); the docs build
#: sets ``GTSCTL_ERRATA_LINK`` to the site's page
ERRATA_LINK = "../docs/errata.md"


def _link_errata(text: str) -> str:
    """'erratum E5' -> a link to the errata page, in HTML already escaped."""
    import os
    import re

    link = html.escape(os.environ.get("GTSCTL_ERRATA_LINK", ERRATA_LINK))
    return re.sub(r"\b(errat(?:um|a) E\d+)\b", lambda m: f'<a href="{link}">{m.group(1)}</a>', text)


def _number(answer: Any) -> float | None:
    try:
        value = float(answer)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


#: relative tolerance of a number worked out by hand: a 3-significant-figure answer passes
#: (rounding to 3 figures moves a value by at most 0.5 % of it)
HAND_RTOL = 5e-3


def _percent(rtol: float) -> str:
    return f"{rtol * 100:.2g} %"


def _close(answer: Any, expected: float, rtol: float, what: str, hint: str, unit: str = "",
           atol: float = 0.0) -> CheckResult:
    if isinstance(answer, (bool, np.bool_, str)):
        return CheckResult(False, f"{what}: {answer!r} is not a number; answer with a number such as 0.123 "
                                  "(no quotes).", hint)
    value = _number(answer)
    if value is None:
        return CheckResult(False, f"{what}: {answer!r} is not a finite number; answer with a number such as "
                                  "0.123.", hint)
    if abs(value - expected) <= atol + rtol * abs(expected):
        return CheckResult(True, f"{what} = {expected:.5g}{unit}")
    return CheckResult(False, f"{what}: {value:.5g}{unit} is off by more than {_percent(rtol)}.", hint)


def _normal(text: str) -> str:
    """'Event-driven ', 'smooth model' -> 'event driven', 'smooth' (case, dashes, a trailing 'model')."""
    words = str(text).strip().lower().replace("-", " ").replace("_", " ").split()
    while len(words) > 1 and words[-1] in ("model", "plant", "friction", "method"):
        words.pop()
    return " ".join(words)


def _word(answer: Any, expected: str, accepted: Sequence[str], what: str, hint: str,
          choices: Sequence[str] = ()) -> CheckResult:
    forms = " or ".join(repr(c) for c in (choices or (expected,)))
    if not isinstance(answer, str):
        return CheckResult(False, f"{what}: {answer!r} is not a word; answer with a string, {forms}.", hint)
    if _normal(answer) in {_normal(a) for a in (*accepted, expected)}:
        return CheckResult(True, f"{what}: {expected}")
    if choices and _normal(answer) not in {_normal(c) for c in choices}:
        return CheckResult(False, f"{what}: {answer!r} is not one of the choices; answer {forms}.", hint)
    return CheckResult(False, f"{what}: {answer!r} is not it.", hint)


def _bool(answer: Any, expected: bool, what: str, hint: str) -> CheckResult:
    if not isinstance(answer, (bool, np.bool_)):
        kind = "a string" if isinstance(answer, str) else ("a number" if _number(answer) is not None
                                                           else "not True or False")
        return CheckResult(False, f"{what}: {answer!r} is {kind}; answer with Python's True or False "
                                  "(no quotes).", hint)
    if bool(answer) == expected:
        return CheckResult(True, f"{what}: {expected}")
    return CheckResult(False, f"{what}: not {bool(answer)}.", hint)


# ----------------------------------------------------------------------------------------
# lab 1: backlash and friction
# ----------------------------------------------------------------------------------------

def _not_a_function(func, name: str, hint: str) -> CheckResult:
    """The verdict on a code task given something that is not a function (often its call's result)."""
    return CheckResult(False, f"{func!r} is not a function; pass the function itself, {name} (no parentheses).", hint)

def check_dead_zone(answer: Any, q: float, params: GearboxParams = TABLE1) -> CheckResult:
    """Dead(q) [N m] by eq. 2 for one backlash angle ``q`` [rad]; rtol 5e-3 (3 figures).

    Expected: the three cases of eq. 2 written out here (k_r (q - alpha_r), 0, or
    k_l (q + alpha_l)).

    Parameters
    ----------
    answer : float
        The learner's Dead(q) [N m].
    q : float
        Backlash angle [rad].
    params : GearboxParams
        Parameters of the lab (default Table 1).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.models.backlash.dead_zone : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_dead_zone(0.0, q=0.01))   # q beyond alpha_r: Dead(q) != 0
    False
    """
    if q >= params.alpha_r:
        expected = params.k_r * (q - params.alpha_r)
    elif q <= -params.alpha_l:
        expected = params.k_l * (q + params.alpha_l)
    else:
        expected = 0.0
    return _close(answer, expected, HAND_RTOL, f"Dead({q:g} rad)",
                  "which of the three cases of eq. 2 is q in? The right flank starts at alpha_r, "
                  "the left one at -alpha_l.", " N m", atol=1e-12)


def check_smooth_kink_error(answer: Any, rho: float, params: GearboxParams = TABLE1) -> CheckResult:
    """Ts(alpha_r) - Dead(alpha_r) [N m] at the right corner for the softness ``rho``; rtol 5e-3.

    Expected: eq. 12 at q = alpha_r by hand, (ln 2 - ln(1 + e^{-rho k_l (alpha_r + alpha_l)}))/rho.
    (Only for a gap wide against 1/(rho k_l) is this close to the bound ln(2)/rho; with
    Table 1 the two logarithms nearly cancel.)

    Parameters
    ----------
    answer : float
        The learner's Ts(alpha_r) - Dead(alpha_r) [N m].
    rho : float
        Soft degree of eq. 12 [1/(N m)].
    params : GearboxParams
        Parameters of the lab (default Table 1).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.models.backlash.smooth_dead_zone : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_smooth_kink_error(1.0, rho=20.0))
    False
    """
    expected = (math.log(2.0) - math.log1p(math.exp(-rho * params.k_l * (params.alpha_r + params.alpha_l)))) / rho
    return _close(answer, expected, HAND_RTOL, f"Ts - Dead at q = alpha_r, rho = {rho:g}",
                  "evaluate both logarithms of eq. 12 at the corner q = alpha_r, and Dead there from eq. 2; "
                  "keep enough digits, the two logarithms nearly cancel.", " N m")


def check_switching_speed(answer: Any, params: GearboxParams = TABLE1) -> CheckResult:
    """v_sw [rad/s] where the two friction lines of ``params`` meet (eq. 6, erratum E5); rtol 5e-3.

    Expected: a1 + b1 v = a2 + b2 v solved by hand, v = (a1 - a2)/(b2 - b1).

    Parameters
    ----------
    answer : float
        The learner's v_sw [rad/s].
    params : GearboxParams
        Parameters of the lab (default Table 1).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.models.friction.switching_speed : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_switching_speed(-0.41))   # the sign of the printed formula
    False
    """
    expected = (params.a1 - params.a2) / (params.b2 - params.b1)
    return _close(answer, expected, HAND_RTOL, "v_sw = (a1 - a2)/(b2 - b1)",
                  "the switching speed is where the two lines give the same torque; it is a speed, so "
                  "positive (the paper's printed sign is erratum E5).", " rad/s (eq. 6)")


def check_breakaway_torque(answer: Any, params: GearboxParams = TABLE1) -> CheckResult:
    """Smallest constant motor torque [N m] that starts the motor from rest, teeth apart; rtol 5e-3.

    Expected: the stiction rule of eq. 3 as corrected in erratum E1: stuck while
    |applied torque| <= F_s, so breakaway at F_s.

    Parameters
    ----------
    answer : float
        The learner's torque [N m].
    params : GearboxParams
        Parameters of the lab (default Table 1).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.models.friction.stribeck_friction : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_breakaway_torque(0.0))
    False
    """
    return _close(answer, params.F_s, HAND_RTOL, "breakaway torque",
                  "in the gap the only torques on the motor are tau and friction. At rest, which law "
                  "decides the friction, the Stribeck curve of eq. 3 or the lines of eq. 7, and up to "
                  "what level does it hold (erratum E1)?", " N m")


def _dead_by_hand(q: float, p) -> float:
    """Dead(q) of eq. 2, its three cases written out (``p`` a GearboxParams)."""
    if q >= p.alpha_r:
        return p.k_r * (q - p.alpha_r)
    if q <= -p.alpha_l:
        return p.k_l * (q + p.alpha_l)
    return 0.0


def _state_text(x) -> str:
    return "(" + ", ".join(f"{float(v):g}" for v in x) + ")"


#: the state x = (theta_l, omega_l, theta_m, omega_m) and torque [N m] at which
#: :func:`check_update_code` evaluates the learner's system: at rest in the gap, moving in the
#: gap, on the right flank (q = 0.02 rad), on the left flank (q = -0.03 rad)
UPDATE_CASES = (((0.0, 0.0, 0.0, 0.0), 0.5), ((1.0, 0.5, 5.0005, 2.0), 1.0), ((0.1, 0.2, 0.52, 1.0), 0.3),
                ((0.1, -0.3, 0.47, -0.5), -0.2))
#: a second gearbox (every field of eq. 1 changed) that the check hands to the system as
#: ``params=``: numbers typed in instead of read from ``params`` fail there
OTHER_GEARBOX = TABLE1.replace(J_m=0.02, J_l=0.8, k_g=4.0, c_m=0.05, c_l=0.2, k_r=0.5, k_l=0.4, alpha_r=0.002,
                               alpha_l=0.003)
STATE_DERIVATIVES = ("theta_l'", "omega_l'", "theta_m'", "omega_m'")


def _eq1_by_hand(x, tau: float, p) -> np.ndarray:
    """Eq. 1 with viscous motor friction, written out: x' = (w_l, (k_g T - c_l w_l)/J_l, w_m, (tau - T - c_m w_m)/J_m)."""
    T = _dead_by_hand(x[2] - p.k_g * x[0], p)
    return np.array([x[1], (p.k_g * T - p.c_l * x[1]) / p.J_l, x[3], (tau - T - p.c_m * x[3]) / p.J_m])


def check_update_code(func: Any, sys: Any) -> CheckResult:
    """A code task: the learner's update function ``func`` of eq. 1 and the ``ct.nlsys`` ``sys`` built from it.

    The system must be a ``control.NonlinearIOSystem`` made from ``func``, with the states
    ``theta_l, omega_l, theta_m, omega_m`` (in this order) and the input ``tau``.  Its
    ``dynamics`` are evaluated at each of :data:`UPDATE_CASES`, first with the system's own
    ``params`` (they must be Table 1's fields) and then with ``params=`` of
    :data:`OTHER_GEARBOX`, and compared with eq. 1 written out here (the dead zone's three
    cases of eq. 2, viscous motor friction ``c_m omega_m``), rtol 1e-6: the first state and
    derivative that differ are named.

    Parameters
    ----------
    func : callable
        ``func(t, x, u, params) -> x'``, the update function [rad/s, rad/s^2, rad/s, rad/s^2].
    sys : control.NonlinearIOSystem
        ``ct.nlsys(func, ...)``.

    Returns
    -------
    CheckResult
        Truthy when right at every state for both gearboxes; one line naming what is wrong otherwise.

    See Also
    --------
    gtsctl.systems.plants.physical_plant : the library's model (the check does not call it).

    Examples
    --------
    An update function that forgets the load's friction is wrong once the load moves:

    >>> import control as ct
    >>> from gtsctl.models.backlash import dead_zone
    >>> def f(t, x, u, p):
    ...     T = dead_zone(x[2] - p["k_g"] * x[0], p["k_r"], p["k_l"], p["alpha_r"], p["alpha_l"])
    ...     return [x[1], p["k_g"] * T / p["J_l"], x[3], (u[0] - T - p["c_m"] * x[3]) / p["J_m"]]
    >>> sys = ct.nlsys(f, None, states=["theta_l", "omega_l", "theta_m", "omega_m"], inputs=["tau"],
    ...                params=TABLE1.to_dict())
    >>> print(check_update_code(f, sys).message)
    at x = (1, 0.5, 5.0005, 2), tau = 1 N m (Table 1): omega_l' = 0 is off.
    """
    import control as ct

    hint = ("eq. 1: q = theta_m - k_g theta_l, T = Dead(q) (eq. 2); the load gets k_g T and loses c_l omega_l, "
            "the motor gets tau and loses T and c_m omega_m; divide each by its inertia. Read every number "
            "from params (params['J_m'], ...).")
    if not callable(func):
        return _not_a_function(func, "gearbox_update", hint)
    if sys is None:
        return CheckResult(False, "the system is None; build it (the line marked 'your code') with "
                                  "ct.nlsys(gearbox_update, None, states=..., inputs=..., params=...).", hint)
    if not isinstance(sys, ct.NonlinearIOSystem):
        return CheckResult(False, f"the system is a {type(sys).__name__}, not a ct.nlsys; build it with "
                                  "ct.nlsys(gearbox_update, None, ...).", hint)
    if getattr(sys, "updfcn", None) is not func:
        return CheckResult(False, "the system is not built from your update function; pass gearbox_update "
                                  "as the first argument of ct.nlsys.", hint)
    try:
        unfinished = func(0.0, np.zeros(4), np.zeros(1), TABLE1.to_dict()) is None
    except Exception:  # the learner's code: judged, with its error, at the states below
        unfinished = False
    if unfinished:
        return CheckResult(False, "the update function returns None; complete it (the line marked 'your code') so "
                                  "that it returns the 4 derivatives.", hint)
    names = list(STATE_NAMES)
    if list(sys.state_labels) != names:
        return CheckResult(False, f"the states are {list(sys.state_labels)}; name them {names}, in this order "
                                  "(states=...).", hint)
    if list(sys.input_labels) != ["tau"]:
        return CheckResult(False, f"the inputs are {list(sys.input_labels)}; the one input is 'tau' "
                                  "(inputs=['tau']).", hint)
    for which, extra, p in (("Table 1", None, TABLE1), ("another gearbox, passed as params=", OTHER_GEARBOX.to_dict(),
                                                        OTHER_GEARBOX)):
        for x, tau in UPDATE_CASES:
            case = f"at x = {_state_text(x)}, tau = {tau:g} N m ({which})"
            try:
                got = sys.dynamics(0.0, np.array(x), np.array([tau]), params=extra)
            except KeyError as exc:
                return CheckResult(False, f"{case}: the update function raised KeyError {exc}; give the system "
                                          "its parameters, ct.nlsys(..., params=gtsctl.TABLE1.to_dict()).", hint)
            except Exception as exc:  # the learner's code: any error is an answer to explain
                return CheckResult(False, f"{case}: the update function raised {type(exc).__name__}: {exc}", hint)
            try:
                got = np.asarray(got, dtype=float)
            except (TypeError, ValueError):
                return CheckResult(False, f"{case}: the update function returned {got!r:.80}, not 4 numbers "
                                          "(did it return None?).", hint)
            if got.shape != (4,):
                return CheckResult(False, f"{case}: the update function returned shape {got.shape}; return the "
                                          "4 derivatives (theta_l', omega_l', theta_m', omega_m').", hint)
            expected = _eq1_by_hand(x, tau, p)
            bad = np.flatnonzero(~np.isclose(got, expected, rtol=1e-6, atol=1e-9))
            if bad.size:
                i = int(bad[0])
                return CheckResult(False, f"{case}: {STATE_DERIVATIVES[i]} = {got[i]:.6g} is off.", hint)
    return CheckResult(True, f"your ct.nlsys is eq. 1 at {len(UPDATE_CASES)} states (gap and both flanks), "
                             "for Table 1 and another gearbox")


# ----------------------------------------------------------------------------------------
# lab 2: FL design and pole placement
# ----------------------------------------------------------------------------------------
def check_relative_degree(answer: Any) -> CheckResult:
    """Relative degree of the smooth model from tau to y = theta_l.

    Expected: 4, by hand: tau enters x4' only; x4 -> x3 (x3' = x4) -> Ts(q) in x2' -> x2
    -> x1, so Lg h = Lg Lf h = Lg Lf^2 h = 0 and Lg Lf^3 h = k_g Ts'(q)/(J_l B) != 0 (eq. 23).

    Parameters
    ----------
    answer : int
        The learner's relative degree.

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.design.fl_symbolic.build_fl : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_relative_degree(2))
    False
    """
    if isinstance(answer, (bool, np.bool_)) or _number(answer) is None or float(answer) != int(float(answer)):
        return CheckResult(False, f"relative degree: {answer!r} is not a whole number; answer with one, such as 3.",
                           "count how many times you differentiate y before tau appears.")
    if int(float(answer)) == 4:
        return CheckResult(True, "relative degree 4 = n: the FL is exact, no internal dynamics")
    return CheckResult(False, f"relative degree {int(float(answer))} is not it.",
                       "tau acts on omega_m; follow it through theta_m, the mesh torque Ts(q) and "
                       "omega_l to theta_l, one derivative per step.")


def _charpoly_by_hand(poles) -> np.ndarray:
    """prod(s - p_i), highest power first, by repeated multiplication (no np.poly)."""
    c = np.array([1.0 + 0.0j])
    for p in poles:
        c = np.append(c, 0.0) - p * np.append(0.0, c)
    return c.real


def check_gains(k: Any, M: Any, poles) -> CheckResult:
    """Outer-loop gains k = [k1..k4] and M for the four ``poles`` (eqs. 29-31); rtol 5e-3.

    Expected: the coefficients of prod(s - p_i) = s^4 + c3 s^3 + c2 s^2 + c1 s + c0,
    multiplied out here factor by factor: k = [c0, c1, c2, c3], M = c0.

    Parameters
    ----------
    k : sequence of 4 float
        The learner's k1..k4 [1/s^4 .. 1/s].
    M : float
        The learner's forward gain [1/s^4].
    poles : sequence of 4 complex
        The poles [1/s].

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.design.outer_loop.design_outer_loop : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_gains([1, 1, 1, 1], 1, [-3, -3, -3, -3]))
    False
    """
    poles = np.broadcast_to(np.asarray(poles, dtype=complex), (4,)) if np.ndim(poles) == 0 else np.asarray(poles, dtype=complex)
    c = _charpoly_by_hand(poles)
    expected = c[1:][::-1]
    if k is None:
        return CheckResult(False, "no answer yet.", "k has one gain per z_i, M is one number.")
    try:
        k_arr = np.asarray(k, dtype=float).ravel()
    except (TypeError, ValueError):
        return CheckResult(False, f"k = {k!r} is not four numbers.", "k has one gain per z_i.")
    hint = ("write the closed chain z1'''' = -k z + M r as one differential equation in z1: "
            "its characteristic polynomial must be the one whose roots are the poles.")
    if k_arr.size != 4:
        return CheckResult(False, f"k has {k_arr.size} values, not 4.", hint)
    if not np.allclose(k_arr, expected, rtol=HAND_RTOL, atol=0.0):
        return CheckResult(False, f"k = {k_arr.tolist()} does not place the poles.", hint)
    Mv = _number(M)
    if Mv is None or not math.isclose(Mv, c[-1], rel_tol=HAND_RTOL):
        return CheckResult(False, f"k is right, M = {M!r} is not.",
                           "at steady state every derivative of z1 is zero: which M makes z1 = r then?")
    return CheckResult(True, f"k = {np.round(expected, 6).tolist()}, M = {c[-1]:.6g}")


#: pole sets at which :func:`check_gains_code` calls the learner's function: distinct real, the
#: paper's four at -3 (repeated: ``control.place`` refuses them), a complex pair
GAIN_CASES = ((-1.0, -2.0, -3.0, -4.0), (-3.0, -3.0, -3.0, -3.0), (-2 + 1j, -2 - 1j, -5.0, -6.0))


def check_gains_code(func: Any) -> CheckResult:
    """A code task: the learner's ``func(poles) -> (k, M)`` computes the outer-loop gains (eqs. 29-31).

    ``func`` is called at each pole set of :data:`GAIN_CASES` and its answer judged by
    :func:`check_gains` (the characteristic polynomial multiplied out factor by factor, rtol
    5e-3); the first set that fails, raises or returns no pair is named.

    Parameters
    ----------
    func : callable
        ``func(poles) -> (k, M)``: ``poles`` a sequence of 4 complex [1/s], ``k`` the four gains
        k1..k4 [1/s^4 .. 1/s], ``M`` the forward gain [1/s^4].

    Returns
    -------
    CheckResult
        Truthy when right for every pole set; prints as one line with a hint otherwise.

    See Also
    --------
    check_gains : the same gains by hand, for one pole set.
    gtsctl.design.outer_loop.design_outer_loop : the library's answer (the check does not call it).

    Examples
    --------
    >>> print(check_gains_code(lambda poles: ([1, 1, 1, 1], 1)).message)
    poles (-1, -2, -3, -4): k = [1.0, 1.0, 1.0, 1.0] does not place the poles.
    """
    hint = ("the closed chain z1'''' = -k z + M r has the characteristic polynomial "
            "s^4 + k4 s^3 + k3 s^2 + k2 s + k1; control.place refuses a pole repeated more often than "
            "the number of inputs (exercise 3), the polynomial does not.")
    if not callable(func):
        return _not_a_function(func, "outer_gains", hint)
    for poles in GAIN_CASES:
        case = "poles (" + ", ".join(f"{p.real:g}{p.imag:+g}j" if isinstance(p, complex) else f"{p:g}"
                                     for p in poles) + ")"
        try:
            got = func(list(poles))
        except Exception as exc:  # the learner's code: any error is an answer to explain
            return CheckResult(False, f"{case} raised {type(exc).__name__}: {exc}", hint)
        if got is None or (isinstance(got, tuple) and all(g is None for g in got)):
            return CheckResult(False, "the function returns None; complete it (the line marked 'your code') "
                                      "so that it returns k, M.", hint)
        try:
            k, M = got
        except (TypeError, ValueError):
            return CheckResult(False, f"{case}: the function returned {got!r}; return two things, k and M.", hint)
        res = check_gains(k, M, poles)
        if not res:
            return CheckResult(False, f"{case}: {res.message}", res.hint)
    return CheckResult(True, f"the gains place {len(GAIN_CASES)} pole sets, four repeated poles and a complex "
                             "pair included")


def check_place_repeated(answer: Any) -> CheckResult:
    """Does ``control.place`` accept four poles at -3 for the single-input chain (True/False)?

    Expected: computed here by calling ``control.place`` on the chain (A, b) of eq. 28 and
    seeing whether it raises (scipy's ``place_poles`` allows a pole repeated at most
    rank(B) = 1 times).

    Parameters
    ----------
    answer : bool
        The learner's guess.

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.design.outer_loop.design_outer_loop : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_place_repeated("maybe"))   # a yes/no question
    False
    """
    import control as ct

    A = np.diag(np.ones(3), 1)
    b = np.array([[0.0], [0.0], [0.0], [1.0]])
    try:
        ct.place(A, b, [-3.0] * 4)
        accepts = True
    except ValueError:
        accepts = False
    return _bool(answer, accepts, "ct.place accepts a pole repeated four times",
                 "with one input, how often may scipy's place_poles (which ct.place calls) use the same "
                 "pole? Its documentation says; or try it on the chain (A, b).")


def check_settling_ratio(answer: Any) -> CheckResult:
    """Settling time with poles at -6 over that with poles at -3 (the linear chain); rtol 5e-3.

    Expected: 1/2 from time scaling: the step response of (p/(s + p))^4 is a function of
    p t only, so every time of it scales as 1/p.

    Parameters
    ----------
    answer : float
        The learner's ratio [-].

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.simulation.metrics.settling_time : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_settling_ratio(2.0))
    False
    """
    return _close(answer, 0.5, HAND_RTOL, "t_s(-6) / t_s(-3)",
                  "what happens to the chain's step response when every pole is multiplied by the same "
                  "factor? Think of a change of the time scale.")


# ----------------------------------------------------------------------------------------
# lab 3: hybrid vs smooth, switching
# ----------------------------------------------------------------------------------------
def check_impact_speed(answer: Any, omega_l: float, omega_m: float, params: GearboxParams = TABLE1) -> CheckResult:
    """Motor speed [rad/s] just after the plastic impact of the hybrid4 model; rtol 5e-3.

    Expected: conservation of angular momentum on the motor side with a common speed after
    the impact, omega_m+ = (J_m omega_m + J_l omega_l / k_g) / (J_m + J_l / k_g^2) (E4).

    Parameters
    ----------
    answer : float
        The learner's omega_m after the impact [rad/s].
    omega_l, omega_m : float
        Speeds just before it [rad/s].
    params : GearboxParams
        Parameters of the lab (default Table 1).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.models.dynamics.hybrid4_impact : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_impact_speed(1.0, omega_l=0.0, omega_m=1.0))   # the load must take part
    False
    """
    p = params
    expected = (p.J_m * omega_m + p.J_l * omega_l / p.k_g) / (p.J_m + p.J_l / p.k_g**2)
    return _close(answer, expected, HAND_RTOL, "omega_m after the impact",
                  "what does a plastic impact conserve, and how are the two speeds related once the "
                  "teeth move together? Mind the gear ratio (erratum E4).",
                  " rad/s", atol=1e-12)


def check_exact_switch_count(answer: Any) -> CheckResult:
    """Which simulator's switch count does not depend on the output grid or step: 'events' or 'fixed'?

    Expected: 'events': the event engine locates every guard crossing by root finding
    (``docs/events.md``); a fixed step only sees a sign change between two steps.

    Parameters
    ----------
    answer : str
        'events' or 'fixed'.

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.simulation.events.simulate_events : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_exact_switch_count("neither"))
    False
    """
    return _word(answer, "events", ("events", "event", "event-driven"), "the exact switch count",
                 "which method finds the crossing instants themselves, and which only looks at samples?",
                 choices=("events", "ivp"))


#: states just before an impact at which :func:`check_impact_code` calls the learner's reset map,
#: with the parameter set: the motor hits a load at rest, both moving, the left flank (negative
#: speeds), and a gearbox with another ratio and other inertias
IMPACT_CASES = (((0.0, 0.0, 0.001, 1.0), TABLE1), ((2.0, 0.1, 10.001, 2.0), TABLE1),
                ((-1.0, -0.05, -5.002, -1.5), TABLE1), ((0.5, 0.2, 2.002, 3.0), OTHER_GEARBOX))


def check_impact_code(func: Any) -> CheckResult:
    """A code task: the learner's reset map ``func(x, params)`` of the plastic impact of hybrid4.

    ``func`` is called at each of :data:`IMPACT_CASES` and its answer compared, rtol 1e-6,
    with the impact worked out here: the angles are kept, and momentum on the motor side is
    conserved with a common motion after the impact, omega_m+ = k_g omega_l+ =
    (J_m omega_m + J_l omega_l / k_g) / (J_m + J_l / k_g^2) (erratum E4).  The first state
    and component that differ are named.

    Parameters
    ----------
    func : callable
        ``func(x, params) -> x+``: ``x`` the state (theta_l, omega_l, theta_m, omega_m) just
        before the impact [rad, rad/s], ``params`` a :class:`~gtsctl.params.GearboxParams`;
        returns the state just after it.

    Returns
    -------
    CheckResult
        Truthy when right at every state; one line naming what is wrong otherwise.

    See Also
    --------
    check_impact_speed : the same impact by hand, at one state.
    gtsctl.models.dynamics.hybrid4_impact : the library's reset map (the check does not call it).

    Examples
    --------
    A reset that gives the load the motor's speed, forgetting the gear ratio:

    >>> def reset(x, p):
    ...     w = (p.J_m * x[3] + p.J_l * x[1]) / (p.J_m + p.J_l)
    ...     return x[0], w, x[2], w
    >>> print(check_impact_code(reset).message)
    at x = (0, 0, 0.001, 1) (Table 1): after the impact omega_m must be k_g omega_l (the teeth move together).
    """
    hint = ("a plastic impact keeps the angles and the momentum of the pair (seen from the motor shaft, "
            "the load's inertia is J_l/k_g^2, its speed k_g omega_l), and the teeth then move together "
            "(erratum E4).")
    if not callable(func):
        return _not_a_function(func, "impact", hint)
    names = ("theta_l", "omega_l", "theta_m", "omega_m")
    for x, p in IMPACT_CASES:
        case = f"at x = {_state_text(x)} ({'Table 1' if p is TABLE1 else f'k_g = {p.k_g:g}, J_m = {p.J_m:g}, J_l = {p.J_l:g}'})"
        try:
            got = func(tuple(x), p)
        except Exception as exc:  # the learner's code: any error is an answer to explain
            return CheckResult(False, f"{case}: the function raised {type(exc).__name__}: {exc}", hint)
        if got is None:
            return CheckResult(False, "the function returns None; complete it (the line marked 'your code') so "
                                      "that it returns the state after the impact.", hint)
        try:
            got = np.asarray(got, dtype=float)
        except (TypeError, ValueError):
            return CheckResult(False, f"{case}: the function returned {got!r:.80}, not 4 numbers.", hint)
        if got.shape != (4,):
            return CheckResult(False, f"{case}: the function returned shape {got.shape}; return the 4 states "
                                      "(theta_l, omega_l, theta_m, omega_m).", hint)
        for i in (0, 2):
            if not math.isclose(got[i], x[i], rel_tol=1e-9, abs_tol=1e-12):
                return CheckResult(False, f"{case}: {names[i]} changed at the impact; the angles do not jump.", hint)
        if not math.isclose(got[3], p.k_g * got[1], rel_tol=1e-6, abs_tol=1e-12):
            return CheckResult(False, f"{case}: after the impact omega_m must be k_g omega_l (the teeth move "
                                      "together).", hint)
        w_m = (p.J_m * x[3] + p.J_l * x[1] / p.k_g) / (p.J_m + p.J_l / p.k_g ** 2)
        if not math.isclose(got[3], w_m, rel_tol=1e-6, abs_tol=1e-12):
            return CheckResult(False, f"{case}: omega_m = {got[3]:.6g} rad/s after the impact is off.", hint)
    return CheckResult(True, f"your reset map keeps the angles and the momentum at {len(IMPACT_CASES)} impacts, "
                             "another gear ratio included")


# ----------------------------------------------------------------------------------------
# lab 4: linearization
# ----------------------------------------------------------------------------------------
def check_gap_eigenvalues(answer: Any, params: GearboxParams = TABLE1) -> CheckResult:
    """Eigenvalues [1/s] of the physical plant (viscous friction) linearized inside the gap; rtol 5e-3, atol 1e-6.

    Expected, by hand: no mesh torque, so two free bodies: J_l w_l' = -c_l w_l and
    J_m w_m' = tau - c_m w_m, eigenvalues {0, -c_l/J_l, 0, -c_m/J_m}.

    Parameters
    ----------
    answer : sequence of 4 complex
        The learner's eigenvalues [1/s].
    params : GearboxParams
        Parameters of the lab (default Table 1).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.linearization.gap_contact.gap_vs_contact : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_gap_eigenvalues([0, 0, 0, 0]))
    False
    """
    p = params
    expected = np.sort(np.array([0.0, -p.c_l / p.J_l, 0.0, -p.c_m / p.J_m]))
    if answer is None:
        return CheckResult(False, "no answer yet.", "use the eigenvalues of the gap linearization, or derive them.")
    try:
        ev = np.asarray(answer, dtype=complex).ravel()
    except (TypeError, ValueError):
        return CheckResult(False, f"{answer!r} is not four numbers.", "use the linearization's eigenvalues.")
    hint = "inside the gap the teeth do not touch: motor and load are two separate bodies with viscous friction."
    if ev.size != 4 or np.max(np.abs(ev.imag)) > 1e-6:
        return CheckResult(False, f"expected four real eigenvalues, got {ev.tolist()}.", hint)
    if np.allclose(np.sort(ev.real), expected, atol=1e-6, rtol=HAND_RTOL):
        return CheckResult(True, f"eigenvalues {expected.tolist()} 1/s: 0, -c_l/J_l, 0, -c_m/J_m")
    return CheckResult(False, f"{np.sort(ev.real).tolist()} are not the gap's eigenvalues.", hint)


def check_contact_frequency(answer: Any, params: GearboxParams = TABLE1) -> CheckResult:
    """Undamped natural frequency [rad/s] of the two-mass spring in contact (right flank); rtol 5e-3.

    Expected, by hand: q'' = theta_m'' - k_g theta_l'' = -k_r q (1/J_m + k_g^2/J_l) without
    damping, so omega_n = sqrt(k_r (1/J_m + k_g^2/J_l)).

    Parameters
    ----------
    answer : float
        The learner's omega_n [rad/s].
    params : GearboxParams
        Parameters of the lab (default Table 1).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.linearization.gap_contact.gap_vs_contact : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_contact_frequency(1.0))
    False
    """
    p = params
    expected = math.sqrt(p.k_r * (1.0 / p.J_m + p.k_g**2 / p.J_l))
    return _close(answer, expected, HAND_RTOL, "omega_n in contact",
                  "differentiate q = theta_m - k_g theta_l twice and keep only the spring k_r q.",
                  " rad/s")


#: operating points (x0, tau0) and parameter sets at which :func:`check_jacobian_code` calls
#: the learner's function on the physical plant with viscous friction: in the gap (q = 0), on
#: the right flank (q = 0.05 rad), on the left flank (q = -0.05 rad), and another gearbox
JACOBIAN_CASES = (((0.0, 0.1, 0.0, 0.2), 0.1, TABLE1), ((0.1, 0.2, 0.55, 1.0), 0.3, TABLE1),
                  ((0.1, -0.3, 0.45, -0.5), -0.2, TABLE1), ((0.1, 0.2, 0.45, 1.0), 0.3, OTHER_GEARBOX))


def _jacobian_by_hand(x, p) -> tuple[np.ndarray, np.ndarray]:
    """A, B of eq. 1 (viscous motor friction) away from the dead zone's corners, by hand.

    With k the slope of Dead at q (k_r, k_l or 0 in the gap) and dT/dtheta_l = -k_g k,
    dT/dtheta_m = k: the rows of x' = (w_l, (k_g T - c_l w_l)/J_l, w_m, (tau - T - c_m w_m)/J_m).
    """
    q = x[2] - p.k_g * x[0]
    k = p.k_r if q > p.alpha_r else (p.k_l if q < -p.alpha_l else 0.0)
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-p.k_g ** 2 * k / p.J_l, -p.c_l / p.J_l, p.k_g * k / p.J_l, 0.0],
                  [0.0, 0.0, 0.0, 1.0],
                  [p.k_g * k / p.J_m, 0.0, -k / p.J_m, -p.c_m / p.J_m]])
    B = np.array([0.0, 0.0, 0.0, 1.0 / p.J_m])
    return A, B


def check_jacobian_code(func: Any) -> CheckResult:
    """A code task: the learner's ``func(sys, x0, tau0) -> (A, B)`` linearizes a ``ct.nlsys`` by differences.

    ``func`` gets the physical plant (viscous friction, :func:`gtsctl.physical_plant`) at each
    of :data:`JACOBIAN_CASES` (points away from the dead zone's corners, where the plant is
    differentiable) and its A (4 x 4) and B (4 values) are compared with the Jacobians of eq. 1
    worked out here, each entry within 1e-4 of the largest entry of its matrix (a central or
    forward difference with a step of 1e-8 to 1e-3 is well inside); the first entry that
    differs is named.

    Parameters
    ----------
    func : callable
        ``func(sys, x0, tau0) -> (A, B)``: ``sys`` a python-control system with 4 states and
        the input tau, ``x0`` the state [rad, rad/s], ``tau0`` the torque [N m].

    Returns
    -------
    CheckResult
        Truthy when right at every point; one line naming what is wrong otherwise.

    See Also
    --------
    gtsctl.linearization.linearize.linearize : the library's linearization (the check does not call it).

    Examples
    --------
    A function that returns B in place of A:

    >>> print(check_jacobian_code(lambda sys, x0, tau0: (np.zeros((4, 1)), np.zeros((4, 1)))).message)
    at x0 = (0, 0.1, 0, 0.2), tau0 = 0.1 N m (Table 1): A has shape (4, 1), not (4, 4).
    """
    from gtsctl.systems.plants import physical_plant

    hint = ("column j of A is the change of sys.dynamics(0, x, [tau]) when x_j alone moves by a small step h, "
            "divided by h (a central difference: f(x + h e_j) - f(x - h e_j) over 2 h); B is the same for tau.")
    if not callable(func):
        return _not_a_function(func, "jacobian", hint)
    names = ("theta_l", "omega_l", "theta_m", "omega_m")
    plants = {}
    for x, tau, p in JACOBIAN_CASES:
        which = "Table 1" if p is TABLE1 else "another gearbox, k_g = 4"
        case = f"at x0 = {_state_text(x)}, tau0 = {tau:g} N m ({which})"
        sys = plants.setdefault(id(p), physical_plant(p, friction="viscous"))
        try:
            got = func(sys, np.array(x, dtype=float), float(tau))
        except Exception as exc:  # the learner's code: any error is an answer to explain
            return CheckResult(False, f"{case}: the function raised {type(exc).__name__}: {exc}", hint)
        if got is None or (isinstance(got, tuple) and all(g is None for g in got)):
            return CheckResult(False, "the function returns None; complete it (the line marked 'your code') so "
                                      "that it returns A, B.", hint)
        try:
            A, B = got
            A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
        except (TypeError, ValueError):
            return CheckResult(False, f"{case}: the function returned {got!r:.80}; return two arrays, A and B.",
                               hint)
        if A.shape != (4, 4):
            return CheckResult(False, f"{case}: A has shape {A.shape}, not (4, 4).", hint)
        if B.size != 4 or B.shape not in ((4,), (4, 1)):
            return CheckResult(False, f"{case}: B has shape {B.shape}, not (4, 1).", hint)
        A_ref, B_ref = _jacobian_by_hand(x, p)
        for what, M, ref in (("A", A, A_ref), ("B", B.ravel(), B_ref)):
            bad = np.argwhere(np.abs(M - ref) > 1e-4 * np.max(np.abs(ref)))
            if bad.size:
                idx = tuple(int(v) for v in bad[0])
                row = f"row {names[idx[0]]}'"
                col = f", column {names[idx[1]]}" if what == "A" else ", the input tau"
                where = f"[{idx[0]}, {idx[1]}]" if what == "A" else f"[{idx[0]}]"
                return CheckResult(False, f"{case}: {what}{where} ({row}{col}) = {M[idx]:.6g} is off.", hint)
    return CheckResult(True, f"your A and B are the Jacobians at {len(JACOBIAN_CASES)} operating points (gap, "
                             "both flanks, another gearbox)")


# ----------------------------------------------------------------------------------------
# lab 5: describing functions
# ----------------------------------------------------------------------------------------
def check_dead_zone_df(answer: Any, A: float, delta: float, k: float) -> CheckResult:
    """Describing function N(A) of the symmetric dead zone (half-width delta, slope k); rtol 5e-3.

    Expected: the textbook closed form (Gelb and Vander Velde), for A > delta
    N(A) = k [1 - (2/pi)(asin(delta/A) + (delta/A) sqrt(1 - (delta/A)^2))], 0 for A <= delta.

    Parameters
    ----------
    answer : float
        The learner's N(A) [-].
    A : float
        Amplitude [input unit].
    delta : float
        Half-width of the dead zone [input unit].
    k : float
        Slope beyond it [output/input unit].

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.limit_cycles.describing.DeadZoneDF : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_dead_zone_df(1.0, A=0.2, delta=0.1, k=1.0))
    False
    """
    return _close(answer, _dead_zone_df(A, delta, k), HAND_RTOL, f"N(A = {A:g}) of the dead zone",
                  "the first Fourier coefficient of Dead(A sin wt) over one period, divided by A; "
                  "the output is zero while |A sin wt| < delta.", atol=1e-12)


def _dead_zone_df(A: float, delta: float, k: float) -> float:
    """The closed form of :func:`check_dead_zone_df` (Gelb and Vander Velde)."""
    if A <= delta:
        return 0.0
    d = delta / A
    return k * (1.0 - 2.0 / math.pi * (math.asin(d) + d * math.sqrt(1.0 - d * d)))


#: (A, delta, k) at which :func:`check_df_quadrature` calls the learner's function: inside the
#: gap (N = 0), near its edge, the lab's case, far beyond it, another slope
DF_CASES = ((0.02, 0.025, 0.3), (0.03, 0.025, 0.3), (0.1, 0.025, 0.3), (1.0, 0.025, 0.3), (0.1, 0.05, 2.0))


def check_df_quadrature(func: Any) -> CheckResult:
    """A code task: the learner's function ``func(A, delta, k)`` computes N(A) of the symmetric dead zone by quadrature.

    ``func`` is called at each of :data:`DF_CASES` and compared with the closed form of
    :func:`check_dead_zone_df` (Gelb and Vander Velde), rtol 5e-3 (a quadrature on a few
    hundred points of one period is well inside); the first case that differs, raises or
    returns no number is named.

    Parameters
    ----------
    func : callable
        ``func(A, delta, k) -> float``: N(A) [N m/rad] for the amplitude ``A`` [rad], the
        half-width ``delta`` [rad] and the slope ``k`` [N m/rad].

    Returns
    -------
    CheckResult
        Truthy when right for every case; prints as one line with a hint otherwise.

    See Also
    --------
    check_dead_zone_df : the same N(A) by hand, at one amplitude.
    gtsctl.limit_cycles.describing.numeric_describing_function : the library's quadrature (not called).

    Examples
    --------
    A function that returns the slope k (the dead zone forgotten) is wrong inside the gap:

    >>> print(check_df_quadrature(lambda A, delta, k: k).message)
    N(A = 0.02) with delta = 0.025, k = 0.3: 0.3 is off by more than 0.5 %.
    """
    what = "describing function by quadrature"
    hint = ("N(A) = 1/(pi A) times the integral over one period of Dead(A sin psi) sin psi dpsi: evaluate the "
            "dead zone on a grid of psi in [0, 2 pi) and sum (the mean over the grid times 2 pi).")
    if not callable(func):
        return CheckResult(False, f"{what}: {func!r} is not a function; pass the function itself, "
                                  "describing_function (no parentheses).", hint)
    for A, delta, k in DF_CASES:
        case = f"N(A = {A:g}) with delta = {delta:g}, k = {k:g}"
        try:
            got = func(A, delta, k)
        except Exception as exc:  # the learner's code: any error is an answer to explain
            return CheckResult(False, f"{what}: {case} raised {type(exc).__name__}: {exc}", hint)
        if got is None:
            return CheckResult(False, f"{what}: the function returns None; complete it (the line "
                                      "marked 'your code') so that it returns N.", hint)
        if np.ndim(got) != 0:
            return CheckResult(False, f"{what}: {case} returned an array of shape {np.shape(got)}; "
                                      "return one number.", hint)
        result = _close(np.real(got) if np.iscomplexobj(got) else got, _dead_zone_df(A, delta, k), HAND_RTOL,
                        case, hint, atol=1e-9)
        if not result:
            return result
    return CheckResult(True, f"{what}: N(A) agrees with the closed form at {len(DF_CASES)} amplitudes, "
                             "inside the gap and beyond")


def check_cycle_exists(answer: Any, simulated_amplitude: float | None = None, *, loop: Any = None,
                       t_final: float = 200.0) -> CheckResult:
    """Does the loop oscillate for ever (True/False)?

    Expected: whether the simulation's cycle detector finds a cycle: ``simulated_amplitude``
    is its amplitude [rad] or None, or, given ``loop``, the check simulates it for
    ``t_final`` [s] itself (so that a lab can ask before it shows the simulation).  The
    simulation, not the prediction, is the referee.

    Parameters
    ----------
    answer : bool
        The learner's verdict.
    simulated_amplitude : float or None
        Amplitude of the cycle the lab's simulation detected [rad], or None.
    loop : gtsctl.PIDLoop, optional
        The loop to simulate instead (``simulated_amplitude`` is then ignored).
    t_final : float
        Simulated time [s] with ``loop``.

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.limit_cycles.detection.simulate_pid_loop : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_cycle_exists(False, simulated_amplitude=0.143))   # a cycle was detected
    False
    """
    if loop is not None:
        from gtsctl.limit_cycles.detection import simulate_pid_loop

        cycle = simulate_pid_loop(loop, t_final=t_final).cycle
        simulated_amplitude = None if cycle is None else cycle.amplitude
    return _bool(answer, simulated_amplitude is not None, "the simulated loop has a limit cycle",
                 "look at q(t) at the end of the simulation: does it settle or keep oscillating?")


def check_df_fails(answer: Any) -> CheckResult:
    """For which motor friction does the describing-function prediction miss the cycle: 'viscous' or 'stribeck'?

    Expected: 'stribeck': stick-slip is a relaxation oscillation with long stuck phases,
    far from the sinusoid the describing function assumes (README: -98 % in amplitude).

    Parameters
    ----------
    answer : str
        'viscous' or 'stribeck'.

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.limit_cycles.pid_prediction.predict_pid_loop : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_df_fails("coulomb"))
    False
    """
    return _word(answer, "stribeck", ("stribeck",), "the DF fails for",
                 "which friction makes the motor stick for a while in each period?",
                 choices=("viscous", "stribeck"))


# ----------------------------------------------------------------------------------------
# lab 6: robustness
# ----------------------------------------------------------------------------------------
def check_compensation_jump(answer: Any, params: GearboxParams = TABLE1) -> CheckResult:
    """Jump [N m] of the FL torque as omega_m crosses 0 (from 0- to 0+), at the same state; rtol 5e-3.

    Expected: the friction compensation a_i sign(omega_m) of the law (eqs. 25-27) is the only
    term that jumps; at |omega_m| < v_sw the line is d1, so the jump is 2 a1.

    Parameters
    ----------
    answer : float
        The learner's jump [N m].
    params : GearboxParams
        Parameters of the lab (default Table 1).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.models.fl_law.fl_torque : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_compensation_jump(0.0))
    False
    """
    return _close(answer, 2.0 * params.a1, HAND_RTOL, "jump of tau at omega_m = 0",
                  "which term of the FL law is discontinuous in omega_m, and how much does sign() jump?",
                  " N m")


def check_zero_error_plant(answer: Any) -> CheckResult:
    """Under the paper's FL law, which plant ends with (numerically) no steady-state error?

    Expected: 'smooth', the model the law was designed on: there the closed loop is exactly
    the linear chain (28)-(29) with unit dc gain (eq. 30).

    Parameters
    ----------
    answer : str
        'smooth', 'hybrid4' or 'physical'.

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.simulation.simulator.simulate : the library's answer (the check does not call it).

    Examples
    --------
    >>> bool(check_zero_error_plant("rigid"))
    False
    """
    return _word(answer, "smooth", ("smooth",), "no steady-state error on",
                 "the law cancels the nonlinearities of one model exactly; on which one is the loop linear?",
                 choices=("smooth", "hybrid4", "physical"))


#: the errors of J_l [%] at which :func:`check_sweep_code` calls the learner's sweep
SWEEP_ERRORS = (-20.0, 0.0, 5.0, 20.0)


def check_sweep_code(func: Any) -> CheckResult:
    """A code task: the learner's robustness sweep ``func(errors)`` over the load inertia, with ``run_batch``.

    ``func`` is called with :data:`SWEEP_ERRORS` and must return r - theta_l(10 s) [rad] per
    error, for the paper's loop: the physical plant with Stribeck friction and J_l = (1 +
    error/100) J_l of Table 1, under the FL law designed on Table 1 (poles -3, the paper's x0
    and r = 2 rad).  The check simulates each case itself, one
    :meth:`gtsctl.FastClosedLoop.simulate` per plant (not ``run_batch``), and compares within
    1e-6 rad; the first error whose value differs is named.

    Parameters
    ----------
    func : callable
        ``func(errors) -> array``: ``errors`` a sequence of relative errors of J_l [%]; one
        final tracking error [rad] per entry.

    Returns
    -------
    CheckResult
        Truthy when right for every error; one line naming what is wrong otherwise.

    See Also
    --------
    gtsctl.simulation.batch.run_batch : what the learner calls (the check does not).

    Examples
    --------
    >>> print(check_sweep_code(lambda errors: [0.0, 0.0]).message)
    the sweep returned 2 values for 4 errors of J_l; return one per error.
    """
    from gtsctl.simulation.fastpath import FastClosedLoop

    hint = ("one plant per error, TABLE1.replace(J_l=...); one run_batch(loop, params=plants) call with the loop "
            "whose law stays designed on Table 1; then r - theta_l at the last time of each run.")
    if not callable(func):
        return _not_a_function(func, "sweep_J_l", hint)
    try:
        got = func(list(SWEEP_ERRORS))
    except Exception as exc:  # the learner's code: any error is an answer to explain
        return CheckResult(False, f"the sweep raised {type(exc).__name__}: {exc}", hint)
    if got is None:
        return CheckResult(False, "the sweep returns None; complete it (the line marked 'your code') so that it "
                                  "returns one error per J_l.", hint)
    try:
        got = np.asarray(got, dtype=float).ravel()
    except (TypeError, ValueError):
        return CheckResult(False, f"the sweep returned {got!r:.80}, not numbers.", hint)
    if got.size != len(SWEEP_ERRORS):
        return CheckResult(False, f"the sweep returned {got.size} values for {len(SWEEP_ERRORS)} errors of J_l; "
                                  "return one per error.", hint)
    for e, value in zip(SWEEP_ERRORS, got):
        plant = TABLE1.replace(J_l=TABLE1.J_l * (1.0 + e / 100.0))
        res = FastClosedLoop("physical", params=plant, friction="stribeck", design_params=TABLE1).simulate()
        expected = float(res.r - res.theta_l[-1])
        if not abs(value - expected) <= 1e-6:
            sign = (" (the sign: r - theta_l is asked; BatchResult.final_error is theta_l - r)"
                    if abs(value + expected) <= 1e-6 else "")
            return CheckResult(False, f"at J_l error {e:+g} %: r - theta_l(10 s) = {value:.6g} rad is off{sign}.",
                               hint)
    return CheckResult(True, f"your sweep gives the final error at {len(SWEEP_ERRORS)} load inertias")


# ----------------------------------------------------------------------------------------
# lab 7: identification, then design on the fitted plant
# ----------------------------------------------------------------------------------------
def check_planned_motion(answer: Any, tau_max: float, t_final: float = 2.0, kind: str = "chirp",
                         params: GearboxParams = TABLE1) -> CheckResult:
    """Does the planned excitation move the motor of a rig with ``params`` from rest (True/False)?

    Expected: the check simulates the plan open loop (the physical plant with Stribeck
    friction, from rest, no noise) and looks at theta_m: the motor moves when it leaves
    0 by more than one count of a 16-bit encoder.  (By hand: in the gap only tau and
    friction act on the motor, and stiction holds it while |tau| <= F_s, eq. 3 with erratum E1.)

    Parameters
    ----------
    answer : bool
        The learner's verdict.
    tau_max : float
        Amplitude of the planned excitation [N m].
    t_final : float
        Its length [s].
    kind : {'chirp', 'prbs', 'steps'}
        Its kind (:func:`gtsctl.identify.design.excitation`).
    params : GearboxParams
        The nominal rig (default Table 1).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.identify.design.expected_intervals : the intervals a plan promises.

    Examples
    --------
    >>> bool(check_planned_motion("no", tau_max=1.0))
    False
    """
    from gtsctl.identify.design import excitation
    from gtsctl.identify.fit import simulate_record
    from gtsctl.identify.record import record_from_arrays

    t, tau = excitation(kind, t_final=t_final, tau_max=tau_max)
    res = simulate_record(record_from_arrays(t, tau, theta_m=np.zeros(t.size)), [params], plant="physical",
                          friction="stribeck", x0=np.zeros(4))
    moves = bool(np.max(np.abs(res.x[0, 2])) > 2 * np.pi / 2 ** 16)
    return _bool(answer, moves, f"a {kind} of {tau_max:g} N m moves the motor from rest",
                 "at rest in the gap only tau and friction act on the motor: up to which torque does "
                 "stiction hold it (lab 1)?")


def _relative_halfwidths(fit) -> np.ndarray:
    return (np.asarray(fit.ci_high) - np.asarray(fit.ci_low)) / 2.0 / np.abs(np.asarray(fit.estimate))


def check_widest_interval(answer: Any, fit: Any) -> CheckResult:
    """Which free parameter of ``fit`` has the widest 95 % interval relative to its estimate?

    Expected: the largest (ci_high - ci_low) / 2 / |estimate| of the fit's table, computed here
    from ``fit.ci_low``, ``fit.ci_high`` and ``fit.estimate``.

    Parameters
    ----------
    answer : str
        A parameter name, one of ``fit.free``.
    fit : gtsctl.identify.result.FitResult
        The lab's fit.

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.identify.result.FitResult.table : the table the learner reads.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> fit = SimpleNamespace(free=("J_l", "alpha_r"), estimate=np.array([0.5, 1e-3]),
    ...                       ci_low=np.array([0.49, 0.9e-3]), ci_high=np.array([0.51, 1.1e-3]))
    >>> bool(check_widest_interval("alpha_r", fit)), bool(check_widest_interval("J_l", fit))
    (True, False)
    """
    rel = _relative_halfwidths(fit)
    widest = fit.free[int(np.argmax(rel))]
    return _word(answer, widest, (widest,), "the widest relative interval",
                 "divide each interval's half-width by its estimate: a parameter in mrad has a small interval in "
                 "rad and may still be the least certain one.", choices=tuple(fit.free))


def check_table1_in_interval(answer: Any, fit: Any, name: str = "alpha_l") -> CheckResult:
    """Is Table 1's value of ``name`` inside the fit's 95 % interval (True/False)?

    Expected: ``fit.ci_low <= TABLE1.<name> <= fit.ci_high`` for that parameter, read here.

    Parameters
    ----------
    answer : bool
        The learner's verdict.
    fit : gtsctl.identify.result.FitResult
        The lab's fit.
    name : str
        A free parameter of the fit.

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.identify.result.FitResult.table

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> fit = SimpleNamespace(free=("alpha_l",), ci_low=np.array([0.0025]), ci_high=np.array([0.0026]))
    >>> bool(check_table1_in_interval(False, fit)), bool(check_table1_in_interval(True, fit))
    (True, False)
    """
    i = list(fit.free).index(name)
    inside = bool(fit.ci_low[i] <= getattr(TABLE1, name) <= fit.ci_high[i])
    return _bool(answer, inside, f"Table 1's {name} = {getattr(TABLE1, name):g} lies in the fit's 95 % interval",
                 f"compare Table 1's {name} with the two ends of the fit's interval (mind the units: the table "
                 "is in rad).")


#: the speed at which the line d2 touches the Stribeck curve, in units of v_s: Table 1's lines
#: are the tangents at 0+ and at 10 v_s (erratum E2)
D2_AT = 10.0


def _lines_by_hand(p) -> dict:
    """The tangents of eq. 3's curve F(v) = F_c + (F_s - F_c) e^{-v/v_s} + F_v v at 0+ and at 10 v_s.

    d1: a1 = F(0+) = F_s, b1 = F'(0+) = F_v - (F_s - F_c)/v_s.  d2 at v = 10 v_s:
    b2 = F_v - (F_s - F_c) e^{-10}/v_s, a2 = F(v) - b2 v = F_c + 11 (F_s - F_c) e^{-10}.
    """
    e = math.exp(-D2_AT)
    return {"a1": p.F_s, "b1": p.F_v - (p.F_s - p.F_c) / p.v_s, "a2": p.F_c + (1.0 + D2_AT) * (p.F_s - p.F_c) * e,
            "b2": p.F_v - (p.F_s - p.F_c) * e / p.v_s}


def check_design_code(func: Any, fit: Any) -> CheckResult:
    """A code task: the learner's ``func(fit) -> GearboxParams`` gives the parameters to design the FL law on.

    Expected: the fitted parameters (``fit.params``: every field as fitted or fixed) with the
    two friction lines of the law (eqs. 4-7) re-drawn from the fitted Stribeck curve, the
    tangents at 0+ and at 10 v_s as Table 1's are (erratum E2), worked out here; lines within
    rtol 1e-3, every other field within rtol 1e-9.  The first field that differs is named.

    Parameters
    ----------
    func : callable
        ``func(fit) -> GearboxParams``.
    fit : gtsctl.identify.result.FitResult
        The lab's fit.

    Returns
    -------
    CheckResult
        Truthy when right; one line naming what is wrong otherwise.

    See Also
    --------
    gtsctl.params.two_line_from_stribeck : the library's tangents (the check does not call it).

    Examples
    --------
    The fitted parameters as they are keep Table 1's lines, which the fitted curve moved:

    >>> from types import SimpleNamespace
    >>> fit = SimpleNamespace(params=TABLE1.replace(F_s=1.6))
    >>> print(check_design_code(lambda fit: fit.params, fit).message)
    a1 = 1.5 N m is not the fitted curve's line (eqs. 4-7).
    """
    from gtsctl.params import FIELDS

    hint = ("the law compensates the friction with the two lines a_i sign(omega_m) + b_i omega_m; the fit moved "
            "the Stribeck curve (F_c, F_s), so re-draw the tangents: d1 at 0+, d2 at 10 v_s "
            "(gtsctl.params.two_line_from_stribeck), and keep every fitted field.")
    if not callable(func):
        return _not_a_function(func, "design_from_fit", hint)
    try:
        got = func(fit)
    except Exception as exc:  # the learner's code: any error is an answer to explain
        return CheckResult(False, f"the function raised {type(exc).__name__}: {exc}", hint)
    if got is None:
        return CheckResult(False, "the function returns None; complete it (the line marked 'your code') so that "
                                  "it returns a GearboxParams.", hint)
    if not isinstance(got, GearboxParams):
        return CheckResult(False, f"the function returned a {type(got).__name__}; return a GearboxParams "
                                  "(fit.params.replace(...)).", hint)
    lines = _lines_by_hand(fit.params)
    units = {"a1": " N m", "a2": " N m", "b1": " N m s/rad", "b2": " N m s/rad"}
    for name in ("a1", "b1", "a2", "b2"):
        if not math.isclose(getattr(got, name), lines[name], rel_tol=1e-3):
            return CheckResult(False, f"{name} = {getattr(got, name):.6g}{units[name]} is not the fitted curve's "
                                      "line (eqs. 4-7).", hint)
    for name in FIELDS:
        if name not in lines and not math.isclose(getattr(got, name), getattr(fit.params, name), rel_tol=1e-9):
            return CheckResult(False, f"{name} = {getattr(got, name):.6g} is not the fitted value.", hint)
    return CheckResult(True, "the law's model: the fitted gearbox, with the two lines of the fitted Stribeck curve")


def check_better_design(answer: Any, rig: Any, fit: Any, sign_at_rest: str = "torque") -> CheckResult:
    """On the rig, which design of the FL law ends closer to r: 'fitted' or 'table1'?

    Expected: the check runs both on the rig (the physical plant with Stribeck friction, the
    paper's x0, r = 2 rad, 10 s, poles -3, ``sign_at_rest``): the law designed on Table 1,
    and the law designed on the fitted gearbox with the friction lines of the fitted curve
    (worked out as in :func:`check_design_code`), and compares |r - theta_l(10 s)|.

    Parameters
    ----------
    answer : str
        'fitted' or 'table1'.
    rig : gtsctl.labs.rig.Rig
        The lab's rig.
    fit : gtsctl.identify.result.FitResult
        The lab's fit.
    sign_at_rest : {'zero', 'torque'}
        The law's sign(omega_m) at rest (lab 6).

    Returns
    -------
    CheckResult
        Truthy when right; prints as one line with the expected value or a hint.

    See Also
    --------
    gtsctl.labs.rig.Rig.run_batch : how the lab runs a loop on the rig.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from gtsctl.labs.rig import Rig
    >>> bool(check_better_design("both", Rig(seed=3), SimpleNamespace(params=TABLE1)))
    False
    """
    from gtsctl.labs.rig import truth_of
    from gtsctl.simulation.fastpath import FastClosedLoop

    hint = ("the fit found the rig's gap and friction levels; the law designed on Table 1 compensates Table 1's "
            "friction lines. Which model is closer to the rig?")
    if not isinstance(answer, str) or _normal(answer) not in ("fitted", "table1", "table 1"):
        return _word(answer, "fitted", (), "the closer design", hint, choices=("fitted", "table1"))
    truth = truth_of(rig)
    err = {}
    for name, design in (("table1", TABLE1), ("fitted", fit.params.replace(**_lines_by_hand(fit.params)))):
        res = FastClosedLoop("physical", params=truth, friction="stribeck", design_params=design,
                             sign_at_rest=sign_at_rest).simulate()
        err[name] = abs(float(res.r - res.theta_l[-1]))
    closer = min(err, key=err.get)
    return _word(answer, closer, ("table 1",) if closer == "table1" else (), "the design that ends closer to r",
                 hint, choices=("fitted", "table1"))
