"""Admissible gains: the upright equilibrium stable and the hanging one unstable (Section III-C).

The paper asks for gains that make theta = 0 locally asymptotically stable and
theta = pi unstable.  Both halves are decided exactly from the generated
characteristic coefficients: the first by Routh-Hurwitz, the second by a
negative coefficient or the exact root count of :func:`~pendulum.stability.hurwitz`.
The second half is implied by the first: a4 of the upright polynomial is
``g k1 l m / D`` and a4 of the hanging one is ``-g k1 l m / D`` with ``D > 0``,
so upright stability (a4 > 0) forces k1 > 0 and hence a positive real root
of the hanging polynomial.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from numpy.polynomial import Polynomial

from pendulum.errors import InputError
from pendulum.model import (
    EMITTED_CONTROLLERS,
    Controller,
    Params,
    Unified,
    evaluate,
    gain_rows,
)
from pendulum.stability._hurwitz import hurwitz, quartic_determinants, stable_columns
from pendulum.stability._linearization import checked, coefficient_rows, emitted_name
from pendulum.stability._verdict import NONFINITE, UNSURE, YES, verdict_codes

__all__ = ["admissible_intervals", "is_admissible"]


def _verdict(emitted: str, rows: np.ndarray, p: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
    """(B,) admissible, exactly, for (B, j) gain rows completed from ``base`` (k,) (default: rows are whole).

    The fused compiled pass (:func:`~pendulum.stability._verdict.verdict_codes`) decides the rows whose
    determinants clear their rounding bound; the others, and every row where no compiler is found,
    go through the same arithmetic in numpy (:func:`~pendulum.stability.stable_columns`), which hands
    uncertain rows to the exact count of :func:`~pendulum.stability.hurwitz`.
    """
    base = rows[0] if base is None else base
    codes = verdict_codes(emitted, rows, base, p)
    if codes is None:
        return _numpy_verdict(emitted, _whole(rows, base).T, p)
    if (codes == NONFINITE).any():
        raise _overflow(int(np.argmax(codes == NONFINITE)))
    admissible = codes == YES
    unsure = codes == UNSURE
    if unsure.any():
        admissible[unsure] = _numpy_verdict(emitted, _whole(rows[unsure], base).T, p)
    return admissible


def _whole(rows: np.ndarray, base: np.ndarray) -> np.ndarray:
    """(B, k) rows: the given (B, j) columns, then ``base[j:]``."""
    if rows.shape[1] == base.size:
        return np.ascontiguousarray(rows)
    rest = np.broadcast_to(base[rows.shape[1] :], (rows.shape[0], base.size - rows.shape[1]))
    return np.ascontiguousarray(np.concatenate([rows, rest], axis=1))


def _numpy_verdict(emitted: str, columns: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The exact verdict on (k, B) gain columns in numpy."""
    columns = np.ascontiguousarray(columns)
    up, down = coefficient_rows(emitted, "up", columns, p), coefficient_rows(emitted, "down", columns, p)
    if not (np.isfinite(up).all() and np.isfinite(down).all()):
        raise _overflow(int(np.argmin(np.isfinite(up).all(axis=0) & np.isfinite(down).all(axis=0))))
    up_stable = stable_columns(up)
    down_unstable = np.logical_or.reduce(down < 0, axis=0)  # a negative coefficient: a root with Re > 0
    rest = up_stable & ~down_unstable  # none for law (9): up stable forces a4 < 0 down
    if rest.any():
        down_unstable[rest] = hurwitz(down[:, rest].T).unstable
    return up_stable & down_unstable


def _overflow(row: int) -> InputError:
    return InputError(f"gains[{row}]: the characteristic polynomial overflows (a value too large for float64)")


