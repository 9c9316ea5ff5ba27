"""Gain search: the paper's "algorithmic procedure" (Section IV), done exactly.

Sample the gain box uniformly, keep the admissible gains (upright equilibrium
stable, hanging one unstable, decided by Routh-Hurwitz), and optionally rank
them: by the decay rate of the upright linearisation, or by simulated swing-up
performance through :func:`pendulum.simulate_batch`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from pendulum._validate import limit, real_number
from pendulum.errors import InputError
from pendulum.model import Controller, Params, Unified, check_controller, check_params, gain_rows
from pendulum.stability._admissible import is_admissible
from pendulum.stability._linearization import eigenvalues

__all__ = ["DEFAULT_RANGES", "MAX_SAMPLES", "RANK_BY", "GainSearch", "search_gains"]

#: Most gain sets one search may draw (each costs about 100 bytes while it is judged).
MAX_SAMPLES = 10_000_000

#: The box searched by default: around the paper's gains (2, 140, 6, 60); c and x_ref fixed at theirs.
DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    "k1": (0.0, 20.0),
    "k2": (0.0, 300.0),
    "k3": (0.0, 20.0),
    "k4": (0.0, 150.0),
}

#: Ranking criteria of :func:`search_gains`, each sorted ascending (best first).
#: "decay_rate" ranks by -max Re(eigenvalue) of the upright linearisation (larger is better);
#: the others simulate the swing-up from ``x0`` and use :mod:`pendulum.metrics`
#: ("peak_force" is peak |u|, "settling_time" the later of the x and theta settling times).
RANK_BY = ("decay_rate", "swing_up_time", "peak_force", "settling_time")


@dataclass(frozen=True)
class GainSearch:
    """Admissible gains found by :func:`search_gains`, best first when ranked.

    Attributes
    ----------
    gains : numpy.ndarray, shape (K, k)
        Admissible gain sets, ordered as ``controller.gain_names``.
    decay_rate : numpy.ndarray, shape (K,)
        ``-max Re`` of the upright eigenvalues, 1/s (positive: admissible).
    score : numpy.ndarray, shape (K,) or None
        The ranking criterion (lower is better; ``inf`` for a simulated run
        that did not converge); None when unranked.
    rank_by : str or None
        The criterion, one of :data:`RANK_BY`.
    n_sampled : int
        How many gain sets were drawn.
    ranges : dict
        The box: gain name -> (low, high); names absent were fixed.
    controller : Controller
        The law searched (its gains are the fixed values).
    u_max, x_max : float or None
        The force limit (N) and track half-length (m) of the simulated ranking (None: none).

    Examples
    --------
    >>> found = search_gains({"k2": (0, 300)}, n=200, seed=1)
    >>> found.gains.shape[1], bool(found.decay_rate.min() > 0)
    (6, True)
    """

    gains: np.ndarray
    decay_rate: np.ndarray
    score: np.ndarray | None
    rank_by: str | None
    n_sampled: int
    ranges: dict
    controller: Controller = Unified()
    u_max: float | None = None
    x_max: float | None = None

    def __len__(self) -> int:
        return self.gains.shape[0]

    @property
    def fraction(self) -> float:
        """Admissible fraction of the sampled box."""
        return len(self) / self.n_sampled

    @property
    def swings_up(self) -> np.ndarray:
        """Mask (K,) of the gain sets whose simulated swing-up converged (within the limits); None if unranked
        or ranked by decay rate."""
        return None if self.score is None or self.rank_by == "decay_rate" else np.isfinite(self.score)

    def controllers(self) -> list[Controller]:
        """The admissible gain sets as controllers (``controller.with_gains``), in order."""
        return [self.controller.with_gains(row) for row in self.gains]


def _box(ranges: Mapping | None, names: tuple[str, ...]) -> dict[str, tuple[float, float]]:
    ranges = DEFAULT_RANGES if ranges is None else ranges
    if not isinstance(ranges, Mapping) or not ranges:
        raise InputError("ranges must be a non-empty mapping of gain name -> (low, high)")
    box = {}
    for name, bounds in ranges.items():
        if name not in names:
            raise InputError(f"ranges: unknown gain {name!r}; expected one of {', '.join(names)}")
        if isinstance(bounds, (str, bytes)) or not isinstance(bounds, Sequence) or len(bounds) != 2:
            raise InputError(f"ranges: {name} must be a pair (low, high) of numbers, got {bounds!r}")
        low, high = (real_number("ranges", name, b) for b in bounds)
        if not low <= high:
            raise InputError(f"ranges: {name} needs low <= high, got ({low}, {high})")
        with np.errstate(over="ignore"):
            if not math.isfinite(high - low):
                raise InputError(f"ranges: {name} spans ({low:g}, {high:g}), too wide to sample in float64")
        box[name] = (low, high)
    return box


def search_gains(
    ranges: Mapping | None = None,
    *,
    params: Params = Params(),
    controller: Controller = Unified(),
    n: int = 10_000,
    rank_by: str | None = None,
    seed: int | None = None,
    x0=(0.01, math.pi, 0.0, 0.0),
    t_final: float = 20.0,
    method: str | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    dt: float | None = None,
    u_max: float | None = None,
    x_max: float | None = None,
) -> GainSearch:
    """Sample a box of gains, keep the admissible ones, optionally rank them.

    Parameters
    ----------
    ranges : mapping of str to (float, float), optional
        Box to sample uniformly, gain name -> (low, high); gains not named are
        fixed at their value in ``controller``.  Default :data:`DEFAULT_RANGES`.
    params : Params
        The plant.
    controller : Controller
        The law, and the values of the gains that are not sampled (default:
        law (9) with the paper's gains).  Its closed-loop analysis must be
        emitted (admissibility is decided by Routh-Hurwitz).
    n : int
        Number of gain sets drawn (1 <= n <= :data:`MAX_SAMPLES`).
    rank_by : str, optional
        One of :data:`RANK_BY`; None keeps the sampling order.  The simulated
        criteria integrate every admissible set from ``x0`` for ``t_final``
        seconds with :func:`pendulum.simulate_batch`, and score it by its metrics
        (from the integrator's steps for the adaptive methods, see
        :meth:`pendulum.simulation.BatchResult.metrics`).
    seed : int, optional
        Seed of :func:`numpy.random.default_rng` (a non-negative integer), for
        a reproducible search.
    x0 : array_like, shape (4,)
        Initial state of the simulated swing-up (the paper's case 1 by default).
    t_final : float
        Simulated horizon, s.
    method, rtol, atol, dt : optional
        The integration of :func:`pendulum.simulate_batch` (default: its default method and
        tolerances, as everywhere).
    u_max : float, optional
        Force limit of the simulated swing-up, N (> 0): the force is clipped
        to ``[-u_max, u_max]`` (see :func:`pendulum.simulate_batch`).
    x_max : float, optional
        Track half-length of the simulated swing-up, m (> 0): a run whose cart
        leaves ``|x| <= x_max`` fails (score ``inf``).  ``u_max`` and ``x_max``
        need a simulated ``rank_by``: the local conditions do not see them.

    Returns
    -------
    GainSearch

    Raises
    ------
    TypeError
        If ``params`` or ``controller`` has the wrong type.
    ValueError
        For a bad box, ``n`` out of range, a bad seed or ``t_final``, an
        unknown ``rank_by``, a bad ``u_max`` or ``x_max``, or a limit given
        without a simulated ``rank_by``.

    Examples
    --------
    >>> found = search_gains(n=2000, seed=1, rank_by="decay_rate")
    >>> 0.2 < found.fraction < 0.8, bool(np.all(np.diff(found.score) >= 0))
    (True, True)

    Gains that swing up with at most 50 N, ranked by swing-up time (``inf``: fails under the limit):

    >>> limited = search_gains(n=40, seed=2, rank_by="swing_up_time", u_max=50.0, t_final=10.0)
    >>> bool(np.isfinite(limited.score).any()), limited.u_max
    (True, 50.0)
    """
    params, controller = check_params(params), check_controller(controller)
    names = tuple(controller.gain_names)
    box = _box(ranges, names)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_SAMPLES:
        raise InputError(f"n must be an integer from 1 to {MAX_SAMPLES:,}, got {n!r}")
    if rank_by is not None and rank_by not in RANK_BY:
        raise InputError(f"rank_by must be one of {', '.join(RANK_BY)} or None, got {rank_by!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise InputError(f"seed must be a non-negative integer or None, got {seed!r}")
    t_final = real_number("search_gains", "t_final", t_final)
    if t_final <= 0:
        raise InputError(f"t_final must be positive, got {t_final!r}")
    limits = {  # x_max = inf is kept (no track), so it still needs a simulated rank_by
        "u_max": limit("search_gains", "u_max", u_max, unit="N", allow_inf=False),
        "x_max": limit("search_gains", "x_max", x_max, unit="m", allow_inf=True),
    }
    given = [name for name, value in limits.items() if value is not None]
    if given and rank_by in (None, "decay_rate"):
        raise InputError(
            f"{' and '.join(given)} only act on a simulated swing-up: give rank_by as one of "
            f"{', '.join(RANK_BY[1:])} (rank_by={rank_by!r} uses the local linearisation, which no limit changes)"
        )
    rng = np.random.default_rng(seed)
    gains = np.repeat(gain_rows(controller)[0], n, axis=0)
    for name, (low, high) in box.items():
        gains[:, names.index(name)] = rng.uniform(low, high, n)
    gains = gains[is_admissible(gains, params=params, controller=controller)]
    if len(gains):
        decay = -eigenvalues("up", params=params, controller=controller, gains=gains).real.max(axis=1)
    else:
        decay = np.zeros(0)
    score = None
    if rank_by == "decay_rate":
        score = -decay
    elif rank_by is not None and len(gains):
        options = {"method": method, "rtol": rtol, "atol": atol, "dt": dt}
        score = _simulated(rank_by, params, controller, gains, x0, t_final, options, limits)
    if score is not None:
        order = np.argsort(score, kind="stable")
        gains, decay, score = gains[order], decay[order], score[order]
    return GainSearch(
        gains=gains, decay_rate=decay, score=score, rank_by=rank_by, n_sampled=int(n), ranges=box,
        controller=controller, **limits,
    )  # fmt: skip


def _simulated(
    rank_by: str, params: Params, controller: Controller, gains: np.ndarray, x0, t_final: float, options: dict,
    limits: dict,
) -> np.ndarray:  # fmt: skip
    """Per-run score from a batch simulation; inf where the run did not converge (or left the track)."""
    from pendulum.simulation import METHODS, default_method, simulate_batch

    method = default_method() if options["method"] is None else METHODS.get(options["method"])
    # the output grid only where the metrics come from it (CVODES, RK4): 10 ms
    n_points = None if method is not None and method.grid_free_metrics else max(2, round(t_final / 0.01) + 1)
    given = {name: value for name, value in {**limits, **options}.items() if value is not None}
    result = simulate_batch(x0, t_final, params=params, controller=controller, gains=gains, n_points=n_points, **given)
    metrics = result.metrics()
    if rank_by == "swing_up_time":
        score = metrics["swing_up_time"]
    elif rank_by == "peak_force":
        score = metrics["peak_u"]
    else:
        score = np.fmax(metrics["settling_time_x"], metrics["settling_time_theta"])
    score = np.where(result.converged & np.isfinite(score), score, np.inf)
    return score.astype(float)
