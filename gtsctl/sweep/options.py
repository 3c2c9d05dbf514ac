"""The options of each study kind (the ``[study]`` table of a sweep spec), their defaults and metrics.

Closed loop: the paper's scenario by default (x0 = [2, 0.5, 10, 1], r = 2, 10 s, poles -3) on
1001 output samples, the fast path's tolerances.  Limit cycle: the PID loop of
:class:`gtsctl.limit_cycles.pid_loop.PIDLoop` from rest, r = 1, 200 s.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from gtsctl.errors import GtsctlInputError
from gtsctl.models.registry import FRICTION_MODELS, PLANT_KINDS
from gtsctl.models.scenario import PAPER_POLES, PAPER_REFERENCE, PAPER_T_FINAL, PAPER_X0
from gtsctl.models.registry import DEFAULT_ATOL, DEFAULT_RTOL

__all__ = ["STUDIES", "METRICS", "EXTRA_PARAMETERS", "STUDY_KEYS"]

STUDIES = ("closed-loop", "limit-cycle")
METRICS = {
    "closed-loop": ("final_error", "abs_final_error", "settling_time", "peak_torque", "final_omega_m", "stuck",
                    "mode_changes", "switch_count", "event_count", "nfev"),
    "limit-cycle": ("n_predicted", "pred_amplitude", "pred_omega", "pred_bias", "pred_stable",
                    "sim_status", "sim_amplitude", "sim_omega", "sim_mean", "rel_err_amplitude", "rel_err_omega"),
}
"""Metrics each study can record (see :mod:`gtsctl.sweep.studies` for their definitions)."""
_SIM_METRICS = {"sim_status", "sim_amplitude", "sim_omega", "sim_mean", "rel_err_amplitude", "rel_err_omega"}
_PRED_METRICS = {"n_predicted", "pred_amplitude", "pred_omega", "pred_bias", "pred_stable",
                 "rel_err_amplitude", "rel_err_omega"}
EXTRA_PARAMETERS = {
    "closed-loop": {"gap": "alpha_r = alpha_l [rad]", "r": "step reference [rad]"},
    "limit-cycle": {"gap": "alpha_r = alpha_l [rad]", "stiffness": "k_r = k_l [N m/rad]", "r": "reference [rad]",
                    "kp": "PID gain [N m/rad]", "ki": "PID gain [N m/(rad s)]", "kd": "PID gain [N m s/rad]"},
}
"""Parameters besides the gearbox fields (and ``<field>_error``: plant field = base (1 + e))."""
STUDY_KEYS = {
    "closed-loop": ("kind", "plant", "friction", "design", "poles", "tau_max", "x0", "r", "t_final", "points",
                    "rtol", "atol", "stick_speed", "stick_error", "metrics"),
    "limit-cycle": ("kind", "kp", "ki", "kd", "friction", "v_stick", "r", "x0", "predict", "simulate", "t_final",
                    "max_nfev", "metrics"),
}
_LC_FRICTIONS = ("viscous", "stribeck", "two-line")

def _err(key: str, text: str) -> GtsctlInputError:
    return GtsctlInputError(f"{key}: {text}")


def _number(key: str, value: Any, *, positive: bool = False, integer: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _err(key, f"{value!r} is not a number")
    if integer and (not isinstance(value, int)):
        raise _err(key, f"{value!r} is not an integer")
    if not math.isfinite(value):
        raise _err(key, f"{value!r} is not finite")
    if positive and not value > 0:
        raise _err(key, f"{value!r} must be > 0")
    return value


def _unknown(key: str, given: Mapping, known) -> None:
    extra = [k for k in given if k not in known]
    if extra:
        where = f"{key}.{extra[0]}" if key else extra[0]
        raise _err(where, f"unknown key; known: {', '.join(known)}")


def _study_options(kind: str, s: Mapping) -> dict:
    """Validated study options with their defaults (the paper's scenario for the closed loop)."""
    o: dict[str, Any] = {}
    if kind == "closed-loop":
        o["plant"] = s.get("plant", "hybrid4")
        if o["plant"] not in PLANT_KINDS:
            raise _err("study.plant", f"{o['plant']!r}; choose one of {', '.join(PLANT_KINDS)}")
        default_fr = "viscous" if o["plant"] == "physical" else "two-line"
        o["friction"] = s.get("friction", default_fr)
        if o["friction"] not in FRICTION_MODELS:
            raise _err("study.friction", f"{o['friction']!r}; choose one of {', '.join(FRICTION_MODELS)}")
        if o["plant"] != "physical" and o["friction"] not in ("viscous", "two-line"):
            raise _err("study.friction", f"{o['friction']!r} applies to the physical plant only")
        o["design"] = s.get("design", "nominal")
        if o["design"] not in ("nominal", "matched"):
            raise _err("study.design", f"{o['design']!r}; choose nominal or matched")
        poles = s.get("poles", [float(p) for p in PAPER_POLES])
        poles = poles if isinstance(poles, list) else [poles]
        if len(poles) not in (1, 4):
            raise _err("study.poles", f"{poles!r} must be one pole (repeated 4 times) or 4 poles")
        o["poles"] = [_number("study.poles", p) for p in poles]
        if not all(p < 0 for p in o["poles"]):
            raise _err("study.poles", f"{poles!r} must all be < 0 (a stable outer loop)")
        tau_max = s.get("tau_max", math.inf)
        if isinstance(tau_max, bool) or not isinstance(tau_max, (int, float)) or not tau_max > 0:
            raise _err("study.tau_max", f"{tau_max!r} must be > 0 [N m] (inf: no limit)")
        o["tau_max"] = float(tau_max)
        o["t_final"] = float(_number("study.t_final", s.get("t_final", PAPER_T_FINAL), positive=True))
        o["points"] = int(_number("study.points", s.get("points", 1001), integer=True))
        if not 2 <= o["points"] <= 100_000:
            raise _err("study.points", f"{o['points']!r} must be in [2, 100000]")
        o["rtol"] = float(_number("study.rtol", s.get("rtol", DEFAULT_RTOL), positive=True))
        o["atol"] = float(_number("study.atol", s.get("atol", DEFAULT_ATOL), positive=True))
        if not o["rtol"] < 1:
            raise _err("study.rtol", f"{o['rtol']!r} must be in [1e-14, 1)")
        o["stick_speed"] = float(_number("study.stick_speed", s.get("stick_speed", 1e-3), positive=True))
        o["stick_error"] = float(_number("study.stick_error", s.get("stick_error", 1e-3), positive=True))
        x0_default, r_default = list(PAPER_X0), PAPER_REFERENCE
    else:
        for g in ("kp", "ki", "kd"):
            if g in s:
                o[g] = float(_number(f"study.{g}", s[g]))
        o["friction"] = s.get("friction", "viscous")
        if o["friction"] not in _LC_FRICTIONS:
            raise _err("study.friction", f"{o['friction']!r}; choose one of {', '.join(_LC_FRICTIONS)}")
        o["v_stick"] = float(_number("study.v_stick", s.get("v_stick", 1e-6)))
        if o["v_stick"] < 0:
            raise _err("study.v_stick", f"{o['v_stick']!r} must be >= 0 [rad/s]")
        for k in ("predict", "simulate"):
            o[k] = s.get(k, k == "predict")
            if not isinstance(o[k], bool):
                raise _err(f"study.{k}", f"{o[k]!r} must be true or false")
        if not (o["predict"] or o["simulate"]):
            raise _err("study.predict", "predict and simulate are both false: nothing to compute")
        o["t_final"] = float(_number("study.t_final", s.get("t_final", 200.0), positive=True))
        if o["t_final"] > 1e5:
            raise _err("study.t_final", f"{o['t_final']!r} must be <= 1e5 s")
        from gtsctl.limit_cycles.detection import DEFAULT_MAX_NFEV, MAX_NFEV_LIMIT

        o["max_nfev"] = int(_number("study.max_nfev", s.get("max_nfev", DEFAULT_MAX_NFEV), integer=True))
        if not 1 <= o["max_nfev"] <= MAX_NFEV_LIMIT:
            raise _err("study.max_nfev", f"{o['max_nfev']!r} must be in [1, {MAX_NFEV_LIMIT:_}] (evaluations per point)")
        x0_default, r_default = [0.0, 0.0, 0.0, 0.0], 1.0
    x0 = s.get("x0", x0_default)
    if not (isinstance(x0, list) and len(x0) == 4):
        raise _err("study.x0", f"{x0!r} must be 4 numbers (theta_l, omega_l, theta_m, omega_m)")
    o["x0"] = [float(_number("study.x0", v)) for v in x0]
    from gtsctl.models.dynamics import STATE_LIMIT

    if max(abs(v) for v in o["x0"]) > STATE_LIMIT:  # as simulate(): every point would diverge at once
        raise _err("study.x0", f"{o['x0']!r} is beyond the state limit {STATE_LIMIT:g} [rad, rad/s]")
    o["r"] = float(_number("study.r", s.get("r", r_default)))
    return o


def _metrics(kind: str, study: Mapping, opts: dict) -> tuple:
    metrics = study.get("metrics", None)
    if metrics is None:
        metrics = list(METRICS[kind])
        if kind == "limit-cycle":
            metrics = [m for m in metrics if (m not in _SIM_METRICS or opts["simulate"])
                       and (m not in _PRED_METRICS or opts["predict"])]
    if not isinstance(metrics, list) or not metrics:
        raise _err("study.metrics", f"{metrics!r} must be a non-empty list of names")
    for m in metrics:
        if m not in METRICS[kind]:
            raise _err("study.metrics", f"unknown metric {m!r}; known: {', '.join(METRICS[kind])}")
        if kind == "limit-cycle" and m in _SIM_METRICS and not opts["simulate"]:
            raise _err("study.metrics", f"{m!r} needs study.simulate = true")
        if kind == "limit-cycle" and m in _PRED_METRICS and not opts["predict"]:
            raise _err("study.metrics", f"{m!r} needs study.predict = true")
    if len(set(metrics)) != len(metrics):
        raise _err("study.metrics", f"{metrics!r} names a metric twice")
    return tuple(metrics)
