"""``gtsctl sweep``: a parameter sweep or Monte Carlo study from a TOML spec, resumable."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gtsctl.errors import GtsctlInputError
from gtsctl.sweep.run import MAX_WORKERS  # light: numpy and the spec, no numerics
from ._common import plot_file, print_json, writable_path

__all__ = ["add_parser", "run"]

EPILOG = """\
example:
  gtsctl sweep examples/sweep_gap_jl.toml --out out/sweep --workers 2
  gtsctl sweep examples/sweep_gap_jl.toml --out out/sweep --resume      # after an interruption
  gtsctl sweep examples/sweep_gap_jl.toml --out out/dask --dask tcp://127.0.0.1:8786

The folder gets manifest.json, chunks/c*.npz (one per chunk, written atomically),
summary.json, and the plot of the spec's [plot] table.  Load it with
gtsctl.sweep.load_results(DIR).  See docs/sweeps.md for the spec.
"""


def _workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 1 <= value <= MAX_WORKERS:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer in [1, {MAX_WORKERS}]")
    return value


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="parameter sweep / Monte Carlo from a TOML spec: process pool or Dask, resumable, with progress",
        description="Run the study of SPEC.toml (closed-loop step metrics, or limit cycles) at every point of "
                    "its parameter grid / seeded draws; write the results chunk by chunk to --out.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("spec", metavar="SPEC.toml", help="the sweep specification (docs/sweeps.md)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="results folder (default: ./<spec name>-sweep)")
    p.add_argument("--workers", type=_workers, default=1, metavar="N",
                   help="local worker processes (default 1: this process)")
    p.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="send the chunks to the dask.distributed scheduler at ADDRESS (pip install 'gtsctl[dask]')")
    p.add_argument("--resume", action="store_true",
                   help="finish the sweep already in --out (refused if the spec changed)")
    p.add_argument("--plot", type=plot_file, metavar="FILE.png", default=None,
                   help="write the plot here (default DIR/<plot.file or sweep.png> when the spec has a [plot] table; "
                        "without one: the first metric over the first one or two parameters)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar / lines on stderr")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gtsctl.sweep.run import execute, written_points
    from gtsctl.sweep.spec import load_spec

    spec = load_spec(args.spec)
    if args.plot:
        writable_path(args.plot, "--plot")
    out = Path(args.out) if args.out is not None else Path(f"{Path(args.spec).stem}-sweep")
    if args.out == "":
        raise GtsctlInputError("--out '' is an empty folder name")
    if args.dask is not None and args.workers != 1:
        raise GtsctlInputError("--workers and --dask exclude each other: the Dask cluster has its own workers")
    try:  # the CLI reads the table only for the plot, which takes a structured array: no pandas import
        res = execute(spec, out, workers=args.workers, dask=args.dask, resume=args.resume,
                      progress=not args.no_progress, as_frame=False)
    except KeyboardInterrupt:
        if not (out / "manifest.json").exists():  # interrupted before the first chunk: nothing was kept
            print("gtsctl sweep: interrupted before the first chunk was written; nothing was written",
                  file=sys.stderr)
            return 130
        print(f"gtsctl sweep: interrupted; {written_points(out)} of {spec.n_points} points are in {str(out)!r}: "
              "run the same command with --resume to finish", file=sys.stderr)
        return 130
    plot_path = None
    if spec.plot.get("x") or args.plot:
        plot_path = Path(args.plot) if args.plot else out / spec.plot.get("file", "sweep.png")
        names = spec.names  # without [plot]: the first metric over the first one or two parameters
        numeric = [m for m in spec.metrics if m != "sim_status"] or ["status"]
        default = {"x": names[0], "y": names[1] if len(names) > 1 else None, "value": numeric[0]}
        _plot(res.table, {**default, **spec.plot} if spec.plot.get("x") else default, plot_path)
    s = res.summary
    if args.json:
        print_json({**s, "folder": str(out), "plot": None if plot_path is None else str(plot_path)})
        return 0
    where = s["executor"] if args.dask else f"{s['workers']} worker(s)"
    print(f"gtsctl sweep: {s['n_points']} points ({s['failed']} failed, {s['invalid']} invalid), "
          f"{s['computed_now']} computed now in {s['elapsed_s']:.3g} s = {s['points_per_s'] or 0:.0f} points/s "
          f"({where}); results in {str(out)!r}" + (f"; plot {str(plot_path)!r}" if plot_path else ""))
    return 0


def _plot(table, plot: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gtsctl.sweep.plot import plot_sweep
    from ._common import save_figure

    fig, ax = plt.subplots(figsize=(7, 5))
    try:
        plot_sweep(table, plot["x"], plot.get("y"), plot["value"], ax=ax)
        fig.tight_layout()
        save_figure(fig, path, dpi=120)
    finally:
        plt.close(fig)
