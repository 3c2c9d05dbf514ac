"""Symbolic feedback linearization: a generic SISO builder from f(x), g(x), h(x) (eqs. 19-23).

Longer than 500 lines: the numpydoc sections and examples of its public names (the code
is under 400 lines).

For x' = f(x) + g(x) u, y = h(x) (eq. 19), :func:`build_fl` computes with sympy the Lie
derivatives L_f^k h and L_g L_f^k h, the relative degree r (the first k with
L_g L_f^{k-1} h not identically zero; every earlier one is *proved* zero by simplifying it
to 0), the map z = T(x) = (h, L_f h, ..., L_f^{r-1} h) (eq. 21) and the law
u = alpha(x) + beta(x) v with

    alpha = -L_f^r h / (L_g L_f^{r-1} h),     beta = 1 / (L_g L_f^{r-1} h)

(eq. 23 as corrected), so that y^(r) = v.  :meth:`SymbolicFL.numeric` turns them into fast
numpy functions (``sympy.lambdify`` with common-subexpression elimination).

:func:`smooth_model_symbolic` writes the smooth GTS model (eqs. 12, 15-18, corrected)
symbolically, as an *independent* derivation of the law that :mod:`gtsctl.models.fl_law` codes by
hand; ``tests/test_fl_symbolic.py`` checks that both agree and that r = 4.  The smooth
dead zone is written with two sympy functions, ``Softplus(u) = ln(1 + e^u)`` and
``Logistic(u) = 1/(1 + e^-u)``, whose derivatives are declared (Softplus' = Logistic,
Logistic' = Logistic (1 - Logistic)); ``.rewrite(sympy.exp)`` turns them into eq. 12's
exponentials, and the numeric functions use the overflow-free
:func:`gtsctl.models.backlash.softplus` / :func:`gtsctl.models.backlash.logistic`, so the lambdified law
works at any rho.

sympy is an optional dependency (the ``symbolic`` extra): it is imported on first use,
and a missing sympy raises :class:`MissingDependencyError` with the install command.
"""

from __future__ import annotations

import dataclasses
import types
from typing import Any, Callable, Sequence

import numpy as np

from gtsctl.models.backlash import logistic, softplus
from gtsctl.models.dynamics import rigid_pair_inertia
from gtsctl.errors import GtsctlInputError, MissingDependencyError
from gtsctl.params import GearboxParams

__all__ = [
    "MissingDependencyError",
    "SymbolicFL",
    "NumericFL",
    "SymbolicModel",
    "lie_derivative",
    "build_fl",
    "smooth_model_symbolic",
    "smooth_functions",
]


def _sympy():
    """The sympy module, or a one-line MissingDependencyError."""
    try:
        import sympy
    except ImportError:
        raise MissingDependencyError(
            "gtsctl.design.fl_symbolic needs sympy, which is not installed: pip install 'gtsctl[symbolic]'"
        ) from None
    return sympy


_FUNCTIONS: dict[str, Any] = {}


