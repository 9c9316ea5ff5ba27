"""Characteristic polynomials, Routh-Hurwitz conditions and Descartes sign patterns of a closed loop."""

from functools import cache

import sympy as sp

from derive import closed_loop
from derive.controllers import ControlLaw
from derive.symbols import s


@cache
def charpoly(controller: ControlLaw, which: str, assumptions: tuple = ()) -> tuple[sp.Expr, ...]:
    """Monic coefficients [1, a1, ..., an] of det(s I - A) at the controller's equilibrium ``which``.

    ``assumptions`` is a tuple of (symbol, value) pairs substituted into A first.
    """
    A = closed_loop.jacobian_at(controller, which).subs(dict(assumptions))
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


def explicit_inequality(expr: sp.Expr, gains: tuple[sp.Symbol, ...]) -> sp.Basic:
    """``expr > 0`` reduced to a bound on one gain where the decider is linear in it.

    The gain chosen is the last of ``gains`` that appears linearly with a
    coefficient of known sign, e.g. ``a1 > 0`` becomes a lower bound on k4.
    Falls back to ``decider > 0`` (or True/False for a fixed sign).
    """
    sign, decider = sign_condition(expr)
    if decider == 1:
        return sp.true if sign == "+" else sp.false
    for gain in reversed(gains):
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


def delta3_bound_terms(
    coeffs, gain: sp.Symbol, partial: sp.Symbol, gains: tuple[sp.Symbol, ...]
) -> list[tuple[sp.Expr, sp.Expr]] | None:
    """Delta_3 > 0 of a monic quartic as a lower bound on ``gain``: (numerator, denominator) terms.

    Where only a2 contains ``gain``, affinely (a2 = slope gain + rest, slope > 0),
    with a1, a3 > 0, Delta_3 = a1 a3 (a2 - a3/a1 - a1 a4/a3) > 0 iff
    gain > (-rest + a3/a1 + a1 a4/a3) / slope.  The bound is returned as its
    partial fractions in ``partial`` (a constant, a linear term, a pole), which
    is how it reads most simply: for law (9) at the upright equilibrium,
    k2 > (M + m) g + k1 k4/(k3 - beta) + g D (k3 - beta)/(l m k4 - (J + m l^2)(k3 - beta)).
    None if the coefficients do not have that structure.
    """
    _, a1, a2, a3, a4 = coeffs
    slope = sp.diff(a2, gain)
    if slope == 0 or sp.diff(slope, gain) != 0 or any(a.has(gain) for a in (a1, a3, a4)) or sign_of(slope) != "+":
        return None
    rest = sp.expand(a2 - slope * gain)
    bound = sp.together((-rest + a3 / a1 + a1 * a4 / a3) / slope)
    pieces = sp.Add.make_args(sp.apart(bound, partial))
    constant = sp.factor(sum(p for p in pieces if not p.has(partial)))
    terms = [constant] if constant != 0 else []
    terms += [sp.factor(p) for p in pieces if p.has(partial)]
    return [_oriented(*sp.fraction(term), gains) for term in terms]


def _oriented(num: sp.Expr, den: sp.Expr, gains: tuple[sp.Symbol, ...]) -> tuple[sp.Expr, sp.Expr]:
    """num/den with the signs chosen so that the denominator grows with its highest gain."""
    for gain in reversed(gains):
        if den.has(gain):
            lead = sp.Poly(sp.expand(den), gain).coeffs()[0]
            if sign_of(lead) == "-":
                num, den = -num, -den
            break
    return sp.factor(num), sp.factor(den)


def descartes_pattern(coeffs) -> list[tuple[str, sp.Expr]]:
    """For each coefficient, its sign where fixed and otherwise the condition for '+'."""
    return [sign_condition(a) for a in coeffs]


def affine_in_gains(coeffs, gains: tuple[sp.Symbol, ...]) -> sp.Matrix | None:
    """The coefficients as an affine map of the gains, ``coeffs = C[:, 0] + C[:, 1:] @ gains``, or None.

    A single-input closed loop linearised at rest has ``A = A0 + b k^T`` with ``k``
    linear in the gains, and ``det(s I - A0 - b k^T)`` is affine in ``k`` (a rank-one
    update), so for law (9) every coefficient is affine in the gains jointly.  This
    is checked, not assumed: every second derivative must vanish, else None.
    """
    rows = []
    for a in coeffs:
        slopes = [sp.simplify(sp.diff(a, g)) for g in gains]
        if any(sp.simplify(sp.diff(slope, g)) != 0 for slope in slopes for g in gains):
            return None
        constant = sp.simplify(a.subs({g: 0 for g in gains}))
        rows.append([constant, *slopes])
    return sp.Matrix(rows)
