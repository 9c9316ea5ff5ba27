"""Fair timing of several contenders on a shared machine: equal repetitions, interleaved, first call apart.

:func:`interleaved` first calls every contender once (its *first call*:
JIT compilation, integrator construction, caches warming), timed and kept
apart; then runs ``repeats`` rounds, each calling every contender once, in a
round-robin whose starting point moves by one each round, so that load from
other processes hits all contenders alike.  It reports the best (min) and the
median of the ``repeats`` steady-state times of each contender.
"""

from __future__ import annotations

import gc
import statistics
import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass

__all__ = ["Timing", "interleaved"]


@dataclass(frozen=True)
class Timing:
    """Timings of one contender, s.

    Attributes
    ----------
    first : float
        The first call (includes one-time costs).
    best, median : float
        Min and median of the steady-state calls.
    times : tuple of float
        Every steady-state call, in round order.
    """

    first: float
    best: float
    median: float
    times: tuple[float, ...]

    def as_dict(self) -> dict:
        """The timings as a JSON-ready dict (seconds)."""
        return {"first_call_s": self.first, "best_s": self.best, "median_s": self.median, "repeats": len(self.times)}


def interleaved(
    contenders: dict[Hashable, Callable[[], object]],
    repeats: int,
    *,
    first_calls: dict[Hashable, Callable[[], object]] | None = None,
) -> tuple[dict, dict]:
    """Time every contender ``repeats`` times, round-robin, after one timed first call each.

    Parameters
    ----------
    contenders : dict of key -> callable
        Zero-argument callables; each returns its result.
    repeats : int
        Steady-state calls per contender (the same for all), >= 1.
    first_calls : dict of key -> callable, optional
        A smaller stand-in for a contender's first call (the one-time costs on
        a few runs, say), where repeating the whole workload once more would
        cost too long.

    Returns
    -------
    tuple of (dict of key -> Timing, dict of key -> result)
        The timings, and each contender's result (of its first call, or of its
        first steady-state call if it has a stand-in first call), or the
        exception its first call raised (then it is not timed further, and has no Timing).

    Examples
    --------
    >>> timings, results = interleaved({"a": lambda: 1, "b": lambda: 2}, repeats=3)
    >>> sorted(results.items()), len(timings["a"].times)
    ([('a', 1), ('b', 2)], 3)
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    first_calls = first_calls or {}
    first, results = {}, {}
    for key, contender in contenders.items():
        call = first_calls.get(key, contender)
        start = time.perf_counter()
        try:
            results[key] = call()
        except Exception as error:  # a contender that fails is reported, not timed
            results[key] = error
            continue
        first[key] = time.perf_counter() - start
    keys = [key for key in contenders if key in first]
    times: dict[Hashable, list[float]] = {key: [] for key in keys}
    for round_ in range(repeats):
        gc.collect()
        shift = round_ % max(1, len(keys))
        for key in keys[shift:] + keys[:shift]:
            call = contenders[key]
            start = time.perf_counter()
            result = call()
            times[key].append(time.perf_counter() - start)
            if round_ == 0 and key in first_calls:
                results[key] = result
    timings = {
        key: Timing(
            first=first[key], best=min(times[key]), median=statistics.median(times[key]), times=tuple(times[key])
        )
        for key in keys
    }
    return timings, results