def smooth_functions():
    """(Softplus, Logistic): sympy functions with declared derivatives (created once).

    ``Softplus(u) = ln(1 + e^u)``, ``Logistic(u) = 1/(1 + e^-u)``; both are positive for
    real u (so sympy can prove ``Ts' > 0``).  Numerically they are evaluated by
    :func:`gtsctl.models.backlash.softplus` and :func:`gtsctl.models.backlash.logistic`.

    Returns
    -------
    Softplus, Logistic : sympy.Function
        ``d Softplus/du = Logistic(u)``.

    See Also
    --------
    smooth_model_symbolic : uses them for Ts of eq. 12.

    Examples
    --------
    >>> import sympy as sp
    >>> Softplus, Logistic = smooth_functions()
    >>> u = sp.Symbol("u", real=True)
    >>> sp.diff(Softplus(u), u)
    Logistic(u)
    """
    if _FUNCTIONS:
        return _FUNCTIONS["Softplus"], _FUNCTIONS["Logistic"]
    sp = _sympy()

    class Logistic(sp.Function):
        """Logistic(u) = 1/(1 + e^-u), the derivative of Softplus."""

        nargs = 1

        def fdiff(self, argindex=1):
            u = self.args[0]
            return Logistic(u) * (1 - Logistic(u))

        def _eval_rewrite_as_exp(self, u, **kwargs):
            return 1 / (1 + sp.exp(-u))

        def _eval_is_extended_real(self):
            return self.args[0].is_extended_real

        def _eval_is_positive(self):
            return True if self.args[0].is_real else None

        def _eval_is_finite(self):
            return True if self.args[0].is_real else None

    class Softplus(sp.Function):
        """Softplus(u) = ln(1 + e^u)."""

        nargs = 1

        def fdiff(self, argindex=1):
            return Logistic(self.args[0])

        def _eval_rewrite_as_exp(self, u, **kwargs):
            return sp.log(1 + sp.exp(u))

        def _eval_is_extended_real(self):
            return self.args[0].is_extended_real

        def _eval_is_positive(self):
            return True if self.args[0].is_real else None

        def _eval_is_finite(self):
            return True if self.args[0].is_real else None

    _FUNCTIONS.update(Softplus=Softplus, Logistic=Logistic)
    return Softplus, Logistic


_NUMERIC_MODULES = [{"Softplus": softplus, "Logistic": logistic}, "numpy"]


def lie_derivative(phi, vector_field: Sequence, states: Sequence):
    """L_v phi = grad(phi) . v, the Lie derivative of the scalar ``phi`` along ``vector_field``.

    Parameters
    ----------
    phi : sympy.Expr
        Scalar function of the states.
    vector_field : sequence of sympy.Expr
        One entry per state.
    states : sequence of sympy.Symbol

    Returns
    -------
    sympy.Expr

    See Also
    --------
    build_fl : repeated Lie derivatives give the relative degree.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> lie_derivative(x1**2, (x2, 0), (x1, x2))        # 2 x1 * x2 + 0 (hand)
    2*x1*x2
    """
    sp = _sympy()
    return sp.Add(*[sp.diff(phi, x) * v for x, v in zip(states, vector_field)])


def _is_identically_zero(expr) -> bool:
    """True only if sympy simplifies ``expr`` to exactly 0 (a proof); False otherwise."""
    sp = _sympy()
    if expr == 0:
        return True
    return sp.simplify(expr) == 0


