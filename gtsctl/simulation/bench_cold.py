"""The first call, measured like the run time: cold compile, warm-cache start and warm call.

:func:`run_cold_bench` (``gtsctl bench --cold``) starts fresh Python processes, side by side
for each configuration of :data:`CONFIGS`:

``cold``
    an empty kernel cache (``GTSCTL_CACHE_DIR`` and ``NUMBA_CACHE_DIR`` set to a new folder):
    the first call compiles; its wall time and the process's peak memory (ru_maxrss);
``cached``
    a second process on the same folder: the first call loads the compiled code;
``warm``
    the second call inside that process: the run itself.

Each process also reports its import time and whether the one-line compile notice
(:func:`gtsctl.simulation.kernel_cache.compile_notice`) appeared on stderr.  The command
line ``gtsctl simulate --plant hybrid4 --json`` is timed the same way, as a whole process.
The machine, its CPU count and its load average are recorded with the figures.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

__all__ = ["CONFIGS", "run_cold_bench", "cold_table"]

CONFIGS = {
    "hybrid4": "gtsctl.simulate(plant='hybrid4')",
    "physical, Stribeck": "gtsctl.simulate(plant='physical', friction='stribeck')",
    "smooth": "gtsctl.simulate(plant='smooth')",
    "PID limit-cycle loop": ("gtsctl.simulate_pid_loop(gtsctl.PIDLoop(gtsctl.TABLE1, gtsctl.PIDGains(1.0, 0.2, 0.02)),"
                             " t_final=20.0)"),
    "user's ct.ss outer loop": ("gtsctl.simulate(plant='hybrid4', outer_loop=ct.ss([], [], [], "
                                "[[81.0, -81.0, -108.0, -54.0, -12.0]], inputs=5, outputs=1))"),
}
"""Configuration name -> the call a fresh process times (``gtsctl`` and ``ct`` imported).

The ``ct.ss`` outer loop is the paper's static law v = 81 r - [81, 108, 54, 12] z as a
user would hand it over (eq. 29, k and M of eq. 31)."""

_CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
import gtsctl
import control as ct
t1 = time.perf_counter()
call = lambda: {call}
res = call()
t2 = time.perf_counter()
call()
t3 = time.perf_counter()
print(json.dumps({{"import_s": t1 - t0, "first_call_s": t2 - t1, "warm_call_s": t3 - t2,
                  "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}}))
"""


def _child(code: str, env: dict, timeout: float) -> dict:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        from gtsctl.errors import GtsctlNumericalError

        last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise GtsctlNumericalError(f"cold-start measurement failed: {last}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process_s"] = wall
    out["notice"] = "gtsctl: compiling" in proc.stderr
    return out


def _cli(env: dict, timeout: float) -> dict:
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    code = "import sys; from gtsctl.cli import main; sys.exit(main(['simulate', '--plant', 'hybrid4', '--json']))"
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        from gtsctl.errors import GtsctlNumericalError

        raise GtsctlNumericalError(f"cold-start measurement of the CLI failed: {proc.stderr.strip()[-200:]}")
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return {"process_s": wall, "notice": "gtsctl: compiling" in proc.stderr,
            "maxrss_mb": peak / 1024 if peak > before else None,
            "theta_l_final": json.loads(proc.stdout)["load_angle_final"]}


