"""Every generated Function has named inputs and outputs and a builder docstring stating its argument order."""

import casadi as ca
import pytest

from pendulum.functions import FUNCTION_NAMES, casadi_function, numpy_expressions
from pendulum.generated import functions as generated

ORDERS = {
    "state": "[x, theta, xdot, thetadot]",
    "u": "[F]",
    "gains": "[k1, k2, k3, k4, c, x_ref]",
    "params": "[M, m, l, g, beta, J]",
}
SIZES = {"state": 4, "u": 1, "gains": 6, "params": 6}


def test_the_issue_requires_these_functions():
    required = {"f", "f_cl", "jac_f_cl", "A_up", "A_down", "charpoly_up", "charpoly_down", "hurwitz_up",
                "hurwitz_down", "energy"}
    assert required <= set(FUNCTION_NAMES)


@pytest.mark.parametrize("name", FUNCTION_NAMES)
def test_function_has_named_inputs_and_outputs_and_documented_order(name):
    fn = casadi_function(name)
    assert isinstance(fn, ca.Function) and fn.name() == name
    inputs = fn.name_in()
    assert inputs and all(i in ORDERS for i in inputs)
    assert [fn.size1_in(i) for i in range(fn.n_in())] == [SIZES[i] for i in inputs]
    assert all(out and not out.startswith("o") for out in fn.name_out())
    doc = getattr(generated, name).__doc__
    for argument in inputs:
        assert f"{argument}: {ORDERS[argument]}" in doc
    assert numpy_expressions(name).__doc__


def test_builders_are_cached_not_rebuilt():
    assert casadi_function("f_cl") is casadi_function("f_cl")


def test_unknown_function_names_are_rejected():
    with pytest.raises(KeyError, match="no generated Function 'g'"):
        casadi_function("g")
