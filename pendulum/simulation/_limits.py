"""Documented limits on the sizes a user can ask for, checked before anything is allocated."""

from __future__ import annotations

import math

import numpy as np

from pendulum.errors import InputError

__all__ = [
    "MAX_OUTPUT_VALUES",
    "MAX_RK4_STEPS",
    "MAX_RUNS",
    "MAX_STEPS",
    "MAX_TOLERANCE",
    "AccuracyWarning",
    "check_max_steps",
    "check_output_size",
    "check_steps",
    "rk4_unstable",
    "tolerance_problems",
]


class AccuracyWarning(UserWarning):
    """A run was asked for at settings that cannot give a meaningful result (its status is then "inaccurate").

    Raised (as a warning) by :func:`pendulum.simulate` and :func:`pendulum.simulate_batch` for a
    tolerance above :data:`MAX_TOLERANCE` or an RK4 step beyond the stability limit of the closed
    loop's fastest mode; the same text is kept in the result (``Trajectory.warnings``,
    ``BatchResult.info["warnings"]``).
    """


#: Largest ``rtol``/``atol`` trusted: above it the error control no longer bounds anything (case 1 with
#: DOPRI5 at rtol = 1 ends 240 m off the track's centre with a peak force of 4e7 N, and says "ok").
MAX_TOLERANCE = 1e-2

# RK4 resolves a mode lambda while |h lambda| stays below 2.785, its stability boundary on the negative
# real axis; a stable mode (Re lambda < 0) is tested exactly, |R(h lambda)| <= 1.  Every z with |z| <= 2.5
# passes both tests (the region's boundary in the left half-plane comes within 2.6-2.7 of 0), so a Jacobian
# with h ||A||_inf <= 2.5 needs no eigenvalues (||A||_inf bounds |lambda|): most batches skip np.linalg.eigvals,
# which costs 8 us per 4 x 4 matrix.
_RK4_RADIUS, _RK4_SAFE_RADIUS = 2.785, 2.5

#: Most numbers a result may hold (runs x output times x 4 states): 5e7 float64, 400 MB.  Chosen so that
#: a run at the limit fits the working memory of a small machine with its metrics: measured peak RSS above
#: the ~60 MB of the interpreter, numpy and casadi, at the limit, is 1.0 to 1.6 times the states' bytes for
#: every method of simulate and simulate_batch, and 1.8 times the trajectory (t, states, u) with the metrics
#: that `pendulum simulate` computes (tests/test_memory_limits.py).
MAX_OUTPUT_VALUES = 50_000_000

#: Most fixed RK4 steps of one run (about a quarter of an hour of compiled stepping).
MAX_RK4_STEPS = 1_000_000_000

#: Most steps an adaptive run (or CVODES between two output times) may be allowed, ``max_steps``: the
#: C drivers count them in 64-bit integers, and a billion steps is hours of stepping.
MAX_STEPS = 1_000_000_000

#: Most runs of one batch.
MAX_RUNS = 100_000_000


def check_output_size(runs: int, n_points: int, what: str = "n_points") -> None:
    """ValueError naming ``what`` if ``runs * n_points * 4`` numbers exceed :data:`MAX_OUTPUT_VALUES`.

    Called by :func:`pendulum.simulate` and :func:`pendulum.simulate_batch` before they allocate
    anything (and by the command line, naming its option).

    Parameters
    ----------
    runs : int
        Runs of the result.
    n_points : int
        Output times of each run.
    what : str
        The argument or option that set the size, for the message (``"n_points"``, ``"--n-points"``).

    Raises
    ------
    pendulum.errors.InputError
        If the result would hold more than :data:`MAX_OUTPUT_VALUES` numbers (the message gives both
        sizes in bytes), or ``runs`` exceeds :data:`MAX_RUNS`.

    Examples
    --------
    >>> check_output_size(1, 2001)
    >>> check_output_size(1000, 100_000, "--n-points")
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: --n-points: 1000 run(s) x 100000 output times x 4 states is 4e+08 numbers \
(3.2 GB), more than the limit of 5e+07 (400 MB); ask for fewer output times
    """
    values = runs * n_points * 4
    if values > MAX_OUTPUT_VALUES:
        raise InputError(
            f"{what}: {runs} run(s) x {n_points} output times x 4 states is {values:.3g} numbers "
            f"({_size(values * 8)}), more than the limit of {MAX_OUTPUT_VALUES:.3g} ({_size(MAX_OUTPUT_VALUES * 8)}); "
            "ask for fewer output times"
        )
    if runs > MAX_RUNS:
        raise InputError(f"{runs} runs is more than the limit of {MAX_RUNS:.3g} per batch; split the batch")


