"""Parameter sweeps and Monte Carlo runs: a spec, chunks to a process pool or a Dask cluster, a resumable folder.

* :mod:`~gtsctl.sweep.spec` -- the TOML spec (study, parameters as grids or seeded distributions, metrics)
* :mod:`~gtsctl.sweep.studies` -- what a chunk computes (closed-loop step metrics; limit cycles)
* :mod:`~gtsctl.sweep.store` -- per-chunk ``.npz`` files and a manifest, written atomically
* :mod:`~gtsctl.sweep.run` -- :func:`run_sweep`: executors, progress, resume
* :mod:`~gtsctl.sweep.plot` -- a metric over two swept parameters, the sticking region marked

Example::

    from gtsctl.sweep import run_sweep
    table = run_sweep("examples/sweep_gap_jl.toml", out="out/sweep", workers=2)
"""

from gtsctl.sweep.plot import plot_sweep
from gtsctl.sweep.run import execute, run_sweep
from gtsctl.sweep.spec import SweepSpec, load_spec, parse_spec
from gtsctl.sweep.store import load_results

__all__ = ["run_sweep", "execute", "SweepSpec", "load_spec", "parse_spec", "load_results", "plot_sweep"]
