"""Compiled fast path for the FL closed loops: the same kernels, compiled with numba.

The closed loop is plant + feedback-linearizing controller + outer loop (eqs. 21-31):

    z = T(x)                    (eq. 21, :func:`gtsctl.models.fl_law.fl_transform`)
    v = -k z + M r              (eq. 29, gains from :func:`gtsctl.design.outer_loop.design_outer_loop`)
    tau = fl_torque(x, v)       (eq. 23 corrected, with the optional limit |tau| <= tau_max)
    x' = plant_rhs(x, tau)      (:mod:`gtsctl.models.dynamics`: smooth, hybrid4 or physical)

One source of truth
-------------------
Nothing here re-types a model equation.  :func:`compile_kernels` walks the call graph of
the plain-Python kernels of :mod:`gtsctl.models.dynamics`, :mod:`gtsctl.models.fl_law`,
:mod:`gtsctl.models.backlash`, :mod:`gtsctl.models.friction` and of the glue of this module, and
compiles *copies of the very same function objects* with ``numba.njit``.  Numba resolves
a called global from the function's module dictionary at compile time, so each copy is
``types.FunctionType(fn.__code__, g, ...)`` with its own globals ``g`` (a copy of the
module's) in which every kernel name points to the compiled copy, and ``np`` points to
a numpy namespace whose ``where`` is a scalar select (numba's ``np.where`` on scalars
returns a 0-d array, which breaks the scalar kernels).  A change to any kernel changes
the hash that names the numba cache entries, so a stale cache can never run old
equations.

Integrator
----------
:func:`_rk45` is the Dormand-Prince 5(4) pair with the step-size control, initial step
selection and quartic dense output of ``scipy.integrate.RK45`` (same coefficients, same
error norm, same safety factors), written once as a plain loop and compiled.  So the
fast path and ``control.input_output_response`` (which runs scipy's RK45) take
essentially the same steps; see ``docs/fastpath.md`` for the measured alternatives.

Fallback
--------
Without numba the same plain-Python kernels are integrated by ``scipy.integrate.
solve_ivp`` (RK45, same tolerances), after one warning.

Numerical trouble -- a non-finite state or derivative, a step size that underflows,
too many steps -- raises :class:`~gtsctl.errors.GtsctlNumericalError`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import marshal
import math
import types
import warnings
from typing import Any, NamedTuple, Sequence

import numpy as np

from gtsctl.models import backlash

from gtsctl.models import dynamics

from gtsctl.models import fl_law as fl

from gtsctl.models import friction
from gtsctl.design.outer_loop import PAPER_POLES, design_outer_loop
from gtsctl.models.dynamics import FRICTION_CODES, hybrid4_out, hybrid4_rhs, physical_out, physical_rhs, smooth_out, smooth_rhs
from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.models.fl_law import fl_torque, fl_transform
from gtsctl.params import FIELDS, TABLE1, GearboxParams, ParamVector
from gtsctl.systems.plants import DEFAULT_V_STICK
from gtsctl.simulation.simulator import PAPER_REFERENCE as PAPER_R  # the paper's scenario, defined once there
from gtsctl.simulation.simulator import PAPER_T_FINAL, PAPER_X0

__all__ = [
    "PLANT_CODES",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "DEFAULT_MAX_STEPS",
    "LoopConfig",
    "FastClosedLoop",
    "FastResult",
    "numba_available",
    "compile_kernels",
    "check_status",
    "outer_loop_input",
    "closed_loop_torque",
    "closed_loop_rhs",
    "closed_loop_outputs",
]

PLANT_SMOOTH = 0
PLANT_HYBRID4 = 1
PLANT_PHYSICAL = 2
PLANT_CODES = {"smooth": PLANT_SMOOTH, "hybrid4": PLANT_HYBRID4, "physical": PLANT_PHYSICAL}


DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
"""Default tolerances.  1e-8/1e-10 already agree with python-control to 1e-6 rad on every
plant, but on the discontinuous hybrid4 plant both are then 2e-6 rad off the converged
solution; 1e-10/1e-12 bring that to 6e-9 rad (docs/fastpath.md)."""
DEFAULT_MAX_STEPS = 1_000_000
"""Step attempts (accepted + rejected) before the integrator gives up."""

# integrator status codes (returned by the compiled integrator)
_OK = 0
_TOO_MANY_STEPS = 1
_STEP_TOO_SMALL = 2
_NON_FINITE = 3

# columns of the output array of closed_loop_outputs
_OUT_NAMES = ("tau", "fl_status", "q", "T_mesh", "mode", "z1", "z2", "z3", "z4")


class LoopConfig(NamedTuple):
    """Everything the closed-loop right-hand side needs besides x and the parameters.

    A NamedTuple of scalars, understood by both Python and numba.  ``k1..k4`` and ``M``
    are the outer-loop gains of eq. 29 (v = -k z + M r); ``plant`` is a PLANT_CODES
    value; ``friction`` a :data:`gtsctl.models.dynamics.FRICTION_CODES` value (physical plant).
    """

    r: float
    k1: float
    k2: float
    k3: float
    k4: float
    M: float
    tau_max: float
    plant: int
    friction: int
    v_stick: float


# --------------------------------------------------------------------------------------
# glue kernels: plain Python, compiled together with the model kernels they call
# --------------------------------------------------------------------------------------
def outer_loop_input(z1, z2, z3, z4, c):
    """v = -k z + M r, eq. 29 [rad/s^4]."""
    return -(c.k1 * z1 + c.k2 * z2 + c.k3 * z3 + c.k4 * z4) + c.M * c.r


def closed_loop_torque(x, pd, c):
    """(tau, status): outer loop v = -k z + M r (eq. 29) fed to the FL law (eq. 23 corr.).

    ``pd`` are the parameters of the smooth model the law is designed on.
    """
    z1, z2, z3, z4 = fl_transform(x, pd)
    return fl_torque(x, outer_loop_input(z1, z2, z3, z4, c), pd, c.tau_max)


def closed_loop_rhs(x, p, pd, c):
    """x' of the closed loop: the plant (parameters ``p``) selected by ``c.plant``, driven
    by the FL torque designed on ``pd``."""
    tau, status = closed_loop_torque(x, pd, c)
    if c.plant == PLANT_SMOOTH:
        return smooth_rhs(x, tau, p)
    if c.plant == PLANT_HYBRID4:
        return hybrid4_rhs(x, tau, p)
    return physical_rhs(x, tau, p, c.friction, c.v_stick)


def closed_loop_outputs(x, p, pd, c):
    """(tau, fl_status, q, T_mesh, mode, z1, z2, z3, z4) of the closed loop at state x."""
    z1, z2, z3, z4 = fl_transform(x, pd)
    tau, status = fl_torque(x, outer_loop_input(z1, z2, z3, z4, c), pd, c.tau_max)
    if c.plant == PLANT_SMOOTH:
        q, T, mode = smooth_out(x, tau, p)
    elif c.plant == PLANT_HYBRID4:
        q, T, mode = hybrid4_out(x, tau, p)
    else:
        q, T, mode = physical_out(x, tau, p, c.friction, c.v_stick)
    return tau, float(status), q, T, float(mode), z1, z2, z3, z4


# --------------------------------------------------------------------------------------
# the integrator: scipy's RK45 (Dormand-Prince 5(4), quartic dense output), compiled
# --------------------------------------------------------------------------------------
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
])
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])
_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0
_ERR_EXP = -1.0 / 5.0  # -1/(error estimator order + 1)


def _eval_rhs(y, p, pd, c, out):
    """out[:] = closed_loop_rhs(y); returns False if any component is not finite."""
    # a tuple of scalars, not the array: no reference counting inside the inlined kernels,
    # so the compiler can share the common subexpressions of plant and controller
    d0, d1, d2, d3 = closed_loop_rhs((y[0], y[1], y[2], y[3]), p, pd, c)
    out[0] = d0
    out[1] = d1
    out[2] = d2
    out[3] = d3
    return math.isfinite(d0) and math.isfinite(d1) and math.isfinite(d2) and math.isfinite(d3)


def _rms(v, scale):
    s = 0.0
    for i in range(v.shape[0]):
        s += (v[i] / scale[i]) ** 2
    return math.sqrt(s / v.shape[0])


def _rk45(x0, t_eval, p, pd, c, rtol, atol, max_steps):
    """Integrate the closed loop from x0 at t_eval[0]; states at t_eval (columns of Y).

    Returns (Y, status, nfev, n_accepted, n_rejected, t_stop).  Mirrors
    scipy.integrate.RK45 (select_initial_step, _step_impl, RkDenseOutput) and
    solve_ivp's t_eval handling (points in (t_old, t] of each step, side='right').
    """
    n = 4
    nt = t_eval.shape[0]
    Y = np.full((n, nt), np.nan)
    K = np.empty((7, n))
    Q = np.empty((n, 4))
    y = x0.copy()
    y_new = np.empty(n)
    yt = np.empty(n)
    scale = np.empty(n)
    err = np.empty(n)
    f = np.empty(n)
    f1 = np.empty(n)
    t = t_eval[0]
    t_bound = t_eval[nt - 1]
    nfev = 0
    n_acc = 0
    n_rej = 0
    for i in range(n):
        if not math.isfinite(y[i]):
            return Y, _NON_FINITE, nfev, n_acc, n_rej, t
    ok = _eval_rhs(y, p, pd, c, f)
    nfev += 1
    if not ok:
        return Y, _NON_FINITE, nfev, n_acc, n_rej, t

    # initial step: scipy.integrate._ivp.common.select_initial_step (order 4)
    interval = abs(t_bound - t)
    for i in range(n):
        scale[i] = atol + abs(y[i]) * rtol
    d0 = _rms(y, scale)
    d1 = _rms(f, scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        yt[i] = y[i] + h0 * f[i]
    ok = _eval_rhs(yt, p, pd, c, f1)
    nfev += 1
    if not ok:
        return Y, _NON_FINITE, nfev, n_acc, n_rej, t
    for i in range(n):
        err[i] = f1[i] - f[i]
    d2 = _rms(err, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    h_abs = min(100.0 * h0, h1, interval)

    ie = 0  # next t_eval index to fill
    steps = 0
    while t < t_bound:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        h = 0.0
        while not accepted:
            if h_abs < min_step:
                return Y, _STEP_TOO_SMALL, nfev, n_acc, n_rej, t
            if steps >= max_steps:
                return Y, _TOO_MANY_STEPS, nfev, n_acc, n_rej, t
            steps += 1
            t_new = t + h_abs
            if t_new - t_bound > 0.0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            # Runge-Kutta stages (scipy rk_step)
            for i in range(n):
                K[0, i] = f[i]
            finite = True
            for s in range(1, 6):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += K[j, i] * _A[s, j]
                    yt[i] = y[i] + acc * h
                finite = _eval_rhs(yt, p, pd, c, f1) and finite
                nfev += 1
                for i in range(n):
                    K[s, i] = f1[i]
            for i in range(n):
                acc = 0.0
                for j in range(6):
                    acc += K[j, i] * _B[j]
                y_new[i] = y[i] + h * acc
            finite = _eval_rhs(y_new, p, pd, c, f1) and finite
            nfev += 1
            for i in range(n):
                K[6, i] = f1[i]
            if not finite:
                return Y, _NON_FINITE, nfev, n_acc, n_rej, t
            for i in range(n):
                scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                acc = 0.0
                for j in range(7):
                    acc += K[j, i] * _E[j]
                err[i] = acc * h
            error_norm = _rms(err, scale)
            if not math.isfinite(error_norm):
                return Y, _NON_FINITE, nfev, n_acc, n_rej, t
            if error_norm < 1.0:
                if error_norm == 0.0:
                    factor = _MAX_FACTOR
                else:
                    factor = min(_MAX_FACTOR, _SAFETY * error_norm**_ERR_EXP)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(_MIN_FACTOR, _SAFETY * error_norm**_ERR_EXP)
                rejected = True
                n_rej += 1
        n_acc += 1
        # dense output on (t, t_new]: y_old + h Q @ [x, x^2, x^3, x^4], Q = K^T P,
        # with Q formed once per step and the quartic evaluated by Horner's rule
        if ie < nt and t_eval[ie] <= t_new:
            for i in range(n):
                for m in range(4):
                    acc = 0.0
                    for j in range(7):
                        acc += K[j, i] * _P[j, m]
                    Q[i, m] = acc
        while ie < nt and t_eval[ie] <= t_new:
            xx = (t_eval[ie] - t) / h
            for i in range(n):
                Y[i, ie] = y[i] + h * (xx * (Q[i, 0] + xx * (Q[i, 1] + xx * (Q[i, 2] + xx * Q[i, 3]))))
            ie += 1
        t = t_new
        for i in range(n):
            y[i] = y_new[i]
            f[i] = f1[i]
    return Y, _OK, nfev, n_acc, n_rej, t


def _outputs(Y, p, pd, c):
    """closed_loop_outputs at every column of Y (4, n), as an array (9, n)."""
    nt = Y.shape[1]
    out = np.empty((9, nt))
    for k in range(nt):
        o = closed_loop_outputs((Y[0, k], Y[1, k], Y[2, k], Y[3, k]), p, pd, c)
        for j in range(9):
            out[j, k] = o[j]
    return out


def _pvec(row):
    """The ParamVector of a parameter row (FIELDS order) -- numba cannot star-unpack arrays."""
    return ParamVector(row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8],
                       row[9], row[10], row[11], row[12], row[13], row[14], row[15], row[16], row[17])


def _simulate_one(x0, t_eval, p, pd, c, rtol, atol, max_steps):
    """(Y (4, n), OUT (9, n), stats, t_stop); stats = [status, nfev, n_accepted, n_rejected]."""
    Y, status, nfev, n_acc, n_rej, t_stop = _rk45(x0, t_eval, p, pd, c, rtol, atol, max_steps)
    OUT = _outputs(Y, p, pd, c)
    if status == _OK:
        for k in range(Y.shape[1]):  # a torque can only be non-finite if the FL law broke down
            if not math.isfinite(OUT[0, k]):
                status = _NON_FINITE
                t_stop = t_eval[k]
                break
    stats = np.array([status, nfev, n_acc, n_rej], dtype=np.int64)
    return Y, OUT, stats, t_stop


def _simulate_many(X0, t_eval, PM, PD, R, c, rtol, atol, max_steps):
    """Serial loop over runs k: initial state X0[k], plant parameters PM[k], design
    parameters PD[k] (rows in FIELDS order), reference R[k]."""
    N = X0.shape[0]
    nt = t_eval.shape[0]
    Ys = np.empty((N, 4, nt))
    OUTs = np.empty((N, 9, nt))
    stats = np.empty((N, 4), dtype=np.int64)
    t_stop = np.empty(N)
    for k in range(N):
        p = _pvec(PM[k])
        pd = _pvec(PD[k])
        ck = LoopConfig(R[k], c.k1, c.k2, c.k3, c.k4, c.M, c.tau_max, c.plant, c.friction, c.v_stick)
        Y, OUT, st, ts = _simulate_one(X0[k], t_eval, p, pd, ck, rtol, atol, max_steps)
        Ys[k] = Y
        OUTs[k] = OUT
        stats[k] = st
        t_stop[k] = ts
    return Ys, OUTs, stats, t_stop


assert len(FIELDS) == 18, "update _pvec when ParamVector changes"


# --------------------------------------------------------------------------------------
# compiling the same functions with numba
# --------------------------------------------------------------------------------------
_KERNEL_MODULES = (backlash, friction, dynamics, fl)
_ROOTS = ("_simulate_one", "_simulate_many", "closed_loop_rhs", "closed_loop_outputs", "closed_loop_torque")
_NOT_INLINED = ("_simulate_one", "_simulate_many", "_rk45", "_outputs", "_eval_rhs")
_COMPILED: "types.SimpleNamespace | None" = None
_NO_NUMBA = False  # set once the import failed (or was disabled)


def numba_available() -> bool:
    """True if numba can be imported (the fast path compiles); False means the scipy fallback."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _is_kernel(obj) -> bool:
    """Plain Python functions of gtsctl's kernel modules and of this module."""
    return isinstance(obj, types.FunctionType) and obj.__module__ in (
        {m.__name__ for m in _KERNEL_MODULES} | {__name__}
    )


