"""DOP853 references (SciPy, rtol = atol = 1e-12, the peers' own right-hand side), kept in memory per process.

- :func:`case1` is case 1 on its 2001-point grid; :func:`error` is the
  accuracy measure of the work-precision benchmark: the largest absolute
  difference from it over all four states and all output times.
- :func:`final_states` is the final state of each of several runs, for the
  batch benchmarks (any plant's, given its right-hand side).  A run whose
  reference leaves ``RUNAWAY`` (the cart or pendulum running away: it then
  needs ever smaller steps, up to minutes of DOP853) or needs more than
  ``MAX_STEPS`` steps gets a row of NaN and is left out of the error
  statistics.

The reference's own error, estimated once against DOP853 at rtol = atol =
1e-14, is about 3e-9 in case 1 (``thetadot``), so errors below ~1e-8 are not
resolved by it.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from bench.peers import scipy_peers

__all__ = ["ATOL", "MAX_STEPS", "RTOL", "RUNAWAY", "case1", "error", "final_states"]

#: Tolerances of every reference.
RTOL = ATOL = 1e-12
#: A reference run stops (and is marked NaN) once a state exceeds this in magnitude (m, rad, m/s, rad/s).
RUNAWAY = 1e3
#: ... or after this many DOP853 steps (a run that settles takes 1,000-5,000 over 10 s).
MAX_STEPS = 50_000


@cache
def case1() -> np.ndarray:
    """Case 1, 20 s, on 2001 evenly spaced times: DOP853 at rtol = atol = 1e-12.

    Returns
    -------
    numpy.ndarray, shape (2001, 4)
        The reference states (read-only).
    """
    states = scipy_peers.solve("DOP853", RTOL, ATOL)
    states.flags.writeable = False
    return states


def error(states) -> float:
    """Largest absolute difference from :func:`case1` over all states and output times.

    Parameters
    ----------
    states : array_like, shape (2001, 4)
        A run of case 1 on the reference grid.

    Returns
    -------
    float
        ``max |states - reference|`` (inf if ``states`` is not finite).
    """
    diff = np.abs(np.asarray(states, dtype=float) - case1())
    return float(diff.max()) if np.isfinite(diff).all() else math.inf


def final_states(x0, t_final: float, *, rhs=None) -> np.ndarray:
    """DOP853 final states of several runs, one at a time (no cache: call it once and keep the result).

    Parameters
    ----------
    x0 : array_like, shape (B, n)
        Initial states.
    t_final : float
        End time, s.
    rhs : callable, optional
        ``f(t, y)``, the closed loop's right-hand side (default: the cart-pole's under law (9),
        :func:`bench.peers.scipy_peers.rhs`; the double cart-pole's is
        :func:`bench.peers.double_cartpole_numba.scipy_rhs`).

    Returns
    -------
    numpy.ndarray, shape (B, n)
        States at ``t_final``; NaN rows for runs that run away (see ``RUNAWAY``, ``MAX_STEPS``).
    """
    from scipy.integrate import DOP853

    x0 = np.atleast_2d(np.asarray(x0, dtype=float))
    out = np.full(x0.shape, np.nan)
    for i, row in enumerate(x0):
        # the stepper itself, not solve_ivp: solve_ivp has no step limit, and a runaway run can take minutes
        solver = DOP853(rhs or scipy_peers.rhs, 0.0, row, t_final, rtol=RTOL, atol=ATOL)
        for _ in range(MAX_STEPS):
            if solver.status != "running" or not np.abs(solver.y).max() <= RUNAWAY:
                break
            solver.step()
        if solver.status == "finished" and np.abs(solver.y).max() <= RUNAWAY:
            out[i] = solver.y
    return out
