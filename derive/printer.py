"""A small SymPy printer that writes expressions as Python source over a math namespace ``ops``.

``ops`` is ``casadi`` for symbolic graphs, or the runtime's numpy namespace
(``pendulum.model.NUMPY_OPS``) for vectorised evaluation.  Only what the
models need is supported: arithmetic, integer and rational powers, sqrt, the
elementary functions below (``atan2(y, x)`` as ``ops.atan2``, numpy's
``arctan2``), pi, and for switching and saturated laws
``Piecewise`` (``ops.if_else``), ``Max``/``Min`` (``ops.fmax``/``ops.fmin``),
``Abs`` (``ops.fabs``), ``sign`` (``ops.sign``), comparisons and
``And``/``Or``/``Not`` (``ops.logic_and``/``logic_or``/``logic_not``).
Anything else raises, so a new function in a model can never be emitted as
silently wrong code.
"""

import sympy as sp
from sympy.printing.str import StrPrinter

_CASADI_FUNCTIONS = {"sin", "cos", "tan", "exp", "log", "tanh", "atan", "asin", "acos", "atan2"}
_RENAMED = {"Abs": "fabs", "sign": "sign"}


class CasadiPrinter(StrPrinter):
    """Print a SymPy expression as Python code over ``ops`` (``casadi`` or a numpy namespace)."""

    def _print_Function(self, expr):
        name = expr.func.__name__
        if name in _RENAMED:
            name = _RENAMED[name]
        elif name not in _CASADI_FUNCTIONS:
            raise NotImplementedError(f"no CasADi translation for function {name!r}")
        return f"ops.{name}({', '.join(self._print(a) for a in expr.args)})"

    _print_Abs = _print_Function
    _print_sign = _print_Function

    def _fold(self, name: str, args) -> str:
        """A binary ops function applied left to right over two or more arguments."""
        printed = [self._print(a) for a in args]
        out = printed[0]
        for arg in printed[1:]:
            out = f"ops.{name}({out}, {arg})"
        return out

    def _print_Max(self, expr):
        return self._fold("fmax", expr.args)

    def _print_Min(self, expr):
        return self._fold("fmin", expr.args)

    def _print_And(self, expr):
        return self._fold("logic_and", expr.args)

    def _print_Or(self, expr):
        return self._fold("logic_or", expr.args)

    def _print_Not(self, expr):
        return f"ops.logic_not({self._print(expr.args[0])})"

    def _print_Relational(self, expr):
        return f"({self._print(expr.lhs)} {expr.rel_op} {self._print(expr.rhs)})"

    def _print_Piecewise(self, expr):
        *pieces, (otherwise, condition) = expr.args
        if condition != sp.true:
            raise NotImplementedError("a Piecewise must end with an otherwise branch (condition True)")
        out = self._print(otherwise)
        for value, cond in reversed(pieces):
            out = f"ops.if_else({self._print(cond)}, {self._print(value)}, {out})"
        return out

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
    """Return Python source for ``expr`` over the ``ops`` namespace (see the module docstring)."""
    return CasadiPrinter().doprint(expr)
