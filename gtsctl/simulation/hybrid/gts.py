"""The GTS declarations as :class:`HybridModel` objects, and running them on either back end.

:func:`gts_model` names the declaration of :mod:`gtsctl.models.hybrid_gts` for a plant
(the kernels are shared; only the guard names differ: the hybrid4 gap *closes*, the
physical dead zone has *corners*).  :func:`run_gts` runs one closed or open loop on the
compiled back end (``backend='numba'``) or on scipy (``'scipy'``), :func:`gts_many` is the
compiled batch loop behind :func:`gtsctl.simulation.batch.run_batch`.
"""

from __future__ import annotations

import collections
import math
import warnings
from typing import NamedTuple

import numpy as np

from gtsctl.errors import GtsctlInputError, GtsctlNumericalError
from gtsctl.models import hybrid_gts as hg
from gtsctl.models.dynamics import describe_mode
from gtsctl.models.registry import FRICTION_CODES, FRICTION_TWO_LINE, PLANT_CODES
from gtsctl.simulation.rk45 import _pvec  # a kernel: the ParamVector of a parameter row
from gtsctl.simulation.hybrid.engine import (ST_ABORTED, ST_BUDGET, ST_CHATTER, ST_DIVERGED, ST_OK, ST_STEP_TOO_SMALL,
                                             engine_run)
from gtsctl.simulation.hybrid.model import HybridModel, RawRun
from gtsctl.validation import choice

__all__ = ["GTS_PLANTS", "SIGN_AT_REST", "NO_LINEAR", "GtsConfig", "GtsData", "gts_model", "gts_config", "gts_data", "gts_many", "run_gts", "resolve_backend",
           "failure_message", "python_controller"]

GTS_PLANTS = PLANT_CODES
SIGN_AT_REST = {"zero": hg.SIGN_ZERO, "torque": hg.SIGN_TORQUE}
"""The FL law's sign(omega_m) with the motor held at omega_m = 0 (see hybrid_gts.SIGN_ZERO)."""


class GtsConfig(NamedTuple):
    """The loop around the plant, as scalars (understood by Python and numba).

    ``plant`` a PLANT_* code, ``friction`` a FRICTION_* code of :mod:`~gtsctl.models.dynamics`,
    ``ctrl`` CTRL_CONSTANT (torque ``tau0`` [N m]) or CTRL_FL (the FL law designed on the
    design parameters, outer loop v = M r - k z of eq. 29 with ``k1..k4``, ``M``, reference
    ``r`` [rad], limit ``tau_max`` [N m]); ``sliding`` SLIDE_STICK or SLIDE_CROSS (a
    diagnostic that never holds the motor in Filippov sliding); ``sign_at_rest`` the FL law's
    sign(omega_m) with the motor held at 0 (``hybrid_gts.SIGN_ZERO`` / ``SIGN_TORQUE``).
    """

    plant: int
    friction: int
    ctrl: int
    tau0: float
    r: float
    k1: float
    k2: float
    k3: float
    k4: float
    M: float
    tau_max: float
    sliding: int
    sign_at_rest: int = 0


NO_LINEAR = (np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((1, 0)), np.zeros((1, 5)))
"""The (A, B, C, D) of "no linear controller" (no states, zero output)."""


class GtsData(NamedTuple):
    """Everything the declaration reads: plant parameters ``p``, design parameters ``pd``
    (both :class:`~gtsctl.params.ParamVector`), the :class:`GtsConfig` ``c`` and the
    linear controller ``lc = (A, B, C, D)`` (float arrays (n_c, n_c), (n_c, 5), (1, n_c),
    (1, 5); inputs r and x1..x4 or z1..z4) of the ``CTRL_LINEAR``/``CTRL_FL_LINEAR`` kinds."""

    p: tuple
    pd: tuple
    c: GtsConfig
    lc: tuple = NO_LINEAR