@dataclasses.dataclass(frozen=True)
class SymbolicFL:
    """Result of :func:`build_fl`: the symbolic FL law of one SISO system.

    Attributes
    ----------
    states, params : tuple of sympy.Symbol
        State symbols x and runtime parameter symbols (arguments of the numeric functions).
    f, g : tuple of sympy.Expr
        The vector fields of x' = f(x) + g(x) u (eq. 19).
    h : sympy.Expr
        The output y = h(x).
    relative_degree : int
        r: L_g L_f^k h == 0 (proved) for k < r - 1, and L_g L_f^{r-1} h is not 0.
    lie_f : tuple of sympy.Expr
        L_f^k h for k = 0..r.
    lg_lie_f : tuple of sympy.Expr
        L_g L_f^k h for k = 0..r-1 (the first r-1 simplified to 0).
    decoupling_nonzero : bool or None
        sympy's ``is_nonzero`` of L_g L_f^{r-1} h under the symbols' assumptions: True
        proves the relative degree is r at *every* admissible point; None = not proved.

    See Also
    --------
    build_fl : builds it.
    NumericFL : its numpy form (``.numeric()``).

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> c = sp.Symbol("c", positive=True)
    >>> fl = build_fl((x2, -c * x2), (0, 1), x1, (x1, x2), (c,))   # x1' = x2, x2' = -c x2 + u, y = x1
    >>> fl.relative_degree, fl.decoupling, fl.alpha                 # L_g L_f h = 1, alpha = c x2 (hand)
    (2, 1, c*x2)
    """

    states: tuple
    params: tuple
    f: tuple
    g: tuple
    h: Any
    relative_degree: int
    lie_f: tuple
    lg_lie_f: tuple
    decoupling_nonzero: bool | None

    @property
    def transform(self) -> tuple:
        """z = T(x) = (L_f^0 h, ..., L_f^{r-1} h) (eq. 21)."""
        return self.lie_f[: self.relative_degree]

    @property
    def decoupling(self):
        """L_g L_f^{r-1} h."""
        return self.lg_lie_f[-1]

    @property
    def alpha(self):
        """alpha(x) = -L_f^r h / L_g L_f^{r-1} h (eq. 23 corrected)."""
        return -self.lie_f[-1] / self.decoupling

    @property
    def beta(self):
        """beta(x) = 1 / L_g L_f^{r-1} h (eq. 23 corrected)."""
        return 1 / self.decoupling

    @property
    def internal_dynamics_order(self) -> int:
        """n - r: 0 means T(x) is a full change of coordinates (no internal dynamics)."""
        return len(self.states) - self.relative_degree

    def numeric(self) -> "NumericFL":
        """Fast numpy functions of (x, p) for T(x), L_f^r h, L_g L_f^{r-1} h, alpha, beta."""
        sp = _sympy()
        args = [list(self.states), list(self.params)]
        exprs = list(self.transform) + [self.lie_f[-1], self.decoupling]
        terms = sp.lambdify(args, exprs, modules=_NUMERIC_MODULES, cse=True)
        return NumericFL(self.relative_degree, len(self.states), len(self.params), terms)

    def __repr__(self) -> str:
        names = ", ".join(str(s) for s in self.states)
        return (f"SymbolicFL(states=({names}), relative_degree={self.relative_degree}, "
                f"internal_dynamics_order={self.internal_dynamics_order}, "
                f"decoupling_nonzero={self.decoupling_nonzero})")


@dataclasses.dataclass(frozen=True)
class NumericFL:
    """Numpy functions of the law; every method takes a state ``x`` (n values or n arrays)
    and the parameter values ``p`` (in ``SymbolicFL.params`` order; scalars or arrays).

    Attributes
    ----------
    relative_degree : int
        r of the law.
    n_states, n_params : int
        Lengths ``x`` and ``p`` must have.

    See Also
    --------
    SymbolicFL.numeric : builds it.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> c = sp.Symbol("c", positive=True)
    >>> law = build_fl((x2, -c * x2), (0, 1), x1, (x1, x2), (c,)).numeric()
    >>> float(law.control([1.0, 2.0], 3.0, [0.5]))   # u = (v - L_f^2 h)/1 = 3 + 0.5 * 2 (hand)
    4.0
    """

    relative_degree: int
    n_states: int
    n_params: int
    _terms: Callable

    def terms(self, x, p) -> tuple:
        """(z_1, ..., z_r, L_f^r h, L_g L_f^{r-1} h), broadcast to the shape of x[0]."""
        x = self._check(x, self.n_states, "x")
        p = self._check(p, self.n_params, "p")
        out = self._terms(x, p)
        shape = np.broadcast(*x, *p).shape
        return tuple(np.broadcast_to(np.asarray(v, dtype=float), shape) for v in out)

    def transform(self, x, p) -> np.ndarray:
        """z = T(x), shape (r,) + shape of x[0]."""
        return np.array(self.terms(x, p)[: self.relative_degree])

    def alpha_beta(self, x, p) -> tuple[np.ndarray, np.ndarray]:
        """(alpha(x), beta(x)) of u = alpha + beta v."""
        *_, lfr, dec = self.terms(x, p)
        return -lfr / dec, 1.0 / dec

    def control(self, x, v, p) -> np.ndarray:
        """u = alpha(x) + beta(x) v = (v - L_f^r h) / L_g L_f^{r-1} h."""
        *_, lfr, dec = self.terms(x, p)
        return (v - lfr) / dec

    @staticmethod
    def _check(vals, n: int, name: str):
        vals = list(vals)
        if len(vals) != n:
            raise GtsctlInputError(f"{name} has {len(vals)} entries, the law needs {n}")
        return vals