def run_cold_bench(configs=None, timeout: float = 900.0, cli: bool = True, progress=None) -> dict:
    """Cold compile, warm-cache first call and warm call of each configuration, in fresh processes.

    Parameters
    ----------
    configs : iterable of str, optional
        Names of :data:`CONFIGS` (default: all).
    timeout : float
        Limit of one process [s].
    cli : bool
        Also time ``gtsctl simulate --plant hybrid4 --json`` as a process, cold and cached.
    progress : callable, optional
        Called with one line after each measurement (the CLI prints it on stderr: the
        whole run takes minutes).

    Returns
    -------
    dict
        ``configs``: name -> {``cold``, ``cached``} (each: ``import_s``, ``first_call_s``,
        ``warm_call_s``, ``maxrss_mb``, ``process_s``, ``notice``); ``cli``: {``cold``,
        ``cached``}; ``machine`` (:func:`gtsctl.simulation.bench.machine_info`) and
        ``load_before`` / ``load_after`` (1-minute load averages).

    Raises
    ------
    gtsctl.errors.GtsctlNumericalError
        If a process fails.

    See Also
    --------
    cold_table : the Markdown table of the README.
    gtsctl.simulation.warmup.warmup : compiles ahead of time.

    Examples
    --------
    The whole measurement compiles once per configuration (minutes); its shape, on a
    configuration measured in a test (tests/test_bench_cold.py)::

        d = run_cold_bench(["hybrid4"], cli=False)
        d["configs"]["hybrid4"]["cold"]["first_call_s"]     # compile + first run [s]

    >>> sorted(CONFIGS)[:2]
    ['PID limit-cycle loop', 'hybrid4']
    """
    from gtsctl.simulation.bench import machine_info

    names = list(CONFIGS if configs is None else configs)
    unknown = [n for n in names if n not in CONFIGS]
    if unknown:
        from gtsctl.errors import GtsctlInputError

        raise GtsctlInputError(f"cold-start configuration {unknown[0]!r}; choose from {', '.join(CONFIGS)}")
    load_before = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    out: dict = {"configs": {}, "machine": machine_info(), "load_before": load_before}
    base = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "GTSCTL_CACHE_DIR")}
    say = progress or (lambda line: None)
    for name in names:
        with tempfile.TemporaryDirectory(prefix="gtsctl-cold-") as folder:
            env = dict(base, GTSCTL_CACHE_DIR=os.path.join(folder, "gtsctl"), NUMBA_CACHE_DIR=os.path.join(folder, "numba"))
            code = _CHILD.format(call=CONFIGS[name])
            cold = _child(code, env, timeout)
            say(f"{name}: cold first call {cold['first_call_s']:.1f} s, {cold['maxrss_mb']:.0f} MB")
            out["configs"][name] = {"cold": cold, "cached": _child(code, env, timeout)}
    if cli:
        with tempfile.TemporaryDirectory(prefix="gtsctl-cold-") as folder:
            env = dict(base, GTSCTL_CACHE_DIR=os.path.join(folder, "gtsctl"), NUMBA_CACHE_DIR=os.path.join(folder, "numba"))
            cold = _cli(env, timeout)
            say(f"gtsctl simulate as a process: cold {cold['process_s']:.1f} s")
            out["cli"] = {"cold": cold, "cached": _cli(env, timeout)}
    out["load_after"] = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    return out


def cold_table(d: dict) -> str:
    """The figures of :func:`run_cold_bench` as a Markdown table (the README's).

    Parameters
    ----------
    d : dict
        What :func:`run_cold_bench` returned.

    Returns
    -------
    str

    See Also
    --------
    run_cold_bench

    Examples
    --------
    >>> row = {"import_s": 1.0, "first_call_s": 20.0, "warm_call_s": 0.01, "maxrss_mb": 400.0,
    ...        "process_s": 22.0, "notice": True}
    >>> print(cold_table({"configs": {"hybrid4": {"cold": row, "cached": dict(row, first_call_s=0.5,
    ...                    process_s=2.5, notice=False)}}}).splitlines()[2])
    | hybrid4 | 20.0 s, 400 MB (notice: yes) | 0.50 s (process 2.5 s) | 10.0 ms |
    """
    lines = ["| configuration | cold: compile + first call, peak memory | warm cache: first call (whole process) "
             "| warm call |", "|---|---|---|---|"]
    for name, r in d["configs"].items():
        cold, cached = r["cold"], r["cached"]
        lines.append(f"| {name} | {cold['first_call_s']:.1f} s, {cold['maxrss_mb']:.0f} MB "
                     f"(notice: {'yes' if cold['notice'] else 'no'}) | {cached['first_call_s']:.2f} s "
                     f"(process {cached['process_s']:.1f} s) | {cached['warm_call_s'] * 1e3:.1f} ms |")
    if "cli" in d:
        c, w = d["cli"]["cold"], d["cli"]["cached"]
        mem = f", {c['maxrss_mb']:.0f} MB" if c.get("maxrss_mb") else ""
        lines.append(f"| `gtsctl simulate --plant hybrid4 --json` (whole process) | {c['process_s']:.1f} s{mem} "
                     f"(notice: {'yes' if c['notice'] else 'no'}) | {w['process_s']:.2f} s | |")
    return "\n".join(lines)
