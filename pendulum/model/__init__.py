"""The model: plant parameters, controllers, the closed loop and the generated Functions.

Controllers implement one protocol (:class:`Controller`; see
``pendulum/model/_controllers.py``): a name, gain names, the gains as a
vector, the CasADi law ``(state, gains, params) -> u``, a way to swap the
gains, the commanded cart position and the name of its emitted analysis.
:class:`Unified` is law (9); :class:`FurutaUnified` its analogue on the Furuta pendulum;
:class:`EnergyLQR` the energy swing-up with an LQR catch (the standard alternative);
:class:`CasadiController` wraps a law of your own.
"""

from pendulum.model._closed_loop import ClosedLoop, closed_loop_of

# Checks and helpers the other subpackages share: importable from here, not part of the public API (__all__).
from pendulum.model._controllers import (  # noqa: F401
    GAIN_NAMES,
    CasadiController,
    Controller,
    LinearFeedback,
    SampledController,
    Unified,
    check_controller,
    check_plants_match,
    controller_plant,
    gain_rows,
    is_sampled_only,
    reference_gain,
    x_refs,
)
from pendulum.model._dynamics import (
    OPEN_LOOP_EQUILIBRIA,
    closed_loop,
    closed_loop_jacobian,
    control_force,
    dynamics,
    energy,
    energy_rate,
    open_loop_linearization,
)
from pendulum.model._energy_lqr import ENERGY_LQR_GAIN_NAMES, LQR_Q, LQR_R, EnergyLQR, statespace
from pendulum.model._functions import (  # noqa: F401
    EMITTED_CONTROLLERS,
    FUNCTION_NAMES,
    NUMPY_OPS,
    PARAM_NAMES,
    SIGNATURES,
    STATE_NAMES,
    casadi_function,
    evaluate,
    evaluate_function,
    function_key,
    numpy_expressions,
)
from pendulum.model._furuta_unified import FURUTA_GAIN_NAMES, FurutaUnified
from pendulum.model._lqr import LQR
from pendulum.model._params import Params, check_params, plant_rows  # noqa: F401
from pendulum.model._plant import Parameter, Plant, Roles
from pendulum.model._plants import load_plant, plant, plant_of, plants  # noqa: F401

# Imported above but not in __all__ (checks and helpers the other subpackages share, not the public API):
# check_controller, is_sampled_only, reference_gain, x_refs, NUMPY_OPS, function_key, check_params, plant_rows,
# plant_of.
__all__ = [
    "EMITTED_CONTROLLERS",
    "ENERGY_LQR_GAIN_NAMES",
    "FUNCTION_NAMES",
    "FURUTA_GAIN_NAMES",
    "GAIN_NAMES",
    "LQR",
    "LQR_Q",
    "LQR_R",
    "OPEN_LOOP_EQUILIBRIA",
    "PARAM_NAMES",
    "SIGNATURES",
    "STATE_NAMES",
    "CasadiController",
    "ClosedLoop",
    "Controller",
    "EnergyLQR",
    "FurutaUnified",
    "LinearFeedback",
    "Parameter",
    "Params",
    "Plant",
    "Roles",
    "SampledController",
    "Unified",
    "casadi_function",
    "closed_loop",
    "closed_loop_jacobian",
    "closed_loop_of",
    "control_force",
    "dynamics",
    "energy",
    "energy_rate",
    "evaluate",
    "evaluate_function",
    "gain_rows",
    "load_plant",
    "numpy_expressions",
    "open_loop_linearization",
    "plant",
    "plants",
    "statespace",
]