_GUARD_NAMES = {
    hg.G_MESH: "mesh torque reverses",
    hg.G_ZERO: "omega_m = 0",
    hg.G_LINE: "|omega_m| = v_sw",
    hg.G_JUMP: "friction jump appears",
    hg.G_BREAKAWAY: "breakaway (|A| = F_s)",
    hg.G_SLIP_UP: "slip + (Filippov exit)",
    hg.G_SLIP_DOWN: "slip - (Filippov exit)",
}


def _names(right: str, left: str) -> tuple:
    names = dict(_GUARD_NAMES)
    names[hg.G_RIGHT] = right
    names[hg.G_LEFT] = left
    return tuple(names[i] for i in range(hg.N_GUARDS))


def gts_many(X0, t_eval, PM, PD, R, c, lc, rtol, atol, max_step, max_nfev, max_event_rate, event_burst, state_limit,
             refine, ctl):
    """Serial batch: run k from X0[k] with plant parameters PM[k], design parameters PD[k]
    (rows in FIELDS order), reference R[k] and linear controller ``lc`` (X0 rows: plant and
    controller states).  Returns (Ys, OUTs, INFOs, switch counts)."""
    N = X0.shape[0]
    nt = t_eval.shape[0]
    Ys = np.full((N, X0.shape[1], nt), np.nan)
    OUTs = np.full((N, hg.N_OUTPUTS, nt), np.nan)
    INFOs = np.zeros((N, 12))
    switches = np.zeros(N, dtype=np.int64)
    for k in range(N):
        ck = GtsConfig(c.plant, c.friction, c.ctrl, c.tau0, R[k], c.k1, c.k2, c.k3, c.k4, c.M, c.tau_max,
                       c.sliding, c.sign_at_rest)
        d = GtsData(_pvec(PM[k]), _pvec(PD[k]), ck, lc)
        Y, OUT, CODES, EV_T, EV_META, INFO, _KNOTS = engine_run(X0[k], t_eval, t_eval[0], t_eval[nt - 1], d, rtol, atol,
                                                        max_step, max_nfev, max_event_rate, event_burst,
                                                        state_limit, refine, ctl)
        Ys[k] = Y
        OUTs[k] = OUT
        INFOs[k] = INFO
        n = 0
        for j in range(EV_META.shape[0]):
            if EV_META[j, 0] != EV_META[j, 1]:
                n += 1
        switches[k] = n
    return Ys, OUTs, INFOs, switches


_MODELS = {
    plant: HybridModel(
        name=plant, initial=hg.gts_initial, field=hg.gts_field, cfield=hg.gts_controller_field, direction=hg.gts_direction, guard=hg.gts_guard,
        transition=hg.gts_transition, code=hg.gts_code, outputs=hg.gts_outputs,
        guard_names=(_names("gap closes (q = alpha_r)", "gap closes (q = -alpha_l)") if plant == "hybrid4"
                     else _names("corner q = alpha_r", "corner q = -alpha_l")),
        output_names=hg.OUTPUT_NAMES, mode_name=hg.mode_name, many=gts_many)
    for plant in GTS_PLANTS
}


def gts_model(plant: str) -> HybridModel:
    """The declaration of ``plant`` ('smooth', 'hybrid4', 'physical')."""
    choice("plant", plant, GTS_PLANTS)
    return _MODELS[plant]


