"""The one track-event locator of the methods outside the compiled driver (CVODES and RK4).

It is the compiled driver's ``crossing()`` (``adaptive_events.c``) written for a step whose state at
any fraction theta of it comes from a callable: the step is sampled at theta = k/8, k = 1..8; the first
sample beyond the track's edge ``|x| = x_max`` brackets the crossing with the one before it; the
Illinois method (regula falsi) on ``g(theta) = side * x(theta) - x_max`` narrows the bracket to 2^-50 of
the step, and the end nearer the edge (never theta = 0) is the event.  A crossing is found whenever x
is beyond the track at the end of the step or at one of those seven interior points; an excursion that
leaves and re-enters between two neighbouring points (within 1/8 of the step) is not seen, as in C.
RK4 gives the state inside a step by cubic Hermite interpolation, CVODES by integrating again from the
step's start for the trial duration.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["SAMPLES", "first_crossing"]

#: Points at which a step is sampled (theta = k/SAMPLES, k = 1..SAMPLES), as the compiled driver does.
SAMPLES = 8
# The bracket's width at which the search stops (in units of the step), and its most iterations (the C's).
_RESOLUTION, _ITERATIONS = 2.0**-50, 200


def first_crossing(
    state_at: Callable[[float], np.ndarray], start: np.ndarray, end: np.ndarray, x_max: float, ix: int = 0
) -> tuple[float, np.ndarray] | None:
    """Where a step first leaves the track ``|x| <= x_max``: ``(theta, state)`` with theta in (0, 1], or None.

    Parameters
    ----------
    state_at : callable
        ``state_at(theta) -> state`` for theta in (0, 1): the state at that fraction of the step.
    start, end : numpy.ndarray, shape (4,)
        The states at theta = 0 and theta = 1 (the end is used as the last sample).
    x_max : float
        The track's half-length, m.
    ix : int
        The index of the cart position in the state.

    Returns
    -------
    tuple of (float, numpy.ndarray) or None
        The fraction of the step and the state there (on the edge to the rounding of the root), or
        None if no sample is beyond the track.

    Examples
    --------
    A step along which x = 2 theta, on a track of half-length 1: the cart reaches the edge halfway.

    >>> import numpy as np
    >>> line = lambda theta: np.array([2.0 * theta, 0.0, 2.0, 0.0])
    >>> theta, state = first_crossing(line, line(0.0), line(1.0), 1.0)
    >>> round(theta, 12), round(float(state[0]), 12)
    (0.5, 1.0)
    """
    lo, state_lo = 0.0, start
    hi = state_hi = None
    for k in range(1, SAMPLES + 1):
        theta = k / SAMPLES
        state = end if k == SAMPLES else state_at(theta)
        if not abs(state[ix]) <= x_max:  # off the track (or NaN, which ends the run anyway)
            hi, state_hi = theta, state
            break
        lo, state_lo = theta, state
    if hi is None:
        return None
    side = -1.0 if state_hi[ix] < 0 else 1.0
    g_lo, g_hi = side * state_lo[ix] - x_max, side * state_hi[ix] - x_max  # g_lo <= 0 < g_hi
    w_lo, w_hi = g_lo, g_hi  # the Illinois method's weighted values
    kept = 0  # the end kept by the last iteration: -1 lo, +1 hi
    for _ in range(_ITERATIONS):
        if not hi - lo > _RESOLUTION:
            break
        c = hi - w_hi * (hi - lo) / (w_hi - w_lo)
        if not lo < c < hi:
            c = 0.5 * (lo + hi)
        state = state_at(c)
        g = side * state[ix] - x_max
        if g == 0.0:
            return c, state
        if g < 0.0:
            lo, state_lo, g_lo, w_lo = c, state, g, g
            if kept == 1:
                w_hi *= 0.5
            kept = 1
        else:  # beyond the edge, or NaN
            hi, state_hi, g_hi, w_hi = c, state, g, g
            if kept == -1:
                w_lo *= 0.5
            kept = -1
    if -g_lo < g_hi and lo > 0.0:  # the end nearer the edge (never theta = 0)
        return lo, state_lo
    return hi, state_hi