def _called_kernels(fn) -> list:
    """Kernel functions referenced by name in ``fn`` (including nested code objects)."""
    names: set[str] = set()

    def walk(code):
        names.update(code.co_names)
        for const in code.co_consts:
            if isinstance(const, types.CodeType):
                walk(const)

    walk(fn.__code__)
    return [fn.__globals__[n] for n in sorted(names) if _is_kernel(fn.__globals__.get(n))]


def _call_graph(roots) -> list:
    """All kernel functions reachable from ``roots``, in a stable order."""
    seen: dict[int, Any] = {}
    stack = list(roots)
    while stack:
        fn = stack.pop()
        if id(fn) in seen:
            continue
        seen[id(fn)] = fn
        stack.extend(_called_kernels(fn))
    return sorted(seen.values(), key=lambda f: (f.__module__, f.__qualname__))


def _graph_hash(fn, graph_of) -> str:
    """Hash of the byte code of ``fn`` and everything it calls (names the cache entries)."""
    h = hashlib.sha256()
    for g in graph_of(fn):
        h.update(g.__module__.encode())
        h.update(g.__qualname__.encode())
        h.update(marshal.dumps(g.__code__))
    h.update(marshal.dumps(_scalar_where.__code__))
    return h.hexdigest()[:12]


def _scalar_where(cond, a, b):
    """``np.where`` for scalars inside compiled kernels: ``a if cond else b``."""
    if cond:
        return a
    return b


