"""pendulum: the inverted pendulum on a cart under the unified swing-up controller.

A symbolic model (``derive/``, SymPy) is emitted as CasADi source
(``pendulum.generated``); this package turns it into checked numerics.
Importing it never imports SymPy.  The subpackages follow the pipeline:

- :mod:`pendulum.model`: parameters, controllers (one protocol), the closed loop,
  the generated Functions;
- :mod:`pendulum.simulation`: single runs, batches, the compiled-code cache, metrics;
- :mod:`pendulum.stability`: linearisation, Descartes, Routh-Hurwitz, admissible
  gains, gain search, region figures;
- :mod:`pendulum.optimal`: optimal swing-up, trajectory LQR, nonlinear MPC;
- :mod:`pendulum.paper`: the paper's cases and figures.

Every plant derive/ emits from its specification (the cart-pole, the Furuta pendulum, the double
pendulum on a cart) is ``pendulum.plant(name)``; ``pendulum.plants()`` lists them.
"""

from pendulum.errors import PendulumError, SimulationError
from pendulum.model import (
    GAIN_NAMES,
    LQR,
    PARAM_NAMES,
    STATE_NAMES,
    CasadiController,
    Controller,
    EnergyLQR,
    FurutaUnified,
    LinearFeedback,
    Params,
    Plant,
    Unified,
    casadi_function,
    closed_loop,
    closed_loop_jacobian,
    control_force,
    dynamics,
    energy,
    energy_rate,
    load_plant,
    open_loop_linearization,
    plant,
    plants,
    statespace,
)
from pendulum.optimal import MPC, TrajectoryLQR
from pendulum.paper import CASES, Case, paper_case
from pendulum.simulation import (
    STATUSES,
    BatchResult,
    Metrics,
    Tolerance,
    Trajectory,
    simulate,
    simulate_batch,
    wrap_angle,
)
from pendulum.stability import (
    DescartesResult,
    GainSearch,
    HurwitzResult,
    admissible_intervals,
    charpoly,
    descartes,
    eigenvalues,
    hurwitz,
    is_admissible,
    linearize,
    search_gains,
)

__all__ = [
    "CASES",
    "GAIN_NAMES",
    "LQR",
    "MPC",
    "PARAM_NAMES",
    "STATE_NAMES",
    "STATUSES",
    "BatchResult",
    "CasadiController",
    "Case",
    "Controller",
    "DescartesResult",
    "EnergyLQR",
    "FurutaUnified",
    "GainSearch",
    "HurwitzResult",
    "LinearFeedback",
    "Metrics",
    "Params",
    "PendulumError",
    "Plant",
    "SimulationError",
    "Tolerance",
    "Trajectory",
    "TrajectoryLQR",
    "Unified",
    "admissible_intervals",
    "casadi_function",
    "charpoly",
    "closed_loop",
    "closed_loop_jacobian",
    "control_force",
    "descartes",
    "dynamics",
    "eigenvalues",
    "energy",
    "energy_rate",
    "hurwitz",
    "is_admissible",
    "linearize",
    "load_plant",
    "open_loop_linearization",
    "paper_case",
    "plant",
    "plants",
    "search_gains",
    "simulate",
    "simulate_batch",
    "statespace",
    "wrap_angle",
]

__version__ = "0.1.0"
