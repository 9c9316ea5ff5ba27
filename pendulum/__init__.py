"""pendulum: the inverted pendulum on a cart under the unified swing-up controller.

A symbolic model (``derive/``, SymPy) is emitted as CasADi source
(``pendulum.generated``); this package turns it into checked numerics.
Importing it never imports SymPy.
"""

from pendulum.admissible import admissible_intervals, is_admissible
from pendulum.batch import STATUSES, BatchResult, Tolerance, simulate_batch
from pendulum.cases import CASES, Case, paper_case
from pendulum.controller import GAIN_NAMES, Unified
from pendulum.descartes_rule import DescartesResult, descartes
from pendulum.errors import PendulumError, SimulationError
from pendulum.functions import casadi_function
from pendulum.gains import GainSearch, search_gains
from pendulum.linearization import charpoly, eigenvalues, linearize
from pendulum.metrics import Metrics
from pendulum.model import (
    STATE_NAMES,
    closed_loop,
    closed_loop_jacobian,
    control_force,
    dynamics,
    energy,
    energy_rate,
)
from pendulum.params import PARAM_NAMES, Params
from pendulum.routh_hurwitz import HurwitzResult, hurwitz
from pendulum.simulation import Trajectory, simulate, wrap_angle

__all__ = [
    "CASES",
    "GAIN_NAMES",
    "PARAM_NAMES",
    "STATE_NAMES",
    "STATUSES",
    "BatchResult",
    "Case",
    "DescartesResult",
    "GainSearch",
    "HurwitzResult",
    "Metrics",
    "Params",
    "PendulumError",
    "SimulationError",
    "Tolerance",
    "Trajectory",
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
    "paper_case",
    "search_gains",
    "simulate",
    "simulate_batch",
    "wrap_angle",
]

__version__ = "0.1.0"
