"""Admissible gains: the upright equilibrium stable and the hanging one unstable (Section III-C).

The paper asks for gains that make theta = 0 locally asymptotically stable and
theta = pi unstable.  Both halves are decided exactly from the generated
characteristic coefficients: the first by Routh-Hurwitz, the second by a
negative coefficient or Hurwitz determinant (:class:`~pendulum.routh_hurwitz.HurwitzResult`).
The second half is implied by the first: a4 of the upright polynomial is
``g k1 l m / D`` and a4 of the hanging one is ``-g k1 l m / D`` with ``D > 0``,
so upright stability (a4 > 0) forces k1 > 0 and hence a positive real root
of the hanging polynomial.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import Polynomial

from pendulum.controller import GAIN_NAMES, Unified
from pendulum.linearization import _coefficient_rows, _coefficients, _params, gain_batch
from pendulum.params import Params
from pendulum.routh_hurwitz import _quartic_rows

__all__ = ["admissible_intervals", "is_admissible"]

_LINEAR_GAINS = GAIN_NAMES[:4]  # c and x_ref do not enter the linearisation at rest


def _verdict(gains: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(B,) admissible for (B, 6) gains; works on contiguous (k, B) rows for speed."""
    columns = np.ascontiguousarray(gains.T)
    up = _coefficient_rows("up", columns, p)
    down = _coefficient_rows("down", columns, p)
    up_stable = np.logical_and.reduce(_quartic_rows(up) > 0, axis=0)
    down_unstable = np.logical_or.reduce(down < 0, axis=0) | np.logical_or.reduce(_quartic_rows(down) < 0, axis=0)
    return up_stable & down_unstable


def is_admissible(params: Params, gains) -> np.ndarray:
    """Whether the upright equilibrium is stable and the hanging one unstable, vectorised.

    Parameters
    ----------
    params : Params
        The plant.
    gains : Unified, sequence of Unified, or array_like
        One controller or a batch: shape (4,), (6,), (B, 4) or (B, 6), columns
        ordered as :data:`pendulum.GAIN_NAMES` (see :func:`pendulum.linearization.gain_batch`).

    Returns
    -------
    numpy.ndarray of bool, shape () or (B,)

    Raises
    ------
    ValueError
        For badly shaped or non-finite gains, or params that are not a Params.

    Examples
    --------
    >>> from pendulum import Params, Unified
    >>> bool(is_admissible(Params(), Unified()))     # the paper's design
    True
    >>> is_admissible(Params(), [[2, 140, 6, 60], [2, 30, 6, 60], [-2, 140, 6, 60]])
    array([ True, False, False])
    """
    batch, batched = gain_batch(gains)
    verdict = _verdict(batch, _params(params))
    return verdict if batched else verdict[0]


def admissible_intervals(gain: str, params: Params = Params(), controller: Unified = Unified()) -> tuple:
    """The values of one gain, the others fixed, for which the gains are admissible.

    Each characteristic coefficient is affine in each gain, so every
    Routh-Hurwitz condition is a polynomial in it; the intervals run between
    the real roots of those polynomials, and each is confirmed by
    :func:`is_admissible` at an interior point.

    Parameters
    ----------
    gain : {"k1", "k2", "k3", "k4"}
        The gain to vary.
    params : Params
        The plant.
    controller : Unified
        The other gains (and the starting value of ``gain``, which does not matter).

    Returns
    -------
    tuple of (float, float)
        Disjoint open intervals, sorted, with ``-inf``/``inf`` for unbounded ends;
        empty if no value is admissible.

    Raises
    ------
    ValueError
        For another gain name, or a controller that is not a Unified.

    Examples
    --------
    How far each of the paper's gains can move alone (paper's plant, beta = 1e-4):

    >>> [(round(lo, 3), round(hi, 3)) for lo, hi in admissible_intervals("k2")]
    [(40.131, inf)]
    >>> [(round(lo, 3), round(hi, 3)) for lo, hi in admissible_intervals("k1")]
    [(0.0, 11.987)]
    """
    if gain not in _LINEAR_GAINS:
        raise ValueError(f"gain must be one of {', '.join(_LINEAR_GAINS)}, got {gain!r}")
    if not isinstance(controller, Unified):
        raise ValueError(f"controller must be a pendulum.Unified, got {type(controller).__name__}")
    p = _params(params)
    column = GAIN_NAMES.index(gain)
    probe = np.repeat(controller.vector()[None, :], 3, axis=0)
    probe[:, column] = [0.0, 1.0, 2.0]
    breaks = []
    for which in ("up", "down"):
        values = _coefficients(which, probe, p)
        slope, offset = values[1] - values[0], values[0]
        if not np.allclose(values[2], offset + 2 * slope, rtol=1e-9, atol=1e-12):
            raise RuntimeError(f"coefficients of {which!r} are not affine in {gain}; regenerate derive/")
        a = [Polynomial([offset[i], slope[i]]) for i in range(1, 5)]
        d2 = a[0] * a[1] - a[2]
        d3 = a[2] * d2 - a[0] ** 2 * a[3]
        for poly in (*a, d2, d3):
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
    keep = _verdict(trial, p)
    intervals: list[tuple[float, float]] = []
    for (lo, hi), ok in zip(bounds, keep, strict=True):
        if not ok:
            continue
        if intervals and intervals[-1][1] == lo:
            intervals[-1] = (intervals[-1][0], float(hi))  # a root of a condition that does not flip it
        else:
            intervals.append((float(lo), float(hi)))
    return tuple(intervals)
