"""Simulation of any closed loop: single runs, batches, the methods, statuses and metrics.

- :func:`simulate` / :class:`Trajectory`: one run; :func:`simulate_batch` / :class:`BatchResult`:
  many runs in compiled C.  Both take the same ``method=`` (:data:`METHODS`; default
  :func:`default_method`) and end every run with one of :data:`STATUSES`, classified by a
  :class:`Tolerance`, with a message.
- :class:`Metrics` / :func:`compute_metrics` / :data:`METRIC_NAMES`: swing-up and settling metrics
  (definitions in ``pendulum/simulation/_metrics.py``); from the integrator's steps and dense output for
  the adaptive methods, so they do not depend on the output grid.
- The limits on what a run may ask for (:data:`MAX_OUTPUT_VALUES`, :data:`MAX_RK4_STEPS`,
  :data:`MAX_RUNS`, :data:`MAX_STEPS`, :data:`MAX_TOLERANCE`); :class:`AccuracyWarning` for settings
  that cannot give a meaningful result.
- The compiled code: :class:`CompilerError`, :func:`find_compiler`, :func:`cache_dir`.
"""

# Kept importable from here for the code that has not moved to the private modules yet (not public).
from pendulum.simulation._adaptive import (  # noqa: F401
    ADAPTIVE_FLAGS,
    ADAPTIVE_METHODS,
    RUN_STATUSES,
    AdaptiveRuns,
    adaptive_source,
    integrate_adaptive,
    openmp_available,
)
from pendulum.simulation._batch import BatchResult, simulate_batch
from pendulum.simulation._cache import (  # noqa: F401
    CFLAGS,
    CompilerError,
    cache_dir,
    compiled_library,
    find_compiler,
    library_path,
    load_function,
    set_compile_notes,
)
from pendulum.simulation._compiled import (  # noqa: F401
    MAX_FOLD,
    rk4_compiled,
    rk4_graph,
    rk4_numpy,
    rk4_source,
    track_events,
)
from pendulum.simulation._limits import (
    MAX_OUTPUT_VALUES,
    MAX_RK4_STEPS,
    MAX_RUNS,
    MAX_STEPS,
    MAX_TOLERANCE,
    AccuracyWarning,
    check_output_size,
    rk4_unstable,  # noqa: F401
    tolerance_problems,
)
from pendulum.simulation._methods import (
    DEFAULT_ATOL,
    DEFAULT_DT,
    DEFAULT_MAX_STEPS,
    DEFAULT_RTOL,
    METHODS,
    Method,
    default_method,
)
from pendulum.simulation._methods.rk4 import available_threads, rk4_grid
from pendulum.simulation._metrics import (
    METRIC_NAMES,
    Metrics,
    compute_metrics,
    energy_used,
    metric_arrays,
    metrics_at,  # noqa: F401
)
from pendulum.simulation._single import MAX_ANGLE, Trajectory, simulate
from pendulum.simulation._status import STATUSES, Tolerance, wrap_angle

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_DT",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RTOL",
    "MAX_ANGLE",
    "MAX_OUTPUT_VALUES",
    "MAX_RK4_STEPS",
    "MAX_RUNS",
    "MAX_STEPS",
    "MAX_TOLERANCE",
    "METHODS",
    "METRIC_NAMES",
    "STATUSES",
    "AccuracyWarning",
    "BatchResult",
    "CompilerError",
    "Method",
    "Metrics",
    "Tolerance",
    "Trajectory",
    "available_threads",
    "cache_dir",
    "check_output_size",
    "compute_metrics",
    "default_method",
    "energy_used",
    "find_compiler",
    "metric_arrays",
    "rk4_grid",
    "set_compile_notes",
    "simulate",
    "simulate_batch",
    "tolerance_problems",
    "wrap_angle",
]