def _numpy_shim(numba):
    """A numpy namespace for compiled kernels: numpy itself, with a scalar ``where``."""
    shim = types.ModuleType("numpy")
    shim.where = numba.njit(cache=True, nogil=True)(_scalar_where)
    shim.__getattr__ = lambda name: getattr(np, name)  # everything else: numpy itself (PEP 562)
    return shim


def _njit(numba, fn, cache: bool, inline: str = "never"):
    """``numba.njit`` with disk caching when a cache directory is writable."""
    if cache:
        try:
            return numba.njit(cache=True, nogil=True, inline=inline, error_model="numpy")(fn)
        except RuntimeError as exc:  # no writable cache location (read-only install)
            warnings.warn(f"gtsctl.simulation.fastpath: numba cache disabled ({exc}); set NUMBA_CACHE_DIR "
                          "to a writable folder to keep compiled code between sessions",
                          RuntimeWarning, stacklevel=3)
    return numba.njit(cache=False, nogil=True, inline=inline, error_model="numpy")(fn)


def compile_kernels(cache: bool = True) -> types.SimpleNamespace:
    """Compile the closed-loop kernels (lazily, once per process) and return them.

    Each reachable kernel ``fn`` gets a copy ``FunctionType(fn.__code__, g)`` whose
    globals ``g`` map every kernel name to its compiled copy; the copies are jitted.
    Compilation itself happens at the first call (or is loaded from numba's disk cache).

    Returns
    -------
    types.SimpleNamespace
        ``simulate_one``, ``simulate_many``, ``rhs``, ``outputs``, ``torque`` (numba
        dispatchers) and ``dispatchers`` (name -> dispatcher, every compiled copy).

    Raises
    ------
    ImportError
        If numba is not installed (callers use the scipy fallback).
    """
    global _COMPILED
    if _COMPILED is not None:
        return _COMPILED
    import numba

    mod_globals = globals()
    roots = [mod_globals[name] for name in _ROOTS]
    graph = _call_graph(roots)
    graphs: dict[int, list] = {}

    def graph_of(fn):
        if id(fn) not in graphs:
            graphs[id(fn)] = _call_graph([fn])
        return graphs[id(fn)]

    shim = _numpy_shim(numba)
    copies: dict[int, Any] = {}
    namespaces: list[tuple[dict, Any]] = []
    for fn in graph:
        g = dict(fn.__globals__)
        g["np"] = shim
        copy = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
        # the hash of the call graph in the qualname: a changed kernel gets a new cache entry
        copy.__qualname__ = f"{fn.__qualname__}_{_graph_hash(fn, graph_of)}"
        copy.__module__ = fn.__module__
        copy.__doc__ = fn.__doc__
        # inline the model kernels into the glue: one function per root, so the compiler
        # shares the subexpressions that plant, z = T(x) and the FL law have in common
        inline = "never" if fn.__name__ in _NOT_INLINED else "always"
        copies[id(fn)] = _njit(numba, copy, cache, inline)
        namespaces.append((g, fn))
    for g, fn in namespaces:
        for name, value in list(g.items()):
            if _is_kernel(value) and id(value) in copies:
                g[name] = copies[id(value)]
    by_name = {f"{fn.__module__}.{fn.__name__}": copies[id(fn)] for fn in graph}
    _COMPILED = types.SimpleNamespace(
        simulate_one=copies[id(_simulate_one)],
        simulate_many=copies[id(_simulate_many)],
        rhs=copies[id(closed_loop_rhs)],
        outputs=copies[id(closed_loop_outputs)],
        torque=copies[id(closed_loop_torque)],
        dispatchers=by_name,
    )
    return _COMPILED


