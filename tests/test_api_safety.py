"""Swapped or wrongly typed ``params``/``controller`` raise TypeError in every public function.

The test walks the public API (``pendulum`` and its subpackages): every function or class with a
``params`` or ``controller`` argument is called with valid arguments except that one, which gets
the other kind of object (or a plain tuple), and must raise TypeError naming the argument.  Both
are keyword-only, so passing them positionally is a TypeError from Python itself.
"""

import importlib
import inspect
import math

import pytest

import pendulum
from tests import reference_model as ref

SUBPACKAGES = (
    "pendulum",
    "pendulum.model",
    "pendulum.simulation",
    "pendulum.stability",
    "pendulum.paper",
    "pendulum.studies",
    "pendulum.envs",
)

# Valid values of the other arguments, by name (small, so that every call is fast).
VALID = {
    "state": [0.1, 0.2, 0.3, 0.4],
    "u": 0.5,
    "x0": [0.01, math.pi, 0.0, 0.0],
    "t_final": 0.05,
    "equilibrium": "up",
    "gain": "k2",
    "x": "k2",
    "y": "k4",
    "rows": [[2.0, 140.0, 6.0, 60.0, 3.0, 0.0]],
    "n": 4,
}
# Functions whose subject is the controller or plant itself: positional by nature.
SUBJECT_FIRST = {"gain_rows", "x_refs", "closed_loop_of", "check_controller", "check_params"}
SIZE_OPTIONS = {"resolution": 3, "n": 20, "n_points": 3, "values": [100.0, 200.0], "shape": 2}


def functions_with(argument: str):
    seen = {}
    for name in SUBPACKAGES:
        module = importlib.import_module(name)
        for attr in module.__all__:
            obj = getattr(module, attr)
            if inspect.isfunction(obj) and argument in inspect.signature(obj).parameters:
                seen.setdefault(obj, f"{name}.{attr}")
    return [pytest.param(obj, id=label) for obj, label in seen.items()]


def call(function, **override):
    signature = inspect.signature(function)
    args, kwargs = [], {}
    for name, parameter in signature.parameters.items():
        if name in override and parameter.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD:
            args.append(override[name])  # the subject of the function, positional by nature
        elif name in override:
            kwargs[name] = override[name]
        elif parameter.default is inspect.Parameter.empty:
            args.append(VALID[name])
        elif name in SIZE_OPTIONS:
            kwargs[name] = SIZE_OPTIONS[name]
    return function(*args, **kwargs)


WRONG_PARAMS = [pendulum.Unified(), (1.0, 1.0, 0.3, 9.81, 0.0, 0.03), {"M": 1.0}]
WRONG_CONTROLLERS = [pendulum.Params(), (2.0, 140.0, 6.0, 60.0, 3.0, 0.0), "unified"]


def test_the_walk_finds_the_functions_it_must_check():
    names = {p.id.rsplit(".", 1)[1] for p in functions_with("params") + functions_with("controller")}
    assert {
        "simulate",
        "simulate_batch",
        "closed_loop",
        "dynamics",
        "energy",
        "linearize",
        "charpoly",
        "eigenvalues",
        "is_admissible",
        "admissible_intervals",
        "search_gains",
        "region_figure",
        "rootlocus_figure",
        "control_force",
        "open_loop_linearization",
    } <= names


@pytest.mark.parametrize("function", functions_with("params"))
@pytest.mark.parametrize("wrong", WRONG_PARAMS, ids=["Unified", "tuple", "dict"])
def test_a_wrong_params_is_a_type_error_naming_params(function, wrong):
    with pytest.raises(TypeError, match=r"^params must be a pendulum\.Params"):
        call(function, params=wrong)


@pytest.mark.parametrize("function", functions_with("controller"))
@pytest.mark.parametrize("wrong", WRONG_CONTROLLERS, ids=["Params", "tuple", "str"])
def test_a_wrong_controller_is_a_type_error_naming_controller(function, wrong):
    with pytest.raises(TypeError, match=r"^controller must be a controller"):
        call(function, controller=wrong)


@pytest.mark.parametrize(
    "function",
    [p for p in functions_with("params") + functions_with("controller") if p.values[0].__name__ not in SUBJECT_FIRST],
)
def test_params_and_controller_are_keyword_only_in_one_order(function):
    parameters = inspect.signature(function).parameters
    names = [n for n in ("params", "controller") if n in parameters]
    assert all(parameters[n].kind is inspect.Parameter.KEYWORD_ONLY for n in names)
    assert list(parameters).index(names[0]) <= list(parameters).index(names[-1])  # params before controller


def test_the_reported_swap_no_longer_returns_a_number():
    # The issue: closed_loop(s, Params(), Unified()) returned xddot = -213.3 where the right call gives 40.8.
    s = [0.1, 0.2, 0.3, 0.4]
    with pytest.raises(TypeError):
        pendulum.closed_loop(s, pendulum.Params(), pendulum.Unified())
    with pytest.raises(TypeError, match=r"params must be a pendulum\.Params, got Unified"):
        pendulum.closed_loop(s, params=pendulum.Unified(), controller=pendulum.Params())
    # the right call: xddot of eqs. (1)-(2) under law (9) at Section IV's plant and gains, by tests/reference_model.py
    expected = ref.closed_loop(s, [2.0, 140.0, 6.0, 60.0, 3.0, 0.0], [1.0, 1.0, 0.3, 9.81, 1e-4, 0.03])
    assert pendulum.closed_loop(s)[2] == pytest.approx(expected[2], rel=1e-12)


def test_a_controller_or_plant_passed_as_gains_is_a_type_error():
    with pytest.raises(TypeError, match="gains must be an array of gain values, got Unified"):
        pendulum.is_admissible(pendulum.Unified())
    with pytest.raises(TypeError, match="gains must be an array of gain values, got Params"):
        pendulum.simulate_batch([0.0, 0.1, 0.0, 0.0], 0.1, gains=pendulum.Params())


def test_classes_that_hold_a_controller_check_it_too():
    with pytest.raises(TypeError, match=r"tolerance must be a pendulum\.Tolerance"):
        pendulum.simulate_batch([0.0, 0.1, 0.0, 0.0], 0.1, tolerance=pendulum.Params())
