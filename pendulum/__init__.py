"""pendulum: the inverted pendulum on a cart under the unified swing-up controller.

A symbolic model (``derive/``, SymPy) is emitted as CasADi source
(``pendulum.generated``); this package turns it into checked numerics.
Importing it never imports SymPy.
"""

from pendulum.controller import GAIN_NAMES, Unified
from pendulum.functions import casadi_function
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

__all__ = [
    "GAIN_NAMES",
    "PARAM_NAMES",
    "STATE_NAMES",
    "Params",
    "Unified",
    "casadi_function",
    "closed_loop",
    "closed_loop_jacobian",
    "control_force",
    "dynamics",
    "energy",
    "energy_rate",
]

__version__ = "0.1.0"