def check_max_steps(value, owner: str = "simulate") -> int:
    """``max_steps`` as an int from 1 to :data:`MAX_STEPS`, else ValueError naming ``owner.max_steps``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= MAX_STEPS:
        raise InputError(f"{owner}.max_steps must be a positive integer at most {MAX_STEPS:.0e}, got {value!r}")
    return int(value)


def _size(nbytes: float) -> str:
    """A byte count in MB or GB, for messages."""
    return f"{nbytes / 1e9:.3g} GB" if nbytes >= 1e9 else f"{nbytes / 1e6:.3g} MB"


def check_steps(t_final: float, dt: float) -> int:
    """The number of RK4 steps of a run; ValueError naming ``t_final``/``dt`` above :data:`MAX_RK4_STEPS`."""
    steps = t_final / dt
    if not math.isfinite(steps) or steps > MAX_RK4_STEPS:
        raise InputError(
            f"t_final / dt = {steps:.3g} RK4 steps, more than the limit of {MAX_RK4_STEPS:.3g}; "
            "use a larger dt or a shorter t_final"
        )
    return max(1, math.ceil(steps))


def tolerance_problems(rtol: float, atol: float, option: str = "") -> list[str]:
    """The messages for ``rtol``/``atol`` above :data:`MAX_TOLERANCE` (empty if both are sane).

    Parameters
    ----------
    rtol, atol : float
        The tolerances of a run.
    option : str
        The prefix of the names in the message (``"--"`` on the command line).

    Returns
    -------
    list of str
        One message per tolerance above the limit, as :class:`AccuracyWarning` says it.

    Examples
    --------
    >>> tolerance_problems(1e-8, 1e-8)
    []
    >>> tolerance_problems(1.0, 1e-8, option="--")[0].split(":")[0]
    '--rtol = 1 is above 0.01'
    """
    problems = []
    for name, value in (("rtol", rtol), ("atol", atol)):
        if value > MAX_TOLERANCE:
            problems.append(
                f"{option}{name} = {value:g} is above {MAX_TOLERANCE:g}: the error control no longer bounds the "
                f"error and the result may be meaningless; use {option}{name} <= {MAX_TOLERANCE:g}"
            )
    return problems


def _rk4_fails(z: np.ndarray) -> np.ndarray:
    """Whether RK4 fails on the modes h lambda = z: unstable on a stable mode, or not resolving any other."""
    amplification = np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)
    return np.where(z.real < 0, amplification > 1 + 1e-12, np.abs(z) > _RK4_RADIUS)


def rk4_unstable(jacobians: np.ndarray, h: float) -> tuple[np.ndarray, float, float]:
    """Which of the (P, 4, 4) closed-loop Jacobians an RK4 step ``h`` fails on, the largest step that passes, and
    the fastest mode's ``|lambda|``.

    Parameters
    ----------
    jacobians : array_like, shape (P, n, n)
        Jacobians of the closed loop at P states, 1/s.
    h : float
        The RK4 step, s.

    A stable mode (Re lambda < 0) fails when RK4's amplification ``|R(h lambda)|``,
    ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``, exceeds 1; any other mode when ``|h lambda|`` exceeds 2.785
    (RK4's stability boundary on the real axis), beyond which it is not resolved at all.  Non-finite
    Jacobians are skipped (returns no failure for them).

    Returns
    -------
    tuple of (numpy.ndarray of bool (P,), float, float)
        The failing points, the largest step (s) that passes at every point, and the largest ``|lambda|``
        (1/s) among the points that needed their eigenvalues (``h ||A||_inf > 2.5``; else 0).

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[[-100.0]]])  # one mode at -100 1/s: RK4 is stable for h <= 0.02785 s
    >>> bad, limit, fastest = rk4_unstable(A, 0.03)
    >>> bad.tolist(), round(limit, 5), fastest
    ([True], 0.02785, 100.0)
    """
    jacobians = np.asarray(jacobians, dtype=float)
    with np.errstate(all="ignore"):
        norms = np.abs(jacobians).sum(axis=2).max(axis=1)
    doubtful = np.isfinite(norms) & (h * norms > _RK4_SAFE_RADIUS)  # (NaN norms: skipped)
    eigenvalues = np.zeros((int(np.count_nonzero(doubtful)), jacobians.shape[1]), dtype=complex)
    if eigenvalues.size:
        eigenvalues[:] = np.linalg.eigvals(jacobians[doubtful])
    bad = np.zeros(jacobians.shape[0], dtype=bool)
    bad[doubtful] = _rk4_fails(h * eigenvalues).any(axis=1)
    fastest = float(np.abs(eigenvalues).max()) if eigenvalues.size else 0.0
    lo, hi = 0.0, h  # the largest passing step, by bisection (the region is star-shaped about 0 along a ray)
    if bad.any():
        modes = eigenvalues[bad[doubtful]].ravel()
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if not _rk4_fails(mid * modes).any() else (lo, mid)
    else:
        lo = h
    return bad, lo, fastest