def _condition_polynomials(form: np.ndarray, base: np.ndarray, column: int) -> list[list[int]]:
    """The Routh-Hurwitz conditions a_1..a_4, Delta_2, Delta_3 as exact polynomials in one gain.

    ``form`` (n + 1, k + 1) is the emitted affine map ``coeffs = form[:, 0] + form[:, 1:] gains`` for
    one plant; ``base`` holds the other gains, and ``column`` is the one that varies.  Every float is
    a dyadic rational, so each coefficient ``offset + slope * gain`` and the determinants built from
    them are exact (Fractions): no finite differences, and no cancellation or overflow, however far
    the plant's scale is from 1 (a slope from differences of probes at gain 0, 1, 2 was lost to
    rounding at M = m = 1e14, where the offset of a2 is 2e15 times the slope).  The results are
    cleared of their (power-of-two) denominators: integer coefficients, lowest power first.
    """
    gains = [Fraction(float(v)) for v in base]
    gains[column] = Fraction(0)
    a = []
    for i in range(1, form.shape[0]):
        row = [Fraction(float(v)) for v in form[i]]
        offset = row[0] + sum(c * v for c, v in zip(row[1:], gains, strict=True))
        a.append(Polynomial(np.array([offset, row[column + 1]], dtype=object)))
    polynomials = []
    for poly in (*a, *quartic_determinants(*a)[1:3]):
        coeffs = list(poly.coef)
        scale = max(c.denominator for c in coeffs)  # a power of two: the lcm of the denominators
        polynomials.append([int(c * scale) for c in coeffs])
    return polynomials


def _sign_at(coeffs: list[int], x: float) -> int:
    """The exact sign of the integer polynomial (lowest power first) at the float x."""
    p, q = x.as_integer_ratio()
    d = len(coeffs) - 1
    value = sum(c * p**j * q ** (d - j) for j, c in enumerate(coeffs))  # q^d P(x), q > 0
    return (value > 0) - (value < 0)


def _refine(coeffs: list[int], x: float) -> float:
    """A float where the exact polynomial changes sign, next to the approximate root x (else x)."""
    if x == 0 or _sign_at(coeffs, x) == 0:
        return x
    for delta in (2.0**-40, 2.0**-30, 2.0**-20, 2.0**-10):
        lo, hi = sorted((x * (1 - delta), x * (1 + delta)))
        s_lo, s_hi = _sign_at(coeffs, lo), _sign_at(coeffs, hi)
        if s_lo == 0 or s_hi == 0:
            return lo if s_lo == 0 else hi
        if s_lo != s_hi:
            while (mid := lo + (hi - lo) / 2) not in (lo, hi):  # bisection down to adjacent floats
                s_mid = _sign_at(coeffs, mid)
                if s_mid == 0:
                    return mid
                lo, hi = (mid, hi) if s_mid == s_lo else (lo, mid)
            return lo if abs(_value(coeffs, lo)) <= abs(_value(coeffs, hi)) else hi
    return x  # a double root, or a complex pair close to the axis: its sign does not change here


def _value(coeffs: list[int], x: float) -> Fraction:
    t = Fraction(x)
    return sum((c * t**j for j, c in enumerate(coeffs)), Fraction(0))


def _log2(n: int) -> float:
    return math.log2(abs(n))


def _real_roots(coeffs: list[int]) -> list[float]:
    """The real roots of an integer polynomial (lowest power first) as floats, each where its sign changes.

    numpy finds the roots of the polynomial scaled by a power of two (exact) so that every root is
    at most 2 in magnitude and the monic coefficients at most 1; each real one is then moved to the
    float next to which the exact polynomial changes sign (:func:`_refine`).  Roots that are complex
    beyond rounding are dropped; one kept in doubt only adds a break that the verdict confirms.
    """
    coeffs = list(coeffs)
    while coeffs and coeffs[-1] == 0:
        coeffs.pop()
    roots: list[float] = []
    if len(coeffs) > 1 and coeffs[0] == 0:
        roots.append(0.0)
        while coeffs[0] == 0:
            coeffs.pop(0)
    d = len(coeffs) - 1
    if d < 1:
        return roots
    lead = coeffs[-1]
    # Cauchy-type bound: every root is below 2 max_j |c_j / c_d|^(1 / (d - j)) in magnitude
    r = 1 + max(math.ceil((_log2(c) - _log2(lead)) / (d - j)) for j, c in enumerate(coeffs[:-1]) if c)
    monic = [float(Fraction(c, lead) * Fraction(2) ** (r * (j - d))) for j, c in enumerate(coeffs)]
    for z in np.polynomial.polynomial.polyroots(monic):
        if abs(z.imag) > 1e-6 * max(1.0, abs(z.real)):
            continue
        x = math.ldexp(float(z.real), r)
        if math.isfinite(x):
            roots.append(_refine(coeffs, x))
    return roots