def build_fl(f: Sequence, g: Sequence, h, states: Sequence, params: Sequence = (), *,
             max_order: int | None = None) -> SymbolicFL:
    """Feedback-linearizing law of x' = f(x) + g(x) u, y = h(x), derived symbolically.

    Parameters
    ----------
    f, g : sequence of sympy expressions
        Drift and input vector fields, one entry per state (eq. 19).
    h : sympy expression
        Output.
    states : sequence of sympy.Symbol
        The state variables, in the order of f and g.
    params : sequence of sympy.Symbol
        Symbols left as runtime arguments of the numeric functions.
    max_order : int, optional
        Largest relative degree to look for (default: the number of states).

    Returns
    -------
    SymbolicFL

    Raises
    ------
    GtsctlInputError
        Mismatched lengths, or no relative degree <= max_order (L_g L_f^k h simplifies to
        0 for every k < max_order).
    MissingDependencyError
        sympy is not installed.

    See Also
    --------
    smooth_model_symbolic : the GTS smooth model to feed it.
    gtsctl.models.fl_law : the hand-written law this derivation checks.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> fl = build_fl((x2, 0), (0, 1), x1, (x1, x2))     # the double integrator
    >>> fl.relative_degree, fl.internal_dynamics_order
    (2, 0)
    """
    sp = _sympy()
    states = tuple(states)
    f = tuple(sp.sympify(e) for e in f)
    g = tuple(sp.sympify(e) for e in g)
    h = sp.sympify(h)
    n = len(states)
    if len(f) != n or len(g) != n:
        raise GtsctlInputError(f"f has {len(f)} and g has {len(g)} entries but there are {n} states")
    max_order = n if max_order is None else int(max_order)
    lie_f = [h]
    lg_lie_f = []
    for k in range(max_order):
        lg = lie_derivative(lie_f[k], g, states)
        lie_next = lie_derivative(lie_f[k], f, states)
        if _is_identically_zero(lg):
            lg_lie_f.append(sp.Integer(0))
            lie_f.append(lie_next)
            continue
        lg_lie_f.append(lg)
        lie_f.append(lie_next)
        return SymbolicFL(states=states, params=tuple(params), f=f, g=g, h=h, relative_degree=k + 1,
                          lie_f=tuple(lie_f), lg_lie_f=tuple(lg_lie_f), decoupling_nonzero=lg.is_nonzero)
    raise GtsctlInputError(
        f"no relative degree <= {max_order}: L_g L_f^k h simplifies to 0 for k = 0..{max_order - 1} (h = {h})")


# --------------------------------------------------------------------------------------
# the smooth GTS model, written symbolically (independent of gtsctl.models.dynamics / gtsctl.models.fl_law)
# --------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SymbolicModel:
    """The smooth model x' = f(x) + g(x) tau, y = theta_l on one friction branch.

    Attributes
    ----------
    states : tuple of sympy.Symbol
        x1..x4 = theta_l, omega_l, theta_m, omega_m (eq. 16).
    params : tuple of sympy.Symbol
        J_m, J_l, k_g, c_l, k_r, k_l, alpha_r, alpha_l, rho, a_i, b_i, sigma; ``sigma``
        stands for sign(x4), a constant +-1 on each side of x4 = 0.
    f, g : tuple of sympy.Expr
    h : sympy.Expr
    branch : int
        Friction line i (1: |x4| <= v_sw, 2: above), eqs. 17-18.
    values : tuple of float or None
        Numeric values of ``params[:-1]`` from the given GearboxParams.

    See Also
    --------
    smooth_model_symbolic : builds it.

    Examples
    --------
    >>> m = smooth_model_symbolic(branch=2)
    >>> m.h, m.branch, len(m.params)             # y = theta_l; 11 gearbox symbols + sigma
    (x1, 2, 12)
    """

    states: tuple
    params: tuple
    f: tuple
    g: tuple
    h: Any
    branch: int
    values: tuple | None

    def fl(self) -> SymbolicFL:
        """:func:`build_fl` of this model."""
        return build_fl(self.f, self.g, self.h, self.states, self.params)

    def param_values(self, x4) -> tuple:
        """Values for ``params``: the gearbox values and sigma = sign(x4) (array-friendly)."""
        if self.values is None:
            raise GtsctlInputError("this SymbolicModel was built without params: no numeric values")
        return (*self.values, np.sign(np.asarray(x4, dtype=float)))


