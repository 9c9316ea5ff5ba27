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

import numpy as np
from numpy.polynomial import Polynomial

from pendulum.model import EMITTED_CONTROLLERS, Controller, Params, Unified, check_controller, check_params, gain_rows
from pendulum.stability._hurwitz import hurwitz, quartic_determinants, stable_columns
from pendulum.stability._linearization import coefficient_rows, emitted_name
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


def _overflow(row: int) -> ValueError:
    return ValueError(f"gains[{row}]: the characteristic polynomial overflows (a value too large for float64)")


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
    params, controller = check_params(params), check_controller(controller)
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
    params, controller = check_params(params), check_controller(controller)
    emitted = emitted_name(controller, "admissible_intervals")
    varied = EMITTED_CONTROLLERS[emitted]["linear_gains"]
    if gain not in varied:
        raise ValueError(
            f"gain must be one of {', '.join(varied)} (the gains that enter the linearisation), got {gain!r}"
        )
    p = params.vector()
    column = controller.gain_names.index(gain)
    probe = np.repeat(controller.vector()[None, :], 3, axis=0)
    probe[:, column] = [0.0, 1.0, 2.0]
    breaks = []
    for which in ("up", "down"):
        values = coefficient_rows(emitted, which, np.ascontiguousarray(probe.T), p).T
        slope, offset = values[1] - values[0], values[0]
        if not np.allclose(values[2], offset + 2 * slope, rtol=1e-9, atol=1e-12):
            raise RuntimeError(f"coefficients of {which!r} are not affine in {gain}; regenerate derive/")
        a = [Polynomial([offset[i], slope[i]]) for i in range(1, 5)]
        for poly in (*a, *quartic_determinants(*a)[1:3]):
            roots = poly.trim().roots() if poly.trim().degree() > 0 else []
            breaks.extend(r.real for r in roots if abs(r.imag) <= 1e-7 * (1 + abs(r.real)))
    edges = np.unique(breaks)
    if edges.size == 0:
        inside = np.array([0.0])
        bounds = [(-np.inf, np.inf)]
    else:
        span = max(1.0, float(np.ptp(edges)))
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
