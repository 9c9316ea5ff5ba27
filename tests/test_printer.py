"""The SymPy -> CasADi printer writes code that evaluates to the same numbers, and refuses what it cannot."""

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from derive.printer import casadi_code

x, y = sp.symbols("x y", real=True)

EXPRESSIONS = [
    sp.sin(x) ** 2 / 3 + sp.cos(y),
    sp.Rational(4, 3) * x * y**3 - sp.pi * x,
    sp.sqrt(x**2 + y**2) + 1 / sp.sqrt(1 + x**2),
    (x + y) ** -2 + sp.tan(x) - x ** sp.Rational(3, 2),
]


@pytest.mark.parametrize("expr", EXPRESSIONS, ids=str)
@pytest.mark.parametrize("ops", [ca, np], ids=["casadi", "numpy"])
def test_printed_code_evaluates_like_sympy(expr, ops):
    code = casadi_code(expr)
    value = eval(code, {"ops": ops, "x": 0.7, "y": -1.3})
    expected = float(expr.subs({x: 0.7, y: -1.3}))
    assert float(value) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("ops", [ca, np], ids=["casadi", "numpy"])
def test_atan2_prints_as_ops_atan2_and_wraps_angles_in_every_quadrant(ops):
    # atan2(sin, cos) is how derive/ writes wrap(theta); the numpy namespace maps atan2 to numpy.arctan2.
    from pendulum.model import NUMPY_OPS

    namespace = NUMPY_OPS if ops is np else ca
    code = casadi_code(sp.atan2(sp.sin(x), sp.cos(x)))
    assert code == "ops.atan2(ops.sin(x), ops.cos(x))"
    for angle in (0.3, 2.0, -2.9, 3.0 + 2 * math.pi, -0.4 - 6 * math.pi):
        expected = math.remainder(angle, 2 * math.pi)  # the representative in [-pi, pi]
        assert float(eval(code, {"ops": namespace, "x": angle})) == pytest.approx(expected, abs=1e-12)
    assert float(eval(casadi_code(sp.atan2(y, x)), {"ops": namespace, "x": -1.0, "y": -1e-300})) == pytest.approx(
        -math.pi
    )


def test_printer_refuses_functions_casadi_lacks():
    with pytest.raises(NotImplementedError, match="besselj"):
        casadi_code(sp.besselj(0, x))


def test_rationals_stay_exact_fractions_in_python():
    assert eval(casadi_code(sp.Rational(1, 3) * x), {"x": 3.0}) == pytest.approx(1.0, rel=0, abs=1e-15)
    assert not math.isnan(eval(casadi_code(x ** sp.Rational(1, 3)), {"x": 8.0}))