_PARAM_NAMES = ("J_m", "J_l", "k_g", "c_l", "k_r", "k_l", "alpha_r", "alpha_l", "rho")


def smooth_model_symbolic(params: GearboxParams | None = None, branch: int = 1) -> SymbolicModel:
    """The smooth model of eqs. 17-18 (corrected, E6-E8) as sympy expressions.

    x1' = x2,  x2' = (-c_l x2 + k_g Ts(q)) / J_l,  x3' = x4,
    x4' = (tau - b_i x4 - a_i sigma) / B,  B = J_m + J_l / k_g^2,

    with q = x3 - k_g x1, Ts of eq. 12 and sigma = sign(x4) treated as a constant on each
    side of x4 = 0.  B is eq. 15 where Ts != 0 (Ts vanishes only at one q; there the
    numeric model uses J_m).

    Parameters
    ----------
    params : GearboxParams, optional
        Source of the numeric values (:meth:`SymbolicModel.param_values`); the expressions
        keep the parameters as symbols either way.
    branch : {1, 2}
        Friction line: 1 for |x4| <= v_sw (eq. 17), 2 above (eq. 18).

    Returns
    -------
    SymbolicModel

    Raises
    ------
    GtsctlInputError
        A branch other than 1 or 2, or params that are not GearboxParams.

    See Also
    --------
    build_fl, gtsctl.models.fl_law.fl_transform

    Examples
    --------
    >>> from gtsctl.params import TABLE1
    >>> m = smooth_model_symbolic(TABLE1)
    >>> m.fl().relative_degree                   # 4 = n: no internal dynamics (section 3 of the paper)
    4
    """
    if branch not in (1, 2):
        raise GtsctlInputError(f"branch = {branch!r}: the friction line is 1 (|x4| <= v_sw) or 2 (above)")
    if params is not None and not isinstance(params, GearboxParams):
        raise GtsctlInputError(f"params = {params!r} is not a GearboxParams")
    sp = _sympy()
    Softplus, _ = smooth_functions()
    x1, x2, x3, x4 = sp.symbols("x1:5", real=True)
    J_m, J_l, k_g, k_r, k_l, rho = sp.symbols("J_m J_l k_g k_r k_l rho", positive=True)
    c_l, alpha_r, alpha_l = sp.symbols("c_l alpha_r alpha_l", nonnegative=True)
    a, b = sp.symbols(f"a{branch} b{branch}", real=True)
    sigma = sp.Symbol("sigma", real=True)
    q = x3 - k_g * x1
    # eq. 12: Ts = (1/rho) ln[(1 + e^{rho k_r (q - alpha_r)}) / (1 + e^{-rho k_l (q + alpha_l)})]
    Ts = (Softplus(rho * k_r * (q - alpha_r)) - Softplus(-rho * k_l * (q + alpha_l))) / rho
    B = rigid_pair_inertia(types.SimpleNamespace(J_m=J_m, J_l=J_l, k_g=k_g))  # eq. 15 with Ts != 0
    f = (x2, (-c_l * x2 + k_g * Ts) / J_l, x4, (-b * x4 - a * sigma) / B)
    g = (sp.Integer(0), sp.Integer(0), sp.Integer(0), 1 / B)
    symbols = (J_m, J_l, k_g, c_l, k_r, k_l, alpha_r, alpha_l, rho, a, b, sigma)
    values = None
    if params is not None:
        values = tuple(float(getattr(params, n)) for n in _PARAM_NAMES) + (
            float(getattr(params, f"a{branch}")), float(getattr(params, f"b{branch}")))
    return SymbolicModel(states=(x1, x2, x3, x4), params=symbols, f=f, g=g, h=x1, branch=branch, values=values)
