"""Studies of the paper's claims at scale, as labelled sweeps returning ``xarray.Dataset``.

- :func:`basin` / :func:`basin_monte_carlo`: the basin of attraction of
  upright over a plane of initial states, or sampled in a 4-D box (success
  rate with a 95 % :func:`wilson_interval`);
- :func:`robustness` / :func:`robustness_monte_carlo`: the gains fixed, the
  plant varied; the local conditions (:func:`pendulum.is_admissible`) against
  the simulated swing-up;
- :func:`limits` / :func:`smallest_force`: force and track limits;
- :func:`save` / :func:`load`: netCDF or zarr; :func:`plot_study` and one
  figure function per study.

Every study runs through :func:`pendulum.simulate_batch` (adaptive DOPRI5) in
chunks, locally or on any ``concurrent.futures.Executor`` (``executor=``),
with the same result either way; every wait on an executor is bounded
(``chunk_timeout``) and a dask cluster that loses its scheduler or all its
workers fails the study with :class:`ClusterError`.  The per-run variables and
the success rule are defined in ``pendulum/studies/_runs.py``.
"""

from pendulum.studies._basin import DEFAULT_BOX, PLANE_RANGES, basin, basin_monte_carlo, check_plane
from pendulum.studies._figures import basin_figure, limits_figure, plot_study, robustness_figure
from pendulum.studies._io import FORMATS, check_study_path, load, save
from pendulum.studies._limits import DEFAULT_U_MAX, DEFAULT_X_MAX, limits, smallest_force
from pendulum.studies._robustness import (
    PAPER_START,
    VARIABLE_PARAMS,
    check_spread,
    check_vary,
    robustness,
    robustness_monte_carlo,
)
from pendulum.studies._runs import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    MAX_STUDY_RUNS,
    RUN_VARIABLES,
    ClusterError,
    RunSettings,
    run_chunk,
    wilson_interval,
)

#: The studies by name (``attrs["study"]`` of their Datasets), as :func:`plot_study` dispatches.
STUDIES = ("basin", "basin_monte_carlo", "robustness", "robustness_monte_carlo", "limits")

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_BOX",
    "DEFAULT_RTOL",
    "DEFAULT_U_MAX",
    "DEFAULT_X_MAX",
    "FORMATS",
    "MAX_STUDY_RUNS",
    "PAPER_START",
    "PLANE_RANGES",
    "RUN_VARIABLES",
    "STUDIES",
    "VARIABLE_PARAMS",
    "ClusterError",
    "RunSettings",
    "basin",
    "basin_figure",
    "basin_monte_carlo",
    "check_plane",
    "check_spread",
    "check_study_path",
    "check_vary",
    "limits",
    "limits_figure",
    "load",
    "plot_study",
    "robustness",
    "robustness_figure",
    "robustness_monte_carlo",
    "run_chunk",
    "save",
    "smallest_force",
    "wilson_interval",
]