def _backend(requested: str) -> str:
    """'numba' or 'scipy' for a requested backend 'auto' / 'numba' / 'scipy'."""
    global _NO_NUMBA
    if requested not in ("auto", "numba", "scipy"):
        raise GtsctlInputError(f"backend = {requested!r}; choose 'auto', 'numba' or 'scipy'")
    if requested == "scipy":
        return "scipy"
    if not _NO_NUMBA and _COMPILED is None:
        try:
            compile_kernels()
        except ImportError:
            _NO_NUMBA = True
            warnings.warn("numba is not installed: gtsctl.simulation.fastpath falls back to scipy solve_ivp "
                          "(about 50x slower); install it with pip install 'gtsctl[fast]'",
                          UserWarning, stacklevel=3)
    if _NO_NUMBA:
        if requested == "numba":
            raise GtsctlInputError("backend = 'numba' but numba is not installed (pip install 'gtsctl[fast]')")
        return "scipy"
    return "numba"


# --------------------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, repr=False)
class FastResult:
    """Trajectory of one closed-loop run.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times [s].
    x : ndarray, shape (4, n)
        States theta_l [rad], omega_l [rad/s], theta_m [rad], omega_m [rad/s].
    outputs : dict of str -> ndarray, shape (n,)
        ``tau`` [N m], ``fl_status`` (FL_* code), ``q`` [rad], ``T_mesh`` [N m], ``mode``
        (MODE_* bit flags), ``z1..z4`` (eq. 21).
    backend : str
        ``'numba'`` or ``'scipy'``.
    nfev, n_accepted, n_rejected : int
        Right-hand-side evaluations and steps (``n_*`` are -1 for the scipy backend).
    rtol, atol : float
        Tolerances used.
    """

    t: np.ndarray
    x: np.ndarray
    outputs: dict
    backend: str
    nfev: int
    n_accepted: int
    n_rejected: int
    rtol: float
    atol: float

    @property
    def theta_l(self) -> np.ndarray:
        """Load angle y = z1 = theta_l [rad]."""
        return self.x[0]

    @property
    def tau(self) -> np.ndarray:
        """Motor torque [N m]."""
        return self.outputs["tau"]

    def plot(self, ax=None):
        """Plot theta_l(t) and tau(t) (two axes); returns the axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, sharex=True)
        ax = np.atleast_1d(ax)
        ax[0].plot(self.t, self.theta_l)
        ax[0].set_ylabel(r"$\theta_l$ [rad]")
        if ax.size > 1:
            ax[1].plot(self.t, self.tau)
            ax[1].set_ylabel(r"$\tau$ [N m]")
        ax[-1].set_xlabel("t [s]")
        return ax

    def __repr__(self) -> str:
        return (f"FastResult(backend={self.backend!r}, points={self.t.size}, t=[{self.t[0]:g}, {self.t[-1]:g}] s, "
                f"theta_l(end)={self.theta_l[-1]:.6g} rad, nfev={self.nfev}, rtol={self.rtol:g})")


def _check_tolerances(rtol: float, atol: float, max_steps: int) -> None:
    if not (math.isfinite(rtol) and 1e-14 <= rtol < 1.0):
        raise GtsctlInputError(f"rtol = {rtol!r} must be in [1e-14, 1)")
    if not (math.isfinite(atol) and atol > 0.0):
        raise GtsctlInputError(f"atol = {atol!r} must be a finite value > 0")
    if int(max_steps) != max_steps or max_steps < 1:
        raise GtsctlInputError(f"max_steps = {max_steps!r} must be a positive integer")


def _time_grid(t) -> np.ndarray:
    """A validated copy of the output times: 1-D, finite, strictly increasing."""
    arr = np.array(t, dtype=float)
    if arr.ndim != 1 or arr.size < 2:
        raise GtsctlInputError(f"t has shape {arr.shape}: give at least 2 output times")
    if not np.isfinite(arr).all():
        raise GtsctlInputError("t contains a non-finite time")
    if not (arr[1:] > arr[:-1]).all():
        raise GtsctlInputError("t must be strictly increasing")
    return arr


def _state(x0) -> np.ndarray:
    arr = np.asarray(x0, dtype=float).ravel()
    if arr.size != 4:
        raise GtsctlInputError(f"x0 = {list(np.atleast_1d(x0))!r} must have 4 values (theta_l, omega_l, theta_m, omega_m)")
    if not np.all(np.isfinite(arr)):
        raise GtsctlInputError(f"x0 = {arr.tolist()!r} contains a non-finite value")
    return arr.copy()


def _failure_message(status: int, t_stop: float, rtol: float, atol: float, max_steps: int) -> str:
    if status == _TOO_MANY_STEPS:
        return (f"integrator gave up: more than max_steps={max_steps} steps before t = {t_stop:.6g} s "
                f"(rtol={rtol:g}, atol={atol:g}); the loop may be chattering")
    if status == _STEP_TOO_SMALL:
        min_step = 10.0 * abs(np.nextafter(t_stop, np.inf) - t_stop)
        return (f"integrator step size underflowed at t = {t_stop:.6g} s: rtol={rtol:g}, atol={atol:g} cannot be "
                f"met with steps above 10 ulp(t) = {min_step:.3g} s (tolerances too tight, a discontinuous "
                "right-hand side, or a start time too large for double precision)")
    return (f"state or derivative became non-finite at t = {t_stop:.6g} s (an overflow, or the FL law "
            "is singular there: Lg Lf^3 h = 0 and no torque limit tau_max)")


@dataclasses.dataclass(frozen=True)
class FastClosedLoop:
    """The FL closed loop of a plant, simulated by the compiled fast path.

    The model definitions are the same as :func:`gtsctl.systems.closed_loop.build_closed_loop`
    (``.system()`` returns that python-control system): plant kernels of
    :mod:`gtsctl.models.dynamics`, the FL law of :mod:`gtsctl.models.fl_law`, the outer loop of
    :mod:`gtsctl.design.outer_loop`.

    Parameters
    ----------
    plant : {'smooth', 'hybrid4', 'physical'}
        Plant driven by the controller (the controller always uses the smooth model).
    params : GearboxParams
        Gearbox parameters (default Table 1).
    poles : float or sequence of 4
        Outer-loop poles (eq. 31: all at -3).
    tau_max : float
        Torque limit [N m] (``inf``: none).
    friction : {'viscous', 'stribeck', 'two-line'}
        Motor friction of the physical plant (the other two have the two-line model).
    design_params : GearboxParams, optional
        Parameters of the smooth model the FL law is designed on; default ``params``.
    v_stick : float
        Karnopp band of the Stribeck friction [rad/s] (physical plant); ``.system()``
        exists only for the default band of :func:`gtsctl.systems.plants.physical_plant`.

    Examples
    --------
    >>> res = FastClosedLoop().simulate()          # doctest: +SKIP
    >>> round(float(res.theta_l[-1]), 3)           # doctest: +SKIP
    2.0
    """

    plant: str = "smooth"
    params: GearboxParams = TABLE1
    poles: Any = PAPER_POLES
    tau_max: float = math.inf
    friction: str = "viscous"
    design_params: GearboxParams | None = None
    v_stick: float = DEFAULT_V_STICK

    def __post_init__(self) -> None:
        if self.plant not in PLANT_CODES:
            raise GtsctlInputError(f"plant = {self.plant!r}; choose one of {', '.join(PLANT_CODES)}")
        if not isinstance(self.params, GearboxParams):
            raise GtsctlInputError(f"params = {self.params!r} must be a GearboxParams")
        if self.design_params is None:
            object.__setattr__(self, "design_params", self.params)
        if not isinstance(self.design_params, GearboxParams):
            raise GtsctlInputError(f"design_params = {self.design_params!r} must be a GearboxParams")
        if self.friction not in FRICTION_CODES:
            raise GtsctlInputError(f"friction = {self.friction!r}; choose one of {', '.join(FRICTION_CODES)}")
        if self.plant != "physical" and self.friction not in ("viscous", "two-line"):
            raise GtsctlInputError(f"friction = {self.friction!r} applies to the physical plant only; "
                                   f"the {self.plant} model has the two-line friction of eq. 7")
        if not (isinstance(self.tau_max, (int, float)) and self.tau_max > 0.0):
            raise GtsctlInputError(f"tau_max = {self.tau_max!r} must be > 0 [N m] (inf for no limit)")
        if not (math.isfinite(self.v_stick) and self.v_stick >= 0.0):
            raise GtsctlInputError(f"v_stick = {self.v_stick!r} must be a finite speed >= 0 [rad/s]")
        object.__setattr__(self, "_design", design_outer_loop(self.poles))
        object.__setattr__(self, "_p", self.params.vector())
        object.__setattr__(self, "_pd", self.design_params.vector())

    @property
    def design(self):
        """The :class:`~gtsctl.design.outer_loop.OuterLoopDesign` (k, M) of ``poles``."""
        return self._design  # type: ignore[attr-defined]

    def config(self, r: float) -> LoopConfig:
        """The :class:`LoopConfig` for reference ``r`` [rad]."""
        if not math.isfinite(r):
            raise GtsctlInputError(f"r = {r!r} must be a finite reference angle [rad]")
        k = self.design.k
        return LoopConfig(float(r), float(k[0]), float(k[1]), float(k[2]), float(k[3]), float(self.design.M),
                          float(self.tau_max), PLANT_CODES[self.plant], FRICTION_CODES[self.friction],
                          float(self.v_stick))

    def system(self):
        """The same closed loop as a python-control system (input ``r``), from
        :func:`gtsctl.systems.closed_loop.build_closed_loop`."""
        from gtsctl.systems.closed_loop import build_closed_loop

        if self.v_stick != DEFAULT_V_STICK:
            raise GtsctlInputError(f"v_stick = {self.v_stick!r}: build_closed_loop has the fixed Karnopp band "
                                   f"{DEFAULT_V_STICK!r} rad/s; no python-control twin for another value")
        return build_closed_loop(plant=self.plant, params=self.params, poles=self.poles, tau_max=self.tau_max,
                                 friction=self.friction, design_params=self.design_params)

    def simulate(
        self,
        x0: Sequence[float] = PAPER_X0,
        r: float = PAPER_R,
        t: Sequence[float] | None = None,
        *,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
        max_steps: int = DEFAULT_MAX_STEPS,
        backend: str = "auto",
    ) -> FastResult:
        """Simulate from ``x0`` with the constant reference ``r`` [rad] on the times ``t``.

        Parameters
        ----------
        x0 : sequence of 4 floats
            Initial state [rad, rad/s, rad, rad/s] (default: the paper's [2, 0.5, 10, 1]).
        r : float
            Step reference [rad], held over the whole run (eq. 29).
        t : sequence of float, optional
            Increasing output times [s]; the run starts at ``t[0]``.  Default:
            1001 points on [0, 10] s.
        rtol, atol : float
            Tolerances of the RK45 step control (the error norm of scipy's RK45).
        max_steps : int
            Step attempts before giving up.
        backend : {'auto', 'numba', 'scipy'}
            ``'auto'``: numba if installed, else scipy with a warning.

        Raises
        ------
        GtsctlInputError
            Bad x0, r, t or tolerances.
        GtsctlNumericalError
            Non-finite state, step-size underflow or too many steps.
        """
        t_eval = _time_grid(np.linspace(0.0, PAPER_T_FINAL, 1001) if t is None else t)
        x = _state(x0)
        _check_tolerances(rtol, atol, max_steps)
        c = self.config(r)
        p, pd = self._p, self._pd  # type: ignore[attr-defined]
        kind = _backend(backend)
        if kind == "scipy":
            return _simulate_scipy(x, t_eval, p, pd, c, rtol, atol, max_steps)
        K = compile_kernels()
        Y, OUT, stats, t_stop = K.simulate_one(x, t_eval, p, pd, c, float(rtol), float(atol), int(max_steps))
        check_status(stats, t_stop, rtol, atol, max_steps)
        return _result(t_eval, Y, OUT, "numba", int(stats[1]), int(stats[2]), int(stats[3]), rtol, atol)


def check_status(stats, t_stop: float, rtol: float, atol: float, max_steps: int, what: str = "") -> None:
    """Raise GtsctlNumericalError if the compiled integrator's ``stats[0]`` is not OK."""
    status = int(stats[0])
    if status != _OK:
        raise GtsctlNumericalError(what + _failure_message(status, float(t_stop), rtol, atol, max_steps))


def _result(t_eval, Y, OUT, backend, nfev, n_acc, n_rej, rtol, atol) -> FastResult:
    """FastResult from states Y (4, n) and outputs OUT (9, n) (rows become the outputs)."""
    outputs = dict(zip(_OUT_NAMES, OUT))
    outputs["fl_status"] = outputs["fl_status"].astype(int)
    outputs["mode"] = outputs["mode"].astype(int)
    return FastResult(t=t_eval, x=Y, outputs=outputs, backend=backend,
                      nfev=nfev, n_accepted=n_acc, n_rejected=n_rej, rtol=float(rtol), atol=float(atol))


def _simulate_scipy(x0, t_eval, p, pd, c, rtol, atol, max_steps) -> FastResult:
    """The fallback: scipy solve_ivp (RK45) on the plain-Python kernels."""
    from scipy.integrate import solve_ivp

    count = [0]

    def fun(t, x):
        count[0] += 1
        if count[0] > 6 * max_steps + 2:
            raise _GaveUp(t)
        with np.errstate(all="ignore"):  # a non-finite result is detected and reported below
            d = np.array(closed_loop_rhs(x, p, pd, c), dtype=float)
        if not np.all(np.isfinite(d)):
            raise _NonFinite(t)
        return d

    try:
        sol = solve_ivp(fun, (t_eval[0], t_eval[-1]), x0, method="RK45", t_eval=t_eval, rtol=rtol, atol=atol)
    except _NonFinite as exc:
        raise GtsctlNumericalError(_failure_message(_NON_FINITE, exc.t, rtol, atol, max_steps)) from None
    except _GaveUp as exc:
        raise GtsctlNumericalError(_failure_message(_TOO_MANY_STEPS, exc.t, rtol, atol, max_steps)) from None
    if not sol.success:
        done = np.asarray(sol.t, dtype=float)
        t_last = float(done[-1]) if done.size else float(t_eval[0])
        raise GtsctlNumericalError(f"scipy solve_ivp gave up after t = {t_last:.6g} s: {sol.message}")
    Y = np.ascontiguousarray(sol.y)
    with np.errstate(all="ignore"):
        OUT = np.array([closed_loop_outputs(Y[:, k], p, pd, c) for k in range(Y.shape[1])], dtype=float).T
    if not np.all(np.isfinite(OUT[0])):
        k = int(np.argmin(np.isfinite(OUT[0])))
        raise GtsctlNumericalError(_failure_message(_NON_FINITE, float(t_eval[k]), rtol, atol, max_steps))
    return _result(t_eval, Y, OUT, "scipy", int(sol.nfev), -1, -1, rtol, atol)


class _NonFinite(Exception):
    def __init__(self, t):
        super().__init__(t)
        self.t = float(t)


class _GaveUp(Exception):
    def __init__(self, t):
        super().__init__(t)
        self.t = float(t)