def is_admissible(gains=None, *, params: Params = Params(), controller: Controller = Unified()) -> np.ndarray:
    """Whether the upright equilibrium is stable and the hanging one unstable, vectorised.

    Parameters
    ----------
    gains : array_like, shape (j,) or (B, j), optional
        A batch of gains, the first j of ``controller.gain_names`` (for law
        (9) ``[k1, k2, k3, k4]`` suffices), the rest from ``controller``;
        default: the controller's own gains.
    params : Params
        The plant.
    controller : Controller
        A controller whose closed-loop analysis derive/ emitted (law (9)).

    Returns
    -------
    numpy.ndarray of bool, shape () or (B,)

    Raises
    ------
    TypeError
        If ``params`` or ``controller`` has the wrong type, or ``gains`` is a controller.
    ValueError
        For badly shaped or non-finite gains, or a controller without an emitted analysis.

    Examples
    --------
    >>> from pendulum import Params, Unified
    >>> bool(is_admissible())     # the paper's design
    True
    >>> is_admissible([[2, 140, 6, 60], [2, 30, 6, 60], [-2, 140, 6, 60]])
    array([ True, False, False])
    """
    params, controller = checked(params, controller)
    emitted = emitted_name(controller, "is_admissible")
    rows, batched = gain_rows(controller, gains, complete=False)
    verdict = _verdict(emitted, rows, params.vector(), np.asarray(controller.vector(), dtype=float))
    return verdict if batched else verdict[0]


def admissible_intervals(gain: str, *, params: Params = Params(), controller: Controller = Unified()) -> tuple:
    """The values of one gain, the others fixed, for which the gains are admissible.

    Each characteristic coefficient is affine in each gain, so every
    Routh-Hurwitz condition is a polynomial in it; the intervals run between
    the real roots of those polynomials, and each is confirmed by
    :func:`is_admissible` at an interior point.

    Parameters
    ----------
    gain : str
        The gain to vary: one that enters the linearisation (for law (9): k1..k4).
    params : Params
        The plant.
    controller : Controller
        The other gains (and the starting value of ``gain``, which does not matter).

    Returns
    -------
    tuple of (float, float)
        Disjoint open intervals, sorted, with ``-inf``/``inf`` for unbounded ends;
        empty if no value is admissible.

    Raises
    ------
    TypeError
        If ``params`` or ``controller`` has the wrong type.
    ValueError
        For another gain name, or a controller without an emitted analysis.

    Examples
    --------
    How far each of the paper's gains can move alone (paper's plant, beta = 1e-4):

    >>> [(round(lo, 3), round(hi, 3)) for lo, hi in admissible_intervals("k2")]
    [(40.131, inf)]
    >>> [(round(lo, 3), round(hi, 3)) for lo, hi in admissible_intervals("k1")]
    [(0.0, 11.987)]
    """
    params, controller = checked(params, controller)
    emitted = emitted_name(controller, "admissible_intervals")
    varied = EMITTED_CONTROLLERS[emitted]["linear_gains"]
    if gain not in varied:
        raise InputError(
            f"gain must be one of {', '.join(varied)} (the gains that enter the linearisation), got {gain!r}"
        )
    p = params.vector()
    column = controller.gain_names.index(gain)
    base = np.asarray(controller.vector(), dtype=float)
    breaks: list[float] = []
    for which in ("up", "down"):
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            form = np.asarray(evaluate(f"charpoly_{emitted}_{which}_affine", p)[0], dtype=float)
        if not np.all(np.isfinite(form)):
            raise InputError(
                f"the characteristic polynomial of {which!r} overflows for this plant (a value too large for "
                "float64); use parameters of a physical plant"
            )
        for poly in _condition_polynomials(form, base, column):
            breaks.extend(_real_roots(poly))
    edges = np.unique(breaks)
    if edges.size == 0:
        inside = np.array([0.0])
        bounds = [(-np.inf, np.inf)]
    else:
        # far enough outside every edge to be a different float, however large the edges are
        span = max(float(np.ptp(edges)), float(np.max(np.abs(edges)))) or 1.0
        inside = np.concatenate([[edges[0] - span], (edges[:-1] + edges[1:]) / 2, [edges[-1] + span]])
        bounds = list(zip(np.concatenate([[-np.inf], edges]), np.concatenate([edges, [np.inf]]), strict=True))
    trial = np.repeat(controller.vector()[None, :], inside.size, axis=0)
    trial[:, column] = inside
    keep = _verdict(emitted, trial, p)
    intervals: list[tuple[float, float]] = []
    for (lo, hi), ok in zip(bounds, keep, strict=True):
        if not ok:
            continue
        if intervals and intervals[-1][1] == lo:
            intervals[-1] = (intervals[-1][0], float(hi))  # a root of a condition that does not flip it
        else:
            intervals.append((float(lo), float(hi)))
    return tuple(intervals)
