"""Floors of the equal-accuracy comparisons: ``python -m bench`` exits non-zero when a ratio falls below one.

A ratio here is always "how many times faster ours is" (the peer's time over
ours), so larger is better and a floor is the smallest accepted value.  The
floors of the older benchmarks stay in their modules (``bench/simulate.py``,
``bench/stability.py``); every benchmark reports its checks in the same shape,
through :func:`check`, under ``"floor_checks"`` in its results, and
``bench/__main__.py`` fails on any that did not pass.

The floors are the issue's numbers; ``target`` is the aim beyond them.  An
entry marked ``placeholder=True`` would be a stand-in set from a measurement
(none is, now).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FLOORS", "Floor", "check"]


@dataclass(frozen=True)
class Floor:
    """The smallest accepted speedup of one comparison.

    Attributes
    ----------
    ratio : float
        Smallest accepted speedup (peer time / our time).
    what : str
        What is compared, and how the ratio is formed.
    placeholder : bool
        True if ``ratio`` is a stand-in set from a measurement (not the goal).
    measured : float or None
        The speedup measured when a placeholder was set.
    target : float or None
        The floor this comparison is meant to reach.
    """

    ratio: float
    what: str
    placeholder: bool = False
    measured: float | None = None
    target: float | None = None


FLOORS: dict[str, Floor] = {
    "work_precision.single_run_vs_numbalsoda": Floor(
        ratio=1.5,
        what="case 1 (20 s, 2001 outputs) at equal accuracy, max |error| <= 1e-6 in every state vs DOP853 at 1e-12: "
        "numbalsoda LSODA time / pendulum.simulate time, each its fastest run that reaches it (best of repeats)",
        target=3.0,
    ),
    "batch.default_vs_numba_prange_2_threads": Floor(
        ratio=5.0,
        what="10,000 runs x 10 s, final states, 2 threads each: numba prange RK4 at dt = 1e-3 time / "
        "pendulum.simulate_batch(x0, t_final) time with no method or tolerance given (the default a user gets), "
        "which must meet median error <= 1e-6 and 99th percentile <= 1e-4 vs DOP853 (else 0x; best of repeats)",
        target=10.0,
    ),
    "batch.adaptive_vs_numba_prange_2_threads": Floor(
        ratio=5.0,
        what="10,000 runs x 10 s, final states, 2 threads each: numba prange RK4 at dt = 1e-3 time / "
        "pendulum.simulate_batch adaptive time, at the loosest tolerance with median error <= 1e-6 and "
        "99th percentile <= 1e-4 vs DOP853 (best of repeats)",
        target=10.0,
    ),
}


def check(name: str, ratio: float | None, floor: Floor | float | None = None, *, skipped: str | None = None) -> dict:
    """One floor check, in the shape every benchmark reports under ``"floor_checks"``.

    Parameters
    ----------
    name : str
        The check's name, ``"<benchmark>.<comparison>"``; looked up in :data:`FLOORS` unless ``floor`` is given.
    ratio : float or None
        The measured speedup, or None if it could not be measured.
    floor : Floor or float, optional
        The floor, for checks kept outside :data:`FLOORS` (the older benchmarks' module constants).
    skipped : str, optional
        Why the ratio could not be measured (a peer that is not installed); the check then neither passes nor fails.

    Returns
    -------
    dict
        ``name, ratio, floor, passed`` (None if skipped), ``placeholder``, ``target`` and ``skipped``.

    Examples
    --------
    >>> check("x.y", 3.0, 2.0)["passed"], check("x.y", 1.0, 2.0)["passed"]
    (True, False)
    """
    entry = FLOORS[name] if floor is None else floor
    if not isinstance(entry, Floor):
        entry = Floor(ratio=float(entry), what=name)
    passed = None if ratio is None else bool(ratio >= entry.ratio)
    return {
        "name": name,
        "ratio": ratio,
        "floor": entry.ratio,
        "passed": passed,
        "placeholder": entry.placeholder,
        "target": entry.target,
        "skipped": skipped if ratio is None else None,
    }
