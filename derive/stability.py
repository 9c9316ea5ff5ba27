"""Characteristic polynomials, Routh-Hurwitz conditions and Descartes sign patterns."""

from functools import cache

import sympy as sp

from derive import control
from derive.symbols import GAINS, PARAMS, k1, k2, k3, k4, s

GAIN_SYMBOLS = (k1, k2, k3, k4)


@cache
def charpoly(which: str, assumptions: tuple = ()) -> tuple[sp.Expr, ...]:
    """Monic coefficients [1, a1, a2, a3, a4] of det(s I - A) at ``which`` equilibrium.

    ``assumptions`` is a tuple of (symbol, value) pairs substituted into A first.
    """
    A = control.jacobian_at(which).subs(dict(assumptions))
    coeffs = A.charpoly(s).all_coeffs()
    return tuple(sp.factor(sp.simplify(a)) for a in coeffs)


def hurwitz_matrix(coeffs) -> sp.Matrix:
    """The n x n Hurwitz matrix of a0 s^n + a1 s^(n-1) + ... + an: H[i, j] = a_(2j - i + 1)."""
    n = len(coeffs) - 1

    def a(k):
        return coeffs[k] if 0 <= k <= n else 0

    return sp.Matrix(n, n, lambda i, j: a(2 * (j + 1) - (i + 1)))


def hurwitz_determinants(coeffs) -> list[sp.Expr]:
    """Leading principal minors Delta_1 .. Delta_n of the Hurwitz matrix."""
    H = hurwitz_matrix(coeffs)
    n = H.shape[0]
    deltas = [sp.factor(sp.cancel(H[:k, :k].det())) for k in range(1, n)]
    # The last column of H is [0, ..., 0, a_n], so Delta_n = a_n Delta_(n-1).
    return [*deltas, sp.factor(coeffs[n] * deltas[-1])]


def routh_hurwitz_conditions(coeffs) -> dict[str, sp.Expr]:
    """The expressions that must all be > 0 for every root to lie in the open left half-plane.

    For a monic quartic: a1, a2, a3, a4 > 0 and Delta_2, Delta_3 > 0
    (Delta_1 = a1 and Delta_4 = a4 Delta_3 add nothing).
    """
    deltas = hurwitz_determinants(coeffs)
    conds = {f"a{i}": coeffs[i] for i in range(1, len(coeffs))}
    conds.update({f"Delta{i}": deltas[i - 1] for i in range(2, len(coeffs) - 1)})
    return conds


def sign_of(expr: sp.Expr) -> str:
    """'+', '-', '0' where the sign is fixed by the symbols' assumptions, else '?'."""
    if expr.is_zero:
        return "0"
    if expr.is_positive:
        return "+"
    if expr.is_negative:
        return "-"
    return "?"


def sign_condition(expr: sp.Expr) -> tuple[str, sp.Expr]:
    """Split ``expr`` into a sign-definite factor and the factor that decides its sign.

    Returns (sign, decider) with expr = (positive factor) * sign * decider, so
    ``expr > 0`` iff ``sign * decider > 0``.  For a fixed-sign expr the decider is 1.
    """
    sign = 1
    undecided = sp.Integer(1)
    for factor in sp.Mul.make_args(sp.factor(expr)):
        sgn = sign_of(factor)
        if sgn == "-":
            sign = -sign
        elif sgn == "?":
            undecided *= factor
    if sign == -1 and undecided != 1:
        undecided, sign = sp.expand(-undecided), 1
    return ("+" if sign == 1 else "-"), undecided


def explicit_inequality(expr: sp.Expr) -> sp.Basic:
    """``expr > 0`` reduced to a bound on one gain where the decider is linear in it.

    The gain chosen is the highest-numbered one that appears linearly with a
    coefficient of known sign, e.g. ``a1 > 0`` becomes a lower bound on k4.
    Falls back to ``decider > 0`` (or True/False for a fixed sign).
    """
    sign, decider = sign_condition(expr)
    if decider == 1:
        return sp.true if sign == "+" else sp.false
    for gain in reversed(GAIN_SYMBOLS):
        poly = sp.Poly(decider, gain) if decider.has(gain) else None
        if poly is None or poly.degree() != 1:
            continue
        lead, rest = poly.all_coeffs()
        lead_sign = sign_of(lead)
        if lead_sign not in "+-":
            continue
        bound = sp.simplify(-rest / lead)
        return sp.Gt(gain, bound) if lead_sign == "+" else sp.Lt(gain, bound)
    return sp.Gt(decider, 0)


def k2_bound_terms(coeffs) -> list[tuple[sp.Expr, sp.Expr]] | None:
    """Delta_3 > 0 of a monic quartic as a lower bound on k2: (numerator, denominator) terms.

    Only a2 contains k2, affinely (a2 = slope k2 + rest, slope > 0), so with
    a1, a3 > 0, Delta_3 = a1 a3 (a2 - a3/a1 - a1 a4/a3) > 0 iff
    k2 > (-rest + a3/a1 + a1 a4/a3) / slope.  The bound is returned as its
    partial fractions in k4 (a constant, a term linear in k4, a pole in k4),
    which is how it reads most simply: for the upright equilibrium,
    (M + m) g + k1 k4/(k3 - beta) + g D (k3 - beta)/(l m k4 - (J + m l^2)(k3 - beta)).
    None if the coefficients do not have that structure.
    """
    _, a1, a2, a3, a4 = coeffs
    slope = sp.diff(a2, k2)
    if slope == 0 or sp.diff(slope, k2) != 0 or any(a.has(k2) for a in (a1, a3, a4)) or sign_of(slope) != "+":
        return None
    rest = sp.expand(a2 - slope * k2)
    bound = sp.together((-rest + a3 / a1 + a1 * a4 / a3) / slope)
    pieces = sp.Add.make_args(sp.apart(bound, k4))
    constant = sp.factor(sum(p for p in pieces if not p.has(k4)))
    terms = [constant] if constant != 0 else []
    terms += [sp.factor(p) for p in pieces if p.has(k4)]
    return [_oriented(*sp.fraction(term)) for term in terms]


def _oriented(num: sp.Expr, den: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """num/den with the signs chosen so that the denominator grows with its highest gain."""
    for gain in reversed(GAIN_SYMBOLS):
        if den.has(gain):
            lead = sp.Poly(sp.expand(den), gain).coeffs()[0]
            if sign_of(lead) == "-":
                num, den = -num, -den
            break
    return sp.factor(num), sp.factor(den)


def descartes_pattern(coeffs) -> list[tuple[str, sp.Expr]]:
    """For each coefficient, its sign where fixed and otherwise the condition for '+'."""
    return [sign_condition(a) for a in coeffs]


ALL_SYMBOLS = PARAMS + GAINS