def gts_config(plant: str, friction: str, *, tau0: float = 0.0, design=None, r: float = 0.0,
               tau_max: float = math.inf, sliding: str = "stick", sign_at_rest: str = "zero",
               linear: str | None = None) -> GtsConfig:
    """The :class:`GtsConfig`: open loop (constant ``tau0`` [N m]) if
    ``design`` is None, else the FL law with the outer loop ``design`` (k, M) and reference ``r``.

    ``linear='torque'``: the torque is the data's linear controller on (r, x1..x4) (e.g. a
    PID); ``linear='fl'``: the FL law with the data's linear outer loop on (r, z1..z4).
    """
    if linear == "torque":
        ctrl, k, M = hg.CTRL_LINEAR, (0.0, 0.0, 0.0, 0.0), 0.0
    elif linear == "fl":
        ctrl, k, M = hg.CTRL_FL_LINEAR, (0.0, 0.0, 0.0, 0.0), 0.0
    elif linear is not None:
        raise GtsctlInputError(f"linear = {linear!r}; choose 'torque', 'fl' or None")
    elif design is None:
        ctrl, k, M = hg.CTRL_CONSTANT, (0.0, 0.0, 0.0, 0.0), 0.0
    else:
        ctrl, k, M = hg.CTRL_FL, tuple(float(v) for v in design.k), float(design.M)
    fr = FRICTION_CODES[friction] if plant == "physical" else FRICTION_TWO_LINE
    choice("sign_at_rest", sign_at_rest, SIGN_AT_REST)
    return GtsConfig(GTS_PLANTS[plant], fr, ctrl, float(tau0), float(r), k[0], k[1], k[2], k[3], M,
                     float(tau_max), hg.SLIDE_CROSS if sliding == "cross" else hg.SLIDE_STICK,
                     SIGN_AT_REST[sign_at_rest])


def gts_data(p, pd, c, lc=NO_LINEAR) -> GtsData:
    """:class:`GtsData` from parameter vectors, a config and a linear controller (A, B, C, D)."""
    return GtsData(p, pd, c, tuple(np.ascontiguousarray(m, dtype=float) for m in lc))


def resolve_backend(requested: str) -> str:
    """'numba' or 'scipy' for 'auto' / 'numba' / 'scipy' (auto: numba if installed, else a warning).

    Shares the "numba is missing" state of :mod:`gtsctl.simulation.compile` (one warning).
    """
    from gtsctl.simulation import compile as _compile

    if requested not in ("auto", "numba", "scipy"):
        raise GtsctlInputError(f"backend = {requested!r}; choose 'auto', 'numba' or 'scipy'")
    if requested == "scipy":
        return "scipy"
    if not _compile._NO_NUMBA and not _compile.numba_available():
        _compile._NO_NUMBA = True
        if requested == "auto":
            warnings.warn("numba is not installed: the event-exact engine falls back to scipy solve_ivp "
                          "(about 100x slower); install it with pip install 'gtsctl[fast]'",
                          UserWarning, stacklevel=3)
    if _compile._NO_NUMBA:
        if requested == "numba":
            raise GtsctlInputError("backend = 'numba' but numba is not installed (pip install 'gtsctl[fast]')")
        return "scipy"
    return "numba"


def run_gts(model: HybridModel, d, x0, t_eval, t0: float, t_final: float, *, backend: str, method: str = "RK45",
            rtol: float = 1e-10, atol: float = 1e-12, max_step: float = math.inf, max_nfev: int = 10**6,
            max_event_rate: float = 1000.0, event_burst: int = 50, state_limit: float = 1e8,
            refine: bool = True) -> RawRun:
    """Run ``model`` with data ``d`` on ``backend`` ('numba': compiled RK45; 'scipy': solve_ivp ``method``).

    The compiled run goes through :func:`~gtsctl.simulation.hybrid.worker.call_interruptible`
    (a worker thread: Ctrl-C stops it at once) with the wall-clock budget and progress
    callback of :func:`~gtsctl.simulation.hybrid.worker.engine_limits`; a spent budget is
    status ST_ABORTED with ``detail`` naming it.
    """
    if backend == "scipy":
        from gtsctl.simulation.hybrid.scipy_backend import run_scipy

        return run_scipy(model, d, x0, t_eval, t0, t_final, method=method, rtol=rtol, atol=atol, max_step=max_step,
                         max_nfev=max_nfev, max_event_rate=max_event_rate, event_burst=event_burst,
                         state_limit=state_limit, refine=refine)
    from gtsctl.simulation.hybrid.compiled import compile_model
    from gtsctl.simulation.hybrid.worker import ABORT_INTERRUPT, call_interruptible, current_limits, new_control

    K = compile_model(model)
    ctl = new_control()
    wall, progress = current_limits()
    args = (np.ascontiguousarray(x0, dtype=float), np.ascontiguousarray(t_eval, dtype=float), float(t0),
            float(t_final), d, float(rtol), float(atol), float(max_step), int(max_nfev), float(max_event_rate),
            int(event_burst), float(state_limit), bool(refine), ctl)
    Y, OUT, CODES, EV_T, EV_META, INFO, KNOTS = call_interruptible(K.run, args, ctl, wall, progress)
    n = int(INFO[5])
    events = [(float(EV_T[j]), int(EV_META[j, 0]), int(EV_META[j, 1]), int(EV_META[j, 2]))
              for j in range(EV_T.shape[0])]
    status = int(INFO[0])
    if status == ST_ABORTED and ctl[0] == ABORT_INTERRUPT:  # stopped by SIGINT/SIGTERM, whose handler did not raise
        raise KeyboardInterrupt("gtsctl: compiled engine run interrupted")
    detail = f"max_wall_time = {wall:g} s" if status == ST_ABORTED else ""
    return RawRun(np.asarray(t_eval)[:n], Y[:, :n], OUT[:, :n], CODES[:n], events, status, float(INFO[3]),
                  int(INFO[4]), int(INFO[1]), int(INFO[2]), (float(INFO[8]), int(INFO[9])), "numba",
                  steps=(int(INFO[10]), int(INFO[11])), knots=np.asarray(KNOTS, dtype=float), detail=detail)


