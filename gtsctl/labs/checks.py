"""Self-checking exercises of the labs: each function says right or wrong, with a hint.

Longer than 500 lines: nineteen exercises, each a short function with its hand derivation
and its numpydoc sections (the code is under 300 lines).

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

from gtsctl.params import TABLE1, GearboxParams

__all__ = [
    "CheckResult",
    "check_dead_zone",
    "check_smooth_kink_error",
    "check_switching_speed",
    "check_breakaway_torque",
    "check_relative_degree",
    "check_gains",
    "check_gains_code",
    "check_place_repeated",
    "check_settling_ratio",
    "check_impact_speed",
    "check_exact_switch_count",
    "check_gap_eigenvalues",
    "check_contact_frequency",
    "check_dead_zone_df",
    "check_df_quadrature",
    "check_cycle_exists",
    "check_df_fails",
    "check_compensation_jump",
    "check_zero_error_plant",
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
        return CheckResult(False, f"{func!r} is not a function; pass the function itself, outer_gains "
                                  "(no parentheses).", hint)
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
