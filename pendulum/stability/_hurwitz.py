"""The Routh-Hurwitz criterion: exact stability of a polynomial from its coefficients.

For p(s) = s^n + a1 s^(n-1) + ... + an, all roots have negative real parts if
and only if every leading principal minor Delta_1, ..., Delta_n of the Hurwitz
matrix is positive.  For the quartics of this model these are

    Delta1 = a1,  Delta2 = a1 a2 - a3,  Delta3 = a3 Delta2 - a1^2 a4,  Delta4 = a4 Delta3,

the same closed forms ``derive/`` emits as ``hurwitz_up``/``hurwitz_down``.
Unlike Descartes' rule (:mod:`pendulum.stability._descartes`), this is both
necessary and sufficient.

The verdict is exact for the given (floating-point) coefficients, in two passes:

1. Floating point, vectorised.  Each determinant gets an error bound: the same
   formula evaluated on absolute values, times a multiple of machine epsilon
   covering the roundings on its longest path (the gamma_k bound of Higham,
   *Accuracy and Stability of Numerical Algorithms*, 2nd ed., 2002, sec. 3.1).
   Above degree 4 the Routh array is run in midpoint-radius interval
   arithmetic instead (Rump, BIT 39, 1999).  Where every Delta_k is nonzero
   beyond its bound, Routh's theorem gives the count: the roots with Re > 0
   are the sign changes of 1, Delta1, Delta2/Delta1, ..., Delta_n/Delta_(n-1),
   and none lies on the imaginary axis.
   Above degree 4, rows this pass leaves uncertain (from degree ~25 on for
   most polynomials: the radii of a long Routh array grow quickly) are run
   again in mpmath's outward-rounded interval arithmetic at 106, 212, 424, ...
   bits, up to 64 bits per degree; the first precision at which every entry
   of the first column excludes zero decides the row by the same theorem.
   This keeps degree 200 near a second (bench/stability.py) where the exact
   count below grows like n^4.  :data:`MAX_DEGREE` caps the degree.
2. Exact, only for the other rows (a determinant within its bound of zero, or
   coefficients outside [2^-120, 2^120]; above degree 4, only rows the
   multiprecision pass did not decide, up to degree :data:`MAX_EXACT_DEGREE`).  Every float is a rational, so the
   row becomes :class:`fractions.Fraction` exactly and the roots are counted
   by Cauchy indices (Gantmacher, *The Theory of Matrices*, vol. II, ch. XV,
   secs. 3 and 6).  With i^(-n) p(i w) = A(w) - i B(w), A = w^n - a2 w^(n-2) + ...,
   B = a1 w^(n-1) - a3 w^(n-3) + ..., a Sturm sequence from (A, B) gives the
   index I of B/A and ends in G = gcd(A, B), whose roots w are those of p
   that come in pairs (s, -s) with s = i w: its Z real roots (with
   multiplicity) are p's roots on the imaginary axis, s = 0 included, and
   the rest split evenly between the half-planes.  The cofactor, with r roots
   to the right, has no such pairs and n - deg G - 2 r = I; so
   ``right = r + (deg G - Z) / 2`` and ``imaginary = Z``.  The exact Hurwitz
   determinants are checked against this count (stable exactly when all are
   positive).

``boundary`` (neither stable nor unstable) therefore means: a root on the
imaginary axis and none to its right.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from itertools import pairwise

import numpy as np
from numpy.typing import ArrayLike

from pendulum._validate import polynomial_rows
from pendulum.errors import InputError

__all__ = ["HurwitzResult", "hurwitz", "hurwitz_determinants", "quartic_determinants", "stable_columns"]

_EPS = float(np.finfo(float).eps)  # 2u, u the unit roundoff
# Closed forms: at most 6 roundings on any path (one for normalising by a0), so
# the error is below gamma_6 ~ 3 eps times the absolute-value formula; 8 eps
# also covers the rounding of that formula itself.
_CLOSED_FORM_BOUND = 8 * _EPS
#: Relative rounding bound of the closed-form determinants: |Delta_k - fl(Delta_k)| <= this * magnitude_k.
ROUNDING_BOUND = _CLOSED_FORM_BOUND
# Nonzero coefficients in this range keep every product of up to four of them in
# the normal range; an underflow after a cancellation (a3 * Delta2) then lies far
# below the bound, so the bound is rigorous.  Other rows take the exact pass.
_LOWEST, _HIGHEST = 2.0**-120, 2.0**120
#: Range of nonzero coefficient magnitudes within which :data:`ROUNDING_BOUND` is rigorous.
BOUND_RANGE = (_LOWEST, _HIGHEST)
_TINY = 2.0**-1060  # absolute slack for an underflowing operation (midpoint-radius pass)
#: Highest degree :func:`hurwitz` accepts.  Above degree ~25 the float Routh array of a typical
#: polynomial is no longer certain and the multiprecision pass decides it: measured (bench/stability.py)
#: about 1 s at degree 200 and 10 s at degree 400 for 400 real roots in [-2, -0.5].
MAX_DEGREE = 400
#: Highest degree of a row that only the exact rational count decides (a Hurwitz determinant exactly
#: zero, or closer to zero than the multiprecision pass resolves): its Sturm sequences and determinants
#: grow like n^4 (5 s at degree 40).
MAX_EXACT_DEGREE = 40
_START_BITS = 106  # the multiprecision pass doubles its precision from here ...
_BITS_PER_DEGREE = 64  # ... up to this many bits per degree (plus 512), then hands the row to the exact count


@dataclass(frozen=True)
class HurwitzResult:
    """Routh-Hurwitz verdict for one polynomial or a batch.

    Attributes
    ----------
    stable : numpy.ndarray of bool, shape () or (B,)
        All roots have Re < 0 (every Hurwitz determinant is positive).
    unstable : numpy.ndarray of bool, shape () or (B,)
        Some root has Re > 0 (``right > 0``).
    determinants : numpy.ndarray, shape (n,) or (B, n)
        Delta_1 ... Delta_n of the monic polynomial.  Their signs are exact:
        where a float value could not be trusted it is replaced by the exact
        determinant rounded to float.
    first_failure : numpy.ndarray of int, shape () or (B,)
        The index k of the first Delta_k <= 0, which decides against
        stability; 0 where stable.
    right : numpy.ndarray of int, shape () or (B,)
        Number of roots with Re > 0, counted with multiplicity.
    imaginary : numpy.ndarray of int, shape () or (B,)
        Number of roots on the imaginary axis (s = 0 included), counted with
        multiplicity.  The remaining ``n - right - imaginary`` have Re < 0.
    boundary : numpy.ndarray of bool, shape () or (B,)
        Neither stable nor unstable: a root on the imaginary axis and none
        to its right.

    Examples
    --------
    >>> result = hurwitz([1, 3, 3, 1])  # (s + 1)^3
    >>> bool(result.stable), int(result.first_failure), int(result.right)
    (True, 0, 0)
    >>> result = hurwitz([1, 0, 0, 0, 1])  # s^4 + 1: roots (+-1 +-1j) / sqrt(2)
    >>> bool(result.unstable), int(result.right), int(result.imaginary), bool(result.boundary)
    (True, 2, 0, False)
    """

    stable: np.ndarray
    unstable: np.ndarray
    determinants: np.ndarray
    first_failure: np.ndarray
    right: np.ndarray
    imaginary: np.ndarray

    @property
    def boundary(self) -> np.ndarray:
        """Neither stable nor unstable: roots on the imaginary axis, none to its right."""
        return ~self.stable & ~self.unstable


def hurwitz_determinants(coeffs: np.ndarray) -> np.ndarray:
    """Hurwitz determinants of monic coefficients, without validation (the fast path).

    Closed forms up to degree 4 (plain numpy over the batch); batched
    determinants of the Hurwitz matrix above that.  Plain floating point: near
    zero the sign may be wrong, which :func:`hurwitz` accounts for.

    Parameters
    ----------
    coeffs : numpy.ndarray, shape (B, n + 1)
        Monic coefficients, highest power first, finite.

    Returns
    -------
    numpy.ndarray, shape (B, n)
        Delta_1 ... Delta_n.

    Examples
    --------
    >>> hurwitz_determinants(np.array([[1.0, 3.0, 3.0, 3.0, 2.0]]))
    array([[3., 6., 0., 0.]])
    """
    n = coeffs.shape[1] - 1
    if n <= 4:
        return _quartic_rows(coeffs.T).T
    padded = np.concatenate([coeffs, np.zeros((coeffs.shape[0], 2 * n))], axis=1)
    i, j = np.indices((n, n))
    index = 2 * (j + 1) - (i + 1)  # H[i, j] = a_{2j - i}, one-based, zero outside 0..n
    H = np.where(index >= 0, padded[:, np.clip(index, 0, None)], 0.0)
    return np.stack([np.linalg.det(H[:, :k, :k]) for k in range(1, n + 1)], axis=1)


def quartic_determinants(a1, a2, a3, a4):
    """Hurwitz determinants of the monic quartic s^4 + a1 s^3 + a2 s^2 + a3 s + a4: the one closed form.

    Only arithmetic, so the coefficients may be numbers, arrays or
    ``numpy.polynomial.Polynomial`` objects (polynomials in a gain).

    Parameters
    ----------
    a1, a2, a3, a4
        The coefficients below the leading 1.

    Returns
    -------
    tuple
        ``(Delta1, Delta2, Delta3, Delta4)`` = ``(a1, a1 a2 - a3, a3 Delta2 - a1^2 a4, a4 Delta3)``.

    Examples
    --------
    >>> quartic_determinants(3.0, 3.0, 3.0, 2.0)  # (s^2 + 1)(s + 1)(s + 2): roots on the axis
    (3.0, 6.0, 0.0, 0.0)
    """
    d2 = a1 * a2 - a3
    d3 = a3 * d2 - a1 * a1 * a4
    return a1, d2, d3, a4 * d3


def _quartic_rows(rows: np.ndarray) -> np.ndarray:
    """Delta_1..Delta_n (n, B) from monic coefficient rows (n + 1, B), n <= 4."""
    n = rows.shape[0] - 1
    a1, a2, a3, a4 = (rows[k] if k <= n else 0.0 for k in range(1, 5))
    return np.stack(np.broadcast_arrays(*quartic_determinants(a1, a2, a3, a4))[:n])


def quartic_magnitudes(a1, a2, a3, a4):
    """The formulas of :func:`quartic_determinants` with every minus made a plus, on |a_k|.

    Times :data:`ROUNDING_BOUND` this bounds the rounding error of each determinant
    (see the module docstring).  Only arithmetic, like :func:`quartic_determinants`.

    Parameters
    ----------
    a1, a2, a3, a4
        Absolute values of the coefficients below the leading 1.

    Returns
    -------
    tuple
        ``(|a1|, |a1||a2| + |a3|, |a3| T2 + a1^2 |a4|, |a4| T3)``.

    Examples
    --------
    >>> quartic_magnitudes(3.0, 3.0, 3.0, 2.0)
    (3.0, 12.0, 54.0, 108.0)
    """
    t2 = a1 * a2 + a3
    t3 = a3 * t2 + a1 * a1 * a4
    return a1, t2, t3, a4 * t3


def _quartic_magnitudes(abs_rows: np.ndarray) -> np.ndarray:
    """:func:`quartic_magnitudes` on (n + 1, B) rows of |a_k|, (n, B)."""
    n = abs_rows.shape[0] - 1
    a1, a2, a3, a4 = (abs_rows[k] if k <= n else 0.0 for k in range(1, 5))
    return np.stack(np.broadcast_arrays(*quartic_magnitudes(a1, a2, a3, a4))[:n])


def _closed_form_verdict(columns: np.ndarray, raw_columns: np.ndarray) -> tuple[np.ndarray, ...]:
    """Float pass for n <= 4 on (n + 1, B) columns: Delta (n, B), right, first_failure, certain (B,).

    ``right`` and ``first_failure`` are exact where ``certain``: there every
    Delta_k is farther from zero than its rounding-error bound.
    """
    deltas = _quartic_rows(columns)
    magnitudes = np.abs(columns)
    bound = _quartic_magnitudes(magnitudes)
    bound *= _CLOSED_FORM_BOUND
    certain = np.all(np.abs(deltas) > bound, axis=0)
    certain &= np.all(magnitudes <= _HIGHEST, axis=0)
    certain &= ~np.any((magnitudes < _LOWEST) & (raw_columns != 0), axis=0)
    right, first_failure = _count_from_signs(deltas < 0)
    return deltas, right, first_failure, certain


def stable_columns(columns: np.ndarray) -> np.ndarray:
    """Exactly whether every root is in the open left half-plane, for monic (n + 1, B) columns, n <= 4.

    The fast path of :func:`hurwitz` without validation or counting: rows whose
    determinants all clear their rounding-error bound are decided in float, the
    others exactly (see the module docstring).

    Parameters
    ----------
    columns : numpy.ndarray, shape (n + 1, B)
        Monic coefficients, highest power first, one polynomial per column, finite.

    Returns
    -------
    numpy.ndarray of bool, shape (B,)

    Examples
    --------
    >>> stable_columns(np.array([[1.0, 1.0], [3.0, 0.0], [3.0, 0.0], [1.0, 0.0], [0.5, 1.0]]))  # s^4 + 1: unstable
    array([ True, False])
    """
    raw = columns
    deltas, _, _, certain = _closed_form_verdict(columns, raw)
    stable = certain & np.all(deltas > 0, axis=0)
    unsure = ~certain
    if unsure.any():
        stable[unsure] = hurwitz(columns[:, unsure].T).stable
    return stable


def _count_from_signs(negative: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Routh's theorem from the signs of nonzero Delta_1..Delta_n, (n, B): right and first_failure.

    The first column of the Routh array is Delta_k / Delta_(k-1); a sign change
    between two of its entries (one root with Re > 0) happens exactly where
    Delta_k and Delta_(k-2) differ in sign (Delta_0 = Delta_(-1) = 1).
    """
    n = negative.shape[0]
    right = np.zeros(negative.shape[1], dtype=np.int64)
    first_failure = np.zeros(negative.shape[1], dtype=np.int64)
    for k in range(n):
        right += negative[k] ^ negative[k - 2] if k >= 2 else negative[k]
    for k in range(n - 1, -1, -1):
        first_failure[negative[k]] = k + 1
    return right, first_failure


