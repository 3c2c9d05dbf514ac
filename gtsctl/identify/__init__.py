"""Grey-box identification of the gearbox from a measured record (issue 20).

One idea per module: :mod:`~gtsctl.identify.record` (a record: loading, checking),
:mod:`~gtsctl.identify.fit` (the residual on the event-exact engine and the least-squares
fit), :mod:`~gtsctl.identify.result` (the result: table, correlations, identifiability,
plot, TOML), :mod:`~gtsctl.identify.design` (excitations, synthetic records, the intervals
to expect before measuring).
"""

from gtsctl.identify.design import excitation, expected_intervals, synthesize
from gtsctl.identify.fit import default_free, fit_record, simulate_record
from gtsctl.identify.record import Record, load_record, record_from_arrays
from gtsctl.identify.result import FitResult

__all__ = ["Record", "load_record", "record_from_arrays", "fit_record", "simulate_record", "default_free",
           "FitResult", "excitation", "synthesize", "expected_intervals"]
