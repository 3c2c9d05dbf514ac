"""``gtsctl simulate --t-eval N --csv FILE``, its two parts side by side: the run, and the CSV text.

Run:  python benchmarks/csv_write.py [--points 1000000] [--dir /tmp]

In one process, on one result of ``gtsctl.simulate(t_eval=N)`` (the paper's scenario, smooth
plant, event engine), each writer once, in this order:

* ``blocks``: :func:`gtsctl.simulation.output.write_csv` (blocks of rows, one ``%`` each);
* ``rows``: the ``csv.writer`` row per sample it replaced (the same text, byte for byte);
* ``savetxt``: ``np.savetxt(fmt='%.17g')`` (round-trips too, but other text: ``2`` for ``2.0``);
* ``disk``: writing the text ``blocks`` made, already formatted: the disk's speed.

Goal (issue 18): the run <= 5 s, plus a CSV write at disk speed.  The ratios show where the
time goes: formatting 7 N shortest-repr doubles, not the disk.
"""

from __future__ import annotations

import argparse
import csv
import io
import os
import sys
import tempfile
import time

import numpy as np


def _rows_writer(res, fh) -> None:
    """The writer before issue 18: one csv.writer row per sample."""
    rows = np.column_stack([res.t, res.states.T, res.tau, res.mode])
    writer = csv.writer(fh)
    writer.writerow(("t", "theta_l", "omega_l", "theta_m", "omega_m", "tau", "mode"))
    for row in rows:
        writer.writerow([repr(float(v)) for v in row[:-1]] + [int(row[-1])])


def main(argv=None) -> int:
    import gtsctl
    from gtsctl.simulation.output import write_csv

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--dir", default=None, help="folder for the files (default: a temporary one)")
    args = ap.parse_args(argv)
    gtsctl.simulate(t_eval=11)  # compile or load the engine: not the run's time
    t0 = time.perf_counter()
    res = gtsctl.simulate(t_eval=args.points)
    t_run = time.perf_counter() - t0
    times = {}
    with tempfile.TemporaryDirectory(dir=args.dir, prefix="gtsctl-csv-") as tmp:
        def timed(name, fn):
            path = os.path.join(tmp, f"{name}.csv")
            t = time.perf_counter()
            fn(path)
            times[name] = time.perf_counter() - t
            return path

        blocks = timed("blocks", lambda path: write_csv(res, path))

        def rows(path):
            with open(path, "w", newline="", encoding="utf-8") as fh:
                _rows_writer(res, fh)

        same = open(timed("rows", rows), "rb").read() == open(blocks, "rb").read()
        timed("savetxt", lambda path: np.savetxt(path, np.column_stack([res.t, res.states.T, res.tau, res.mode]),
                                                 fmt="%.17g", delimiter=","))
        buf = io.StringIO(newline="")
        write_csv(res, buf)
        text = buf.getvalue()

        def disk(path):
            with open(path, "w", newline="", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())

        timed("disk", disk)
        size = os.path.getsize(blocks)
    print(f"machine: {os.cpu_count()} cpus, load average {os.getloadavg()[0]:.2f}; {args.points} points, "
          f"{size / 1e6:.0f} MB of CSV")
    print(f"gtsctl.simulate(t_eval={args.points})          {t_run:7.2f} s   (goal <= 5 s)")
    for name, what in (("blocks", "write_csv (blocks of rows)"), ("rows", "csv.writer row per sample (before)"),
                       ("savetxt", "np.savetxt fmt='%.17g'"), ("disk", "the same text, written and fsynced")):
        print(f"{what:42s} {times[name]:7.2f} s   {times[name] / times['disk']:6.1f} x disk")
    print(f"rows / blocks = {times['rows'] / times['blocks']:.2f}; the two texts identical: {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