def _routh_signs(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signs of Delta_k (B, n) and the rows (B,) where all are certain, from an interval Routh array.

    Each entry is a midpoint x with a radius e such that the exact entry lies
    in [x - e, x + e]; a row is certain while every first-column entry
    excludes zero.  The first column is Delta_k / Delta_(k-1).
    """
    rows, n = a.shape[0], a.shape[1] - 1
    width = n // 2 + 1
    prev = np.zeros((rows, width))
    cur = np.zeros((rows, width))
    prev[:, : (n + 2) // 2] = a[:, 0::2]
    cur[:, : (n + 1) // 2] = a[:, 1::2]
    # the rounding of a / a0 (_TINY: a ratio that underflowed to zero)
    e_prev, e_cur = _EPS * np.abs(prev) + _TINY, _EPS * np.abs(cur) + _TINY
    grow = 1 + 16 * _EPS  # covers the rounding of the radius formulas themselves
    u = _EPS / 2
    certain = np.ones(rows, dtype=bool)
    column_signs = np.empty((rows, n))
    for k in range(n):
        pivot, e_pivot = cur[:, 0], e_cur[:, 0]
        nonzero = np.abs(pivot) > e_pivot
        certain &= nonzero
        column_signs[:, k] = np.sign(pivot)
        if k == n - 1:
            break
        safe = np.where(nonzero, pivot, 1.0)
        gap = np.where(nonzero, np.abs(pivot) - e_pivot, 1.0)
        q = prev[:, 0] / safe
        e_q = ((e_prev[:, 0] + np.abs(q) * e_pivot) / gap + u * np.abs(q)) * grow + _TINY
        prod = q[:, None] * cur[:, 1:]
        e_prod = (
            np.abs(q)[:, None] * e_cur[:, 1:]
            + np.abs(cur[:, 1:]) * e_q[:, None]
            + e_q[:, None] * e_cur[:, 1:]
            + u * np.abs(prod)
        ) * grow + _TINY
        nxt = prev[:, 1:] - prod
        e_nxt = (e_prev[:, 1:] + e_prod + u * np.abs(nxt)) * grow + _TINY
        prev, e_prev = cur, e_cur
        cur = np.concatenate([nxt, np.zeros((rows, 1))], axis=1)
        e_cur = np.concatenate([e_nxt, np.zeros((rows, 1))], axis=1)
    certain &= np.all(np.isfinite(column_signs), axis=1)
    return np.cumprod(column_signs, axis=1), certain


# ---- the exact pass: polynomials are lists of Fractions, highest power first, no leading zeros


def _trim(f: list[Fraction]) -> list[Fraction]:
    start = 0
    while start < len(f) and f[start] == 0:
        start += 1
    return f[start:]


def _remainder(f: list[Fraction], g: list[Fraction]) -> list[Fraction]:
    f = list(f)
    while len(f) >= len(g):
        q = f[0] / g[0]
        for j in range(1, len(g)):
            f[j] -= q * g[j]
        f = _trim(f[1:])
    return f


def _sturm_index(f0: list[Fraction], f1: list[Fraction]) -> tuple[int, list[Fraction]]:
    """Cauchy index of f1 / f0 over the real line and gcd(f0, f1), by a Sturm sequence.

    f_(k+1) = -rem(f_(k-1), f_k), each scaled by a positive number; the index
    is V(-inf) - V(+inf), V the sign changes of the sequence (Sturm's theorem,
    valid for any degrees and a nonconstant gcd).
    """
    sequence = [f0]
    f1 = _trim(f1)
    while f1:
        sequence.append(f1)
        r = _remainder(sequence[-2], f1)
        f1 = [-c / abs(r[0]) for c in r] if r else []

    def changes(signs: list[int]) -> int:
        return sum(1 for x, y in pairwise(signs) if x != y)

    at_plus = [1 if f[0] > 0 else -1 for f in sequence]
    at_minus = [s if (len(f) - 1) % 2 == 0 else -s for s, f in zip(at_plus, sequence, strict=True)]
    return changes(at_minus) - changes(at_plus), sequence[-1]


def _real_roots(g: list[Fraction]) -> int:
    """Number of real roots of g, counted with multiplicity."""
    count = 0
    while len(g) > 1:
        degree = len(g) - 1
        derivative = [c * (degree - j) for j, c in enumerate(g[:-1])]
        distinct, g = _sturm_index(g, derivative)  # index of g'/g = distinct real roots
        count += distinct
    return count


def _exact_counts(p: Sequence[Fraction]) -> tuple[int, int]:
    """(right, imaginary) root counts of the exact monic polynomial p (highest power first)."""
    n = len(p) - 1
    A = [p[k] * (-1) ** (k // 2) if k % 2 == 0 else Fraction(0) for k in range(n + 1)]
    B = [p[k] * (-1) ** (k // 2) if k % 2 == 1 else Fraction(0) for k in range(1, n + 1)]
    index, G = _sturm_index(A, B)
    paired = len(G) - 1  # roots in pairs (s, -s)
    imaginary = _real_roots(G)
    rest = n - paired
    if (rest - index) % 2 or abs(index) > rest or (paired - imaginary) % 2:
        raise ArithmeticError(f"inconsistent root count for {p}: a bug in pendulum.stability._hurwitz")
    return (rest - index) // 2 + (paired - imaginary) // 2, imaginary


def _exact_determinants(p: Sequence[Fraction]) -> list[Fraction]:
    """Delta_1 ... Delta_n of p in exact arithmetic (Gaussian elimination on each leading minor)."""
    n = len(p) - 1
    H = [[p[2 * j - i + 1] if 0 <= 2 * j - i + 1 <= n else Fraction(0) for j in range(n)] for i in range(n)]
    deltas = []
    for k in range(1, n + 1):
        M = [row[:k] for row in H[:k]]
        det = Fraction(1)
        for c in range(k):
            pivot = next((r for r in range(c, k) if M[r][c] != 0), None)
            if pivot is None:
                det = Fraction(0)
                break
            if pivot != c:
                M[c], M[pivot] = M[pivot], M[c]
                det = -det
            det *= M[c][c]
            for r in range(c + 1, k):
                factor = M[r][c] / M[c][c]
                if factor:
                    M[r] = [x - factor * y for x, y in zip(M[r], M[c], strict=True)]
        deltas.append(det)
    return deltas


def _interval_routh(a: Sequence[float], bits: int) -> tuple[list[float], int] | None:
    """Routh's first column in interval arithmetic at ``bits`` of precision: (Delta_1..Delta_n, right) or None.

    mpmath's intervals round outward, so every interval contains the exact entry of the Routh array
    of the given floats; where each first-column entry excludes zero, its sign and so Routh's count
    are exact (as in the float pass, :func:`_routh_signs`, but at a precision that cancellation in a
    long array does not exhaust).  None if some entry still contains zero.
    """
    from mpmath.ctx_iv import MPIntervalContext

    iv = MPIntervalContext()
    iv.prec = bits
    a0 = iv.mpf(a[0])
    monic = [iv.mpf(x) / a0 for x in a]
    prev, cur = monic[0::2], monic[1::2]
    cur += [iv.mpf(0)] * (len(prev) - len(cur))
    n = len(a) - 1
    column = [cur[0]]
    for _ in range(1, n):
        pivot = cur[0]
        if 0 in pivot:
            return None
        q = prev[0] / pivot
        prev, cur = cur, [prev[j + 1] - q * cur[j + 1] for j in range(len(prev) - 1)] + [iv.mpf(0)]
        column.append(cur[0])
    if 0 in column[-1]:
        return None
    negative = [bool(entry.b < 0) for entry in column]  # the first column is Delta_k / Delta_(k-1)
    right = sum(x != y for x, y in zip([False, *negative], negative, strict=False))
    deltas, product = [], iv.mpf(1)
    for entry in column:
        product = product * entry
        deltas.append(float(product.mid))  # inf where it overflows float64; the sign is exact
    return deltas, right


def _multiprecision_routh(a: Sequence[float]) -> tuple[list[float], int] | None:
    """:func:`_interval_routh` at doubling precision, up to 64 bits per degree (plus 512); None beyond."""
    bits = _START_BITS
    while bits <= _BITS_PER_DEGREE * (len(a) - 1) + 512:
        decided = _interval_routh(a, bits)
        if decided is not None:
            return decided
        bits *= 2
    return None


def _to_float(q: Fraction) -> float:
    try:
        return float(q)
    except OverflowError:
        return math.inf if q > 0 else -math.inf


def hurwitz(coeffs: ArrayLike) -> HurwitzResult:
    """Routh-Hurwitz stability of polynomials given by their coefficients, vectorised and exact.

    Rows that floating point decides with certainty take the fast path; the
    others (vanishing or nearly vanishing determinants) are decided in exact
    rational arithmetic, see the module docstring.

    Parameters
    ----------
    coeffs : array_like, shape (n + 1,) or (B, n + 1)
        Real coefficients, highest power first (as :func:`pendulum.charpoly`
        returns them); each row is divided by its leading coefficient, which
        must be nonzero.

    Returns
    -------
    HurwitzResult
        Verdict, root counts by half-plane, determinants, and which
        determinant decided.

    Raises
    ------
    ValueError
        If the coefficients are not finite real numbers, the degree is below
        one or above :data:`MAX_DEGREE`, a leading coefficient is zero, or a
        row above degree :data:`MAX_EXACT_DEGREE` has a Hurwitz determinant
        that only the exact count can decide (zero, or nearly).

    Examples
    --------
    The upright equilibrium at the paper's gains is stable:

    >>> from pendulum import charpoly
    >>> r = hurwitz(charpoly("up"))
    >>> bool(r.stable), int(r.first_failure)
    (True, 0)

    (s^2 + 1)(s + 1)(s + 2) = s^4 + 3 s^3 + 3 s^2 + 3 s + 2 has roots +-j on the
    imaginary axis: Delta3 = 0 exactly, on the boundary.

    >>> r = hurwitz([1, 3, 3, 3, 2])
    >>> r.determinants, bool(r.stable), bool(r.unstable), int(r.first_failure)
    (array([3., 6., 0., 0.]), False, False, 3)
    >>> int(r.right), int(r.imaginary), bool(r.boundary)
    (0, 2, True)

    Vanishing determinants do not imply the boundary: s^4 + s^2 + 1 has all of
    them zero and two roots at 1/2 +- j sqrt(3)/2.

    >>> r = hurwitz([1, 0, 1, 0, 1])
    >>> r.determinants, bool(r.unstable), int(r.right), int(r.imaginary)
    (array([0., 0., 0., 0.]), True, 2, 0)
    """
    raw, batched = polynomial_rows(coeffs)
    n = raw.shape[1] - 1
    if n > MAX_DEGREE:
        raise InputError(
            f"coeffs: degree {n} is above MAX_DEGREE = {MAX_DEGREE}, the highest hurwitz decides in bounded "
            "time; split the polynomial into factors, or count its roots with numpy.roots"
        )
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # such rows are not certain
        if n <= 4:  # column-wise closed forms: the path that must stay fast
            raw_columns = raw.T
            columns = np.empty(raw_columns.shape)
            np.divide(raw_columns, raw_columns[0], out=columns)
            deltas, right, first_failure, certain = _closed_form_verdict(columns, raw_columns)
            deltas = deltas.T
        else:
            a = raw / raw[:, :1]
            deltas = hurwitz_determinants(a)
            signs, certain = _routh_signs(a)
            certain &= np.all(np.sign(deltas) == signs, axis=1)  # else det() got a sign wrong: redo exactly
            right, first_failure = _count_from_signs(np.ascontiguousarray((signs < 0).T))
    imaginary = np.zeros_like(right)
    for row in np.flatnonzero(~certain):
        decided = _multiprecision_routh(raw[row].tolist()) if n > 4 else None
        if decided is not None:
            values, right[row] = decided
            deltas[row] = values
            first_failure[row] = next((k + 1 for k, d in enumerate(values) if d < 0), 0)
            continue
        if n > MAX_EXACT_DEGREE:
            raise InputError(
                f"coeffs[{row}]: a Hurwitz determinant is zero or within 2^-{_BITS_PER_DEGREE * n + 512} of it "
                f"(roots on or symmetric about the imaginary axis?); the exact count that decides such rows "
                f"is limited to degree {MAX_EXACT_DEGREE}, this one has degree {n}"
            )
        p = [Fraction(x) for x in raw[row].tolist()]
        p = [x / p[0] for x in p]
        right[row], imaginary[row] = _exact_counts(p)
        exact = _exact_determinants(p)
        if (right[row] == 0 and imaginary[row] == 0) != all(d > 0 for d in exact):
            raise ArithmeticError(f"root count and Hurwitz determinants disagree for {raw[row]}: a bug")
        deltas[row] = [_to_float(d) for d in exact]
        first_failure[row] = next((k + 1 for k, d in enumerate(exact) if d <= 0), 0)
    stable = (right == 0) & (imaginary == 0)
    unstable = right > 0
    if not batched:
        return HurwitzResult(
            stable=stable[0],
            unstable=unstable[0],
            determinants=deltas[0],
            first_failure=first_failure[0],
            right=right[0],
            imaginary=imaginary[0],
        )
    return HurwitzResult(
        stable=stable,
        unstable=unstable,
        determinants=deltas,
        first_failure=first_failure,
        right=right,
        imaginary=imaginary,
    )
