"""A small SymPy printer that writes expressions as Python source over a math namespace ``ops``.

Only what the model needs is supported (arithmetic, integer and rational
powers, sqrt, sin, cos, tan, pi); anything else raises, so a new function in
the model can never be emitted as silently wrong code.
"""

import sympy as sp
from sympy.printing.str import StrPrinter

_CASADI_FUNCTIONS = {"sin", "cos", "tan", "exp", "log", "tanh", "atan", "asin", "acos"}


class CasadiPrinter(StrPrinter):
    """Print a SymPy expression as Python code over ``ops`` (``casadi`` or ``numpy``)."""

    def _print_Function(self, expr):
        name = expr.func.__name__
        if name not in _CASADI_FUNCTIONS:
            raise NotImplementedError(f"no CasADi translation for function {name!r}")
        return f"ops.{name}({', '.join(self._print(a) for a in expr.args)})"

    def _print_Pi(self, expr):
        return "ops.pi"

    def _print_Rational(self, expr):
        # Parenthesised so that 1/3 binds as one number inside products and powers.
        return f"({expr.p}/{expr.q})"

    def _print_Integer(self, expr):
        return str(expr.p)

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.args
        if exp == sp.Rational(1, 2):
            return f"ops.sqrt({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"1/ops.sqrt({self._print(base)})"
        return super()._print_Pow(expr, rational=rational)

    def _print_Symbol(self, expr):
        return expr.name

    def emptyPrinter(self, expr):
        raise NotImplementedError(f"cannot print {type(expr).__name__} as CasADi code")


def casadi_code(expr: sp.Expr) -> str:
    """Return Python source for ``expr`` over ``ops.sin``, ``ops.cos``, ``ops.sqrt``, ``ops.pi``."""
    return CasadiPrinter().doprint(expr)
