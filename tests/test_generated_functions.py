"""Every generated Function has named inputs and outputs and a builder docstring stating its argument order."""

import casadi as ca
import numpy as np
import pytest

from pendulum.generated import functions as generated
from pendulum.model import FUNCTION_NAMES, SIGNATURES, casadi_function, numpy_expressions

ORDERS = {
    "state": "[x, theta, xdot, thetadot]",
    "u": "[F]",
    "params": "[M, m, l, g, beta, J]",
}
SIZES = {"state": 4, "u": 1, "params": 6}
# A law on the Furuta pendulum takes that plant's state and parameters (derive/plants/furuta.py).
FURUTA_ORDERS = {"state": "[phi, theta, phidot, thetadot]", "params": "[m_p, l_p, J_p, L_r, J_r, b_r, b_p, g]"}
FURUTA_SIZES = {"state": 4, "params": 8}
PLANT_OF = {"unified": "cartpole", "energy_lqr": "cartpole", "furuta_unified": "furuta"}
# Each controller's gains: law (9) as printed in the paper; the energy-LQR as derive/controllers/energy_lqr.py.
GAIN_ORDERS = {
    "unified": ["k1", "k2", "k3", "k4", "c", "x_ref"],
    "energy_lqr": [
        *("k_E", "k_x", "k_v", "x_ref", "K_x", "K_theta", "K_xdot", "K_thetadot"),
        *("P11", "P12", "P13", "P14", "P22", "P23", "P24", "P33", "P34", "P44", "rho"),
    ],
    # the Furuta analogue of law (9), as derive/controllers/furuta_unified.py
    "furuta_unified": ["k1", "k2", "k3", "k4", "c", "phi_ref"],
}


def _controller_of(name: str) -> str | None:
    """The law a Function belongs to, or None for the cart-pole's plant Functions."""
    owners = [law for law in GAIN_ORDERS if name == f"u_{law}" or name.startswith((f"A_{law}_", f"charpoly_{law}_"))]
    assert len(owners) <= 1, owners
    return owners[0] if owners else None


def test_the_plant_and_every_controller_are_emitted():
    plant = {"f", "energy", "energy_rate", "A_open_up", "B_open_up", "A_open_down", "B_open_down"}
    law = {
        "u_unified",
        "A_unified_up",
        "A_unified_down",
        "charpoly_unified_up",
        "charpoly_unified_down",
        "u_energy_lqr",
    }
    assert plant | law <= set(FUNCTION_NAMES)
    for name, spec in generated.CONTROLLERS.items():
        assert f"u_{name}" in FUNCTION_NAMES
        assert spec["plant"] == PLANT_OF[name]
        assert [n for n, _ in SIGNATURES[f"u_{name}"]["inputs"]] == ["state", "gains", "params"]
        assert SIGNATURES[f"u_{name}"]["inputs"][1][1] == len(spec["gains"]) == len(spec["gain_doc"])


@pytest.mark.parametrize("name", FUNCTION_NAMES)
def test_emitted_signatures_are_what_the_built_functions_take(name):
    fn = casadi_function(name)
    spec = SIGNATURES[name]
    assert [(fn.name_in(i), fn.nnz_in(i)) for i in range(fn.n_in())] == list(spec["inputs"])
    assert [(fn.name_out(i), *fn.size_out(i)) for i in range(fn.n_out())] == list(spec["outputs"])


@pytest.mark.parametrize("name", FUNCTION_NAMES)
def test_function_has_named_inputs_and_outputs_and_documented_order(name):
    fn = casadi_function(name)
    assert isinstance(fn, ca.Function) and fn.name() == name
    inputs = fn.name_in()
    orders, sizes = dict(ORDERS), dict(SIZES)
    owner = _controller_of(name)
    if owner is not None and PLANT_OF[owner] == "furuta":
        orders.update(FURUTA_ORDERS)
        sizes.update(FURUTA_SIZES)
    if "gains" in inputs:
        gains = GAIN_ORDERS[owner]
        orders["gains"], sizes["gains"] = "[" + ", ".join(gains) + "]", len(gains)
    assert inputs and all(i in orders for i in inputs)
    assert [fn.size1_in(i) for i in range(fn.n_in())] == [sizes[i] for i in inputs]
    assert all(out and not out.startswith("o") for out in fn.name_out())
    doc = getattr(generated, name).__doc__
    for argument in inputs:
        assert f"{argument}: {orders[argument]}" in doc
    assert numpy_expressions(name).func.__doc__


def test_builders_are_cached_not_rebuilt():
    assert casadi_function("u_unified") is casadi_function("u_unified")


def test_unknown_function_names_are_rejected():
    with pytest.raises(KeyError, match="no generated Function 'g'"):
        casadi_function("g")


def test_evaluate_function_on_batches_longer_than_one_map_matches_point_by_point_calls():
    # Batches go through maps of at most _MAP_CHUNK members and CasADi buffers (dense outputs) or DM (sparse
    # ones): every member, at the chunk edges too, equals a call of the Function on that one point.
    from pendulum.model import _functions

    x, g = ca.SX.sym("x", 3), ca.SX.sym("g", 2)
    dense = ca.Function(
        "dense", [x, g], [ca.vertcat(ca.sin(x[0]) * g[0], x[1] + g[1]), ca.reshape(ca.vertcat(x, g, x[0]), 2, 3)]
    )
    sparse = ca.Function("sparse", [x, g], [ca.jacobian(ca.vertcat(x[0] * g[0], x[2]), x)])
    n = 2 * _functions._MAP_CHUNK + 3
    rng = np.random.default_rng(7)
    points, rows, shared = rng.standard_normal((n, 3)), rng.standard_normal((n, 2)), rng.standard_normal(2)
    for function in (dense, sparse):
        for second in (rows, shared):
            outputs = _functions.evaluate_function(function, points, second)
            for b in (0, _functions._MAP_CHUNK - 1, _functions._MAP_CHUNK, n - 1):
                expected = function.call([ca.DM(points[b]), ca.DM(second[b] if second.ndim == 2 else second)])
                for out, want in zip(outputs, expected, strict=True):
                    np.testing.assert_array_equal(
                        out[b], np.squeeze(np.asarray(want), axis=-1) if want.size2() == 1 else np.asarray(want)
                    )
