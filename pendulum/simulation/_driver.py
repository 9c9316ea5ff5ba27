"""The one path every run takes, single or batch: warn about the settings, build the method, integrate, and
fall back where the default method cannot be built."""

from __future__ import annotations

import warnings

import numpy as np

from pendulum.simulation._cache import CompilerError
from pendulum.simulation._limits import AccuracyWarning
from pendulum.simulation._methods import FALLBACK_METHOD, METHODS, Method, Outcome, Runs, Settings

__all__ = ["drive"]


def drive(
    method: Method, runs: Runs, settings: Settings, out: np.ndarray, *, defaulted: bool, owner: str
) -> tuple[Method, Settings, Outcome, np.ndarray, list[str]]:
    """Integrate ``runs`` with ``method`` into ``out`` (B, n_out, 4).

    Warns (:class:`AccuracyWarning`) before the run about settings that cannot give a meaningful
    result.  A default method (``defaulted``) whose compiled code cannot be built (a full disk, an
    unwritable cache, a broken compiler) warns, saying why, and the runs use :data:`FALLBACK_METHOD`
    at the same tolerances; a method asked for by name raises the CompilerError.

    Returns
    -------
    The method used, its settings, the outcome, the runs (B,) made at untrustworthy settings, and the
    messages about them.
    """
    inaccurate, problems = method.accuracy_problems(runs, settings)
    for problem in problems:  # before the runs, which may fail because of them
        warnings.warn(problem, AccuracyWarning, stacklevel=3)
    try:
        method.prepare(runs.loop)
    except CompilerError as error:
        if not defaulted:
            raise
        warnings.warn(
            f"pendulum: the default method {method.name!r} needs compiled C, and {error}; {owner} uses "
            f"method={FALLBACK_METHOD!r} instead (pass method={FALLBACK_METHOD!r} to choose it, or fix the cause "
            f"to get {method.name!r})",
            RuntimeWarning,
            stacklevel=3,
        )
        method = METHODS[FALLBACK_METHOD]
        settings = method.settings(owner, rtol=settings.rtol, atol=settings.atol, max_steps=settings.max_steps)
    return method, settings, method.integrate(runs, settings, out), inaccurate, problems
