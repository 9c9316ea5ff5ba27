"""Studies of the paper's claims at scale, as labelled sweeps returning ``xarray.Dataset``.

- :func:`basin` / :func:`basin_monte_carlo`: the basin of attraction of
  upright over a plane of initial states, or sampled in a 4-D box (success
  rate with a 95 % :func:`wilson_interval`);
- :func:`robustness` / :func:`robustness_monte_carlo`: the gains fixed, the
  plant varied; the local conditions (:func:`pendulum.is_admissible`) against
  the simulated swing-up;
- :func:`limits` / :func:`smallest_force`: force and track limits;
- :func:`optimal`: the least swing-up time (optimal control) over force limits and track lengths;
- :func:`save` / :func:`load`: netCDF or zarr; :func:`plot_study` and one
  figure function per study.

Every study takes its own arguments (which runs), one ``settings``
(:class:`RunSettings`: horizon, plant, controller, tolerances, method, limits,
chunk size; how each run is simulated and judged) and the execution keywords
``executor``, ``chunk_timeout`` and ``progress`` (where the runs go, and how
the caller waits for them).  It runs through :func:`pendulum.simulate_batch`
in chunks, locally or on any ``concurrent.futures.Executor``, with the same
result either way; every wait on an executor is bounded (``chunk_timeout``)
and a dask cluster that loses its scheduler or all its workers fails the study
with :class:`ClusterError`.  The per-run variables and the success rule are
defined in ``pendulum/studies/_runs.py``.

Every study runs on the plant of ``RunSettings.params``: the cart-pole by default, or any plant of
:func:`pendulum.plants` with a controller of that plant (``RunSettings(params=pendulum.plant("furuta").Params(),
controller=pendulum.FurutaUnified())``); names, units and defaults follow from the plant
(``pendulum/studies/_plants.py``), and ``attrs["plant_name"]`` records it.

One :class:`Study` entry per study in :data:`REGISTRY` names its function,
figure, command-line options and docs page: ``pendulum study <name>``,
:func:`plot_study` and :func:`load`'s check follow from it, so a new study is
one module and one :func:`register_study` call.
"""

from pendulum.studies._basin import DEFAULT_BOX, PLANE_RANGES, basin, basin_monte_carlo
from pendulum.studies._figures import basin_figure, limits_figure, optimal_figure, robustness_figure
from pendulum.studies._io import (
    FORMATS,
    check_study_path,  # noqa: F401  (shared with pendulum.commands, not public)
    load,
    save,
)
from pendulum.studies._limits import DEFAULT_U_MAX, DEFAULT_X_MAX, limits, smallest_force
from pendulum.studies._optimal import optimal
from pendulum.studies._registry import REGISTRY, Study, plot_study, register_study
from pendulum.studies._robustness import (
    PAPER_START,
    VARIABLE_PARAMS,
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
    wilson_interval,
)

#: The built-in studies by name (``attrs["study"]`` of their Datasets): the names of :data:`REGISTRY` at import.
STUDIES: tuple[str, ...] = tuple(REGISTRY)

# Imported above but not in __all__ (shared with pendulum.commands, not the public API): check_study_path.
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
    "REGISTRY",
    "RUN_VARIABLES",
    "STUDIES",
    "VARIABLE_PARAMS",
    "ClusterError",
    "RunSettings",
    "Study",
    "basin",
    "basin_figure",
    "basin_monte_carlo",
    "limits",
    "limits_figure",
    "load",
    "optimal",
    "optimal_figure",
    "plot_study",
    "register_study",
    "robustness",
    "robustness_figure",
    "robustness_monte_carlo",
    "save",
    "smallest_force",
    "wilson_interval",
]
