"""VLN-CE navigation metrics as pure functions of a recorded episode.

Build a :class:`MetricInput` per finished episode, call :func:`compute_all` for a row of
``{metric name: value}``, and :func:`aggregate` the rows of a run. Add a metric by writing a
function of :class:`MetricInput` and one ``register(Metric(name, version, fn))`` line.
"""

from tampnav_bench.metrics.core import (
    FAILURE_ZERO_METRICS,
    METRICS,
    SUCCESS_DISTANCE,
    Geodesic,
    Metric,
    MetricInput,
    aggregate,
    compute_all,
    register,
    versions,
)
from tampnav_bench.metrics.dtw import FastDTWVariant, dtw, fastdtw_approx
from tampnav_bench.metrics.geometry import (
    STEP_LENGTH,
    densify,
    drop_consecutive_duplicates,
    path_length,
    subdivide,
)

__all__ = [
    "FAILURE_ZERO_METRICS",
    "METRICS",
    "STEP_LENGTH",
    "SUCCESS_DISTANCE",
    "FastDTWVariant",
    "Geodesic",
    "Metric",
    "MetricInput",
    "aggregate",
    "compute_all",
    "densify",
    "drop_consecutive_duplicates",
    "dtw",
    "fastdtw_approx",
    "path_length",
    "register",
    "subdivide",
    "versions",
]
