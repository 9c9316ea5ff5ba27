"""Simulation of any closed loop: single runs, batches, the compiled-code cache, metrics.

- :func:`simulate` / :class:`Trajectory`: one run (CVODES, RK4, DOPRI5 or DOP853).
- :func:`simulate_batch` / :class:`BatchResult` / :class:`Tolerance`: many runs
  in compiled C, with per-run statuses.
- :func:`integrate_adaptive` / :class:`AdaptiveRuns`: the adaptive Runge-Kutta
  pairs DOPRI5 and DOP853 with dense output, in compiled C (``adaptive.c``).
- :func:`compute_metrics` / :func:`metric_arrays` / :class:`Metrics`: swing-up
  and settling metrics (definitions in ``pendulum/simulation/_metrics.py``).
- The limits on what a run may ask for: :data:`MAX_OUTPUT_VALUES`,
  :data:`MAX_RK4_STEPS`, :data:`MAX_RUNS`, :data:`MAX_STEPS`; and the sane range of tolerances,
  :data:`MAX_TOLERANCE`, beyond which (or beyond RK4's stability limit,
  :func:`rk4_unstable`) a run warns with :class:`AccuracyWarning` and is "inaccurate".
"""

from pendulum.simulation._adaptive import (
    ADAPTIVE_FLAGS,
    ADAPTIVE_METHODS,
    RUN_STATUSES,
    AdaptiveRuns,
    adaptive_source,
    integrate_adaptive,
    openmp_available,
)
from pendulum.simulation._batch import (
    BATCH_METHODS,
    STATUSES,
    BatchResult,
    Tolerance,
    available_threads,
    simulate_batch,
)
from pendulum.simulation._cache import (
    CFLAGS,
    CompilerError,
    cache_dir,
    compiled_library,
    find_compiler,
    library_path,
    load_function,
    set_compile_notes,
)
from pendulum.simulation._compiled import MAX_FOLD, rk4_compiled, rk4_graph, rk4_numpy, rk4_source, track_events
from pendulum.simulation._limits import (
    MAX_OUTPUT_VALUES,
    MAX_RK4_STEPS,
    MAX_RUNS,
    MAX_STEPS,
    MAX_TOLERANCE,
    AccuracyWarning,
    check_output_size,
    rk4_unstable,
    tolerance_problems,
)
from pendulum.simulation._metrics import (
    METRIC_NAMES,
    Metrics,
    compute_metrics,
    energy_used,
    metric_arrays,
    metrics_at,
)
from pendulum.simulation._single import MAX_ANGLE, METHODS, Trajectory, rk4_grid, simulate, wrap_angle

__all__ = [
    "ADAPTIVE_FLAGS",
    "ADAPTIVE_METHODS",
    "BATCH_METHODS",
    "CFLAGS",
    "MAX_ANGLE",
    "MAX_FOLD",
    "MAX_OUTPUT_VALUES",
    "MAX_RK4_STEPS",
    "MAX_RUNS",
    "MAX_STEPS",
    "MAX_TOLERANCE",
    "METHODS",
    "METRIC_NAMES",
    "RUN_STATUSES",
    "STATUSES",
    "AccuracyWarning",
    "AdaptiveRuns",
    "BatchResult",
    "CompilerError",
    "Metrics",
    "Tolerance",
    "Trajectory",
    "adaptive_source",
    "available_threads",
    "cache_dir",
    "check_output_size",
    "compiled_library",
    "compute_metrics",
    "energy_used",
    "find_compiler",
    "integrate_adaptive",
    "library_path",
    "load_function",
    "metric_arrays",
    "metrics_at",
    "openmp_available",
    "rk4_compiled",
    "rk4_graph",
    "rk4_grid",
    "rk4_numpy",
    "rk4_source",
    "rk4_unstable",
    "set_compile_notes",
    "simulate",
    "simulate_batch",
    "tolerance_problems",
    "track_events",
    "wrap_angle",
]