def python_controller(fn):
    """A Python callback tau = fn(t, x) in the place of the declaration's controller kernel."""
    def controller_torque(t, x, d):
        tau = float(fn(t, np.array(x[:4], dtype=float)))
        if not math.isfinite(tau):
            raise GtsctlNumericalError(f"controller returned tau = {tau!r} at t = {t!r} s")
        return tau, 0
    return controller_torque


def failure_message(raw, model, d, nfev_limit: int, state_limit: float, max_event_rate: float,
                    event_burst: int) -> str:
    """One line on how a back end's run of ``model`` with data ``d`` ended (``raw``: a
    :class:`~gtsctl.simulation.hybrid.model.RawRun`)."""
    where = f"in mode {describe_mode(model.code(raw.mode, d))!r}"
    if raw.status == ST_OK:
        return f"reached t_final = {raw.t[-1]:g} s" if raw.t.size else "reached t_final"
    if raw.status == ST_CHATTER:
        t0, n = raw.window
        window = event_burst / max_event_rate
        names = collections.Counter(model.guard_names[e[3]] for e in raw.events[-event_burst:])
        return (f"chattering/Zeno: {n} events within {raw.t_stop - t0:.3g} s before t = {raw.t_stop:.9g} s "
                f"(limit {event_burst} per {window:g} s; max_event_rate = {max_event_rate:g}/s); guards: "
                + ", ".join(f"{k} x{v}" for k, v in names.most_common()))
    if raw.status == ST_DIVERGED:
        x = f": x = {raw.detail}" if raw.detail else ""
        return (f"the state diverged at t = {raw.t_stop:.6g} s{x} is not finite or beyond {state_limit:g} (or its "
                f"derivative is not finite: e.g. an overflow, or the FL law singular), {where}")
    if raw.status == ST_BUDGET:
        return (f"solver crawling: {nfev_limit} right-hand-side evaluations used before t_final, {where} after "
                f"t = {raw.t_stop:.9g} s; a discontinuity that is no guard (e.g. inside the controller) or a stiff "
                "segment; raise max_nfev to insist")
    if raw.status == ST_ABORTED:
        return (f"wall-clock budget {raw.detail} spent at t = {raw.t_stop:.6g} s of the run, {where}; raise it "
                "(SolverOptions(max_wall_time=...), gtsctl.simulation.hybrid.worker.engine_limits) or shorten t_final")
    if raw.status == ST_STEP_TOO_SMALL:
        why = f": {raw.detail}" if raw.detail else ": the step size underflowed (10 ulp of t)"
        return f"solver failed at t = {raw.t_stop:.9g} s {where}{why}"
    return f"bad initial state (status {raw.status})"
