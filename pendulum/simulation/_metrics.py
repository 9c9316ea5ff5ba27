"""Metrics of a simulated run: swing-up time, oscillations, overshoot, settling, peaks, final error.

The metrics are computed on samples of a run, vectorised over a batch of runs.  For the adaptive
methods (:meth:`pendulum.simulation.Trajectory.metrics`) the samples are the integrator's accepted
steps and 8 points of its dense output inside each step, whatever the output grid, and peaks and
crossing times are refined between samples (``basis="steps"``: a peak to the vertex of the parabola
through the largest sample and its neighbours, a crossing to the linear interpolant's root); for
CVODES and RK4 they are the output grid (``basis="grid"``), so their time resolution is the output
spacing.  Below, "sample" is either.  The wrapped angle ``phi = wrap(theta)`` lies in [-pi, pi) and
is 0 upright.

Definitions (T is the final time, ``e_x = x - x_ref``):

``swing_up_time``
    The first output time after which ``|phi| < pi/2`` at every later output
    time (the pendulum stays in the upper half-plane); 0 if it always was,
    NaN if ``|phi(T)| >= pi/2``, and NaN if only the last output time is
    in the upper half-plane (the grid cannot tell when the swing-up
    happened, nor that it holds: two output times from hanging would
    otherwise claim ``T``).
``oscillations``
    After swing-up, the number of times ``phi`` changes sign (passes
    upright) and then swings at least ``threshold`` (default 1 degree) to the
    other side before changing sign again.  Smaller ripples are not counted.
``swing_reversals``
    Before swing-up, the number of times the angular velocity changes sign
    (the pumping swings of the swing-up).
``overshoot``
    How far past ``x_ref`` the cart goes after swing-up, in the direction in
    which it approaches: with ``s = sign(x_ref - x(t_swing))``,
    ``max(0, max over t >= t_swing of s * e_x)``, m.
``peak_deviation``
    ``max |e_x|`` after swing-up, m (includes motion away from ``x_ref``).
``settling_time_x``, ``settling_time_theta``
    2 % settling: the first output time after which ``|e_x|`` (resp.
    ``|phi|``) stays within 2 % of its largest value over the run until T;
    NaN if the last sample is outside the band.  Relative to the simulated
    horizon: a longer run can only move it later.
``peak_u``, ``peak_x``, ``peak_xdot``, ``peak_thetadot``
    Largest ``|u|`` (N), ``|x|`` (m), ``|xdot|`` (m/s), ``|thetadot|`` (rad/s).
``final_x_error``, ``final_theta_error``
    ``e_x(T)`` (m) and ``phi(T)`` (rad).
``final_error``
    ``max(|e_x|, |phi|, |xdot|, |thetadot|)`` at T: the distance (mixed
    units, max norm) from the upright equilibrium at ``x_ref``.
``turns``
    Net number of full turns of the pendulum, ``round((theta(T) - phi(T)) / (2 pi))``.

Another plant's run (``roles``: :attr:`pendulum.model.Plant.roles`) is measured the same way, with ``x`` its
track coordinate (the cart, the Furuta arm) and ``theta`` each pendulum angle from its upright value.  With
several pendulum angles (the double pendulum), each is measured as the one angle of a cart-pole and the
metrics are combined: ``swing_up_time`` is the latest (every link is then in the upper half-plane for good),
the cart metrics after swing-up (``overshoot``, ``peak_deviation``) are taken from that time, and every angle
metric is the largest over the angles (``final_theta_error`` and ``turns``: the largest in magnitude).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from pendulum.errors import InputError
from pendulum.model import STATE_NAMES, Roles
from pendulum.simulation._status import CARTPOLE_ROLES

__all__ = ["METRIC_NAMES", "Metrics", "compute_metrics", "energy_used", "metric_arrays", "metrics_at"]

_DEG = math.pi / 180


@dataclass(frozen=True)
class Metrics:
    """Metrics of one run; each field is defined in :mod:`pendulum.simulation._metrics`.

    Times in s, lengths in m, angles in rad, force in N.  NaN marks a metric
    that does not exist for the run (e.g. no swing-up).

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import simulate
    >>> m = simulate([0.01, np.pi, 0, 0], 20.0).metrics()
    >>> m.turns in (-1, 1), bool(m.peak_u > 100)
    (True, True)
    """

    swing_up_time: float
    oscillations: int
    swing_reversals: int
    overshoot: float
    peak_deviation: float
    settling_time_x: float
    settling_time_theta: float
    peak_u: float
    peak_x: float
    peak_xdot: float
    peak_thetadot: float
    final_x_error: float
    final_theta_error: float
    final_error: float
    turns: int
    #: What the metrics were computed on: ``"steps"`` (the integrator's accepted steps and dense output, 8
    #: samples per step; peaks and crossings refined between samples) or ``"grid"`` (the output grid).
    basis: str = "grid"

    def as_dict(self) -> dict[str, float | int]:
        """The metrics as a plain dict (JSON-ready; NaN stays NaN), without :attr:`basis`."""
        return {name: getattr(self, name) for name in METRIC_NAMES}


#: Field names of the metrics of :class:`Metrics`, in order (all but ``basis``).
METRIC_NAMES: tuple[str, ...] = tuple(f.name for f in fields(Metrics) if f.name != "basis")
_INTEGER = ("oscillations", "swing_reversals", "turns")


def _first_time_after_last(t: np.ndarray, outside: np.ndarray) -> np.ndarray:
    """Per row: the output time after the last True of ``outside``; 0 if none, NaN if the last is True."""
    n = outside.shape[1]
    any_outside = outside.any(axis=1)
    last = n - 1 - np.argmax(outside[:, ::-1], axis=1)
    index = np.where(any_outside, last + 1, 0)
    return np.where(index < n, t[np.minimum(index, n - 1)], np.nan)


def _refined_crossing(t: np.ndarray, g: np.ndarray, time: np.ndarray) -> np.ndarray:
    """Crossing times (B,) of ``g`` (B, N) from > 0 to <= 0, refined from the sample ``time`` after the last
    positive sample to the linear interpolant's root between it and the sample before (times that are 0 or
    NaN are kept)."""
    index = np.searchsorted(t, np.nan_to_num(time, nan=-1.0))
    rows = np.flatnonzero((index > 0) & (index < t.size) & np.isfinite(time))
    if rows.size:
        k = index[rows]
        g0, g1 = g[rows, k - 1], g[rows, k]
        with np.errstate(invalid="ignore", divide="ignore"):
            share = np.clip(g0 / (g0 - g1), 0.0, 1.0)
        time = time.copy()
        time[rows] = np.where(np.isfinite(share), t[k - 1] + share * (t[k] - t[k - 1]), time[rows])
    return time


def _refined_peak(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``max(v)`` per row of ``v`` (B, N), refined to the vertex of the parabola through the largest sample
    and its two neighbours where the largest is interior and strictly above both (not on a flat top, as a
    saturated force is)."""
    j = np.argmax(v, axis=1)
    rows = np.arange(v.shape[0])
    peak = v[rows, j]
    inner = (j > 0) & (j < t.size - 1)
    if not inner.any():
        return peak
    r, jj = rows[inner], j[inner]
    t0, t1, t2 = t[jj - 1], t[jj], t[jj + 1]
    v0, v1, v2 = v[r, jj - 1], v[r, jj], v[r, jj + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        d0, d2 = (v1 - v0) / (t1 - t0), (v2 - v1) / (t2 - t1)
        curvature = (d2 - d0) / (t2 - t0)  # half the second derivative of the parabola
        vertex_t = 0.5 * (t0 + t1) - d0 / (2 * curvature)
        vertex_v = v0 + d0 * (vertex_t - t0) + curvature * (vertex_t - t0) * (vertex_t - t1)
    good = (v1 > v0) & (v1 > v2) & (curvature < 0) & np.isfinite(vertex_v) & (vertex_t > t0) & (vertex_t < t2)
    peak[inner] = np.where(good, np.maximum(v1, vertex_v), v1)
    return peak


def metric_arrays(
    t, states, u, x_ref, *, threshold: float = _DEG, refine: bool = False, roles: Roles | None = None
) -> dict[str, np.ndarray]:
    """The metrics of a batch of runs on a common output grid, as arrays.

    Parameters
    ----------
    t : array_like, shape (N,)
        Output times, s, increasing.
    states : array_like, shape (B, N, 4)
        ``[x, theta, xdot, thetadot]`` of each run (theta not wrapped).
    u : array_like, shape (B, N)
        Control force, N.
    x_ref : float or array_like, shape (B,)
        Commanded cart position of each run, m.
    threshold : float
        Smallest swing, rad, counted by ``oscillations`` (default 1 degree).
    refine : bool
        The samples are dense (an integrator's steps and dense output): refine the peaks to the vertex
        of the parabola through the largest sample and its neighbours, and the swing-up and settling
        times to the linear interpolant's crossing between the samples around them.
    roles : Roles, optional
        The plant's roles, for another plant's states (B, N, n) (see the module's docstring).

    Returns
    -------
    dict of str to numpy.ndarray
        One (B,) array per name in :data:`METRIC_NAMES`; integer metrics as
        int arrays (-1 where undefined).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 3)
    >>> states = np.zeros((1, 3, 4)); states[0, :, 1] = [3.0, 1.0, 0.0]
    >>> metric_arrays(t, states, np.zeros((1, 3)), 0.0)["swing_up_time"]
    array([0.5])
    """
    t = np.asarray(t, dtype=float)
    states = np.asarray(states, dtype=float)
    u = np.asarray(u, dtype=float)
    if roles is not None and roles != CARTPOLE_ROLES:
        return _plant_metric_arrays(t, states, u, x_ref, threshold, refine, roles)
    batch, n, _ = states.shape
    x_ref = np.broadcast_to(np.asarray(x_ref, dtype=float), (batch,))
    x, theta, xdot, thetadot = (states[:, :, k] for k in range(len(STATE_NAMES)))
    phi = np.mod(theta + np.pi, 2 * np.pi) - np.pi
    ex = x - x_ref[:, None]

    outside = np.abs(phi) >= np.pi / 2
    swing = _first_time_after_last(t, outside)
    swing[outside[:, -2] & ~outside[:, -1]] = np.nan  # up at the last sample only: not judged on this grid
    swung = np.isfinite(swing)
    i_swing = np.where(swung, np.searchsorted(t, np.nan_to_num(swing, nan=t[-1])), n - 1)
    after = np.arange(n)[None, :] >= i_swing[:, None]

    oscillations = _oscillations(phi, after, threshold)
    reversals = np.count_nonzero(~after[:, 1:] & (np.sign(thetadot[:, 1:]) * np.sign(thetadot[:, :-1]) < 0), axis=1)
    overshoot, deviation = _overshoot_and_deviation(ex, after, i_swing)

    band_x = 0.02 * np.max(np.abs(ex), axis=1)
    band_theta = 0.02 * np.max(np.abs(phi), axis=1)
    settle_x = _first_time_after_last(t, np.abs(ex) > band_x[:, None])
    settle_theta = _first_time_after_last(t, np.abs(phi) > band_theta[:, None])
    peak = (lambda v: _refined_peak(t, v)) if refine else (lambda v: np.max(v, axis=1))
    if refine:
        swing = _refined_crossing(t, np.abs(phi) - np.pi / 2, swing)
        settle_x = _refined_crossing(t, np.abs(ex) - band_x[:, None], settle_x)
        settle_theta = _refined_crossing(t, np.abs(phi) - band_theta[:, None], settle_theta)

    final = np.stack([ex[:, -1], phi[:, -1], xdot[:, -1], thetadot[:, -1]], axis=1)
    result = {
        "swing_up_time": swing,
        "oscillations": np.where(swung, oscillations, -1),
        "swing_reversals": reversals.astype(int),
        "overshoot": np.where(swung, overshoot, np.nan),
        "peak_deviation": np.where(swung, deviation, np.nan),
        "settling_time_x": settle_x,
        "settling_time_theta": settle_theta,
        "peak_u": peak(np.abs(u)),
        "peak_x": peak(np.abs(x)),
        "peak_xdot": peak(np.abs(xdot)),
        "peak_thetadot": peak(np.abs(thetadot)),
        "final_x_error": ex[:, -1],
        "final_theta_error": phi[:, -1],
        "final_error": np.max(np.abs(final), axis=1),
        "turns": np.rint((theta[:, -1] - phi[:, -1]) / (2 * np.pi)).astype(int),
    }
    assert tuple(result) == METRIC_NAMES
    return result


def _plant_metric_arrays(t, states, u, x_ref, threshold, refine, roles: Roles) -> dict[str, np.ndarray]:
    """The metrics of another plant's runs: each pendulum angle measured as a cart-pole's, then combined."""
    per_angle = []
    for angle, rate, upright in zip(roles.angles, roles.rates, roles.upright, strict=True):
        channels = states[..., [roles.track, angle, roles.track_rate, rate]]
        channels[..., 1] -= upright
        per_angle.append(metric_arrays(t, channels, u, x_ref, threshold=threshold, refine=refine))
    if not per_angle:  # no pendulum: the track alone
        channels = np.zeros((*states.shape[:-1], 4))
        channels[..., 0], channels[..., 2] = states[..., roles.track], states[..., roles.track_rate]
        return metric_arrays(t, channels, u, x_ref, threshold=threshold, refine=refine)
    stacked = {name: np.stack([arrays[name] for arrays in per_angle]) for name in METRIC_NAMES}  # (angles, B)
    swing = np.where(np.isnan(stacked["swing_up_time"]), np.inf, stacked["swing_up_time"])
    latest = np.argmax(swing, axis=0)  # the angle that swings up last
    result = {name: np.take_along_axis(values, latest[None], axis=0)[0] for name, values in stacked.items()}
    for name in ("oscillations", "swing_reversals", "settling_time_theta", "peak_thetadot", "final_error"):
        values = stacked[name]
        result[name] = np.where(np.isnan(values).any(axis=0), np.nan, values.max(axis=0)) if values.dtype.kind == "f" \
            else values.max(axis=0)  # fmt: skip
    for name in ("final_theta_error", "turns"):
        values = stacked[name]
        result[name] = np.take_along_axis(values, np.argmax(np.abs(values), axis=0)[None], axis=0)[0]
    return result


# The (B, N) temporaries of the two metrics below live in their own frames, so that they are freed before the
# next is made: a run at the size limit (12.5e6 output times) otherwise held seven of them at once (3.5 times
# its states, measured in tests/test_memory_limits.py).


def _oscillations(phi: np.ndarray, after: np.ndarray, threshold: float) -> np.ndarray:
    """Sign changes of phi after swing-up followed by a swing of at least ``threshold``, per row."""
    batch, n = phi.shape
    positive = phi >= 0
    change = after[:, 1:] & (positive[:, 1:] != positive[:, :-1])
    del positive
    lobe = np.zeros((batch, n), dtype=np.int64)
    np.cumsum(change, axis=1, out=lobe[:, 1:])
    del change
    lobe += np.arange(batch)[:, None] * n
    flat = lobe[after]
    del lobe
    peaks = np.zeros(batch * n)
    np.maximum.at(peaks, flat, np.abs(phi[after]))
    del flat
    peaks = peaks.reshape(batch, n)
    peaks[:, 0] = 0.0  # the lobe of the first sample is not a swing
    return np.count_nonzero(peaks >= threshold, axis=1)


def _overshoot_and_deviation(ex: np.ndarray, after: np.ndarray, i_swing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``overshoot`` and ``peak_deviation`` (definitions in the module docstring), per row."""
    rows = np.arange(ex.shape[0])
    direction = np.sign(-ex[rows, i_swing])
    with np.errstate(invalid="ignore"):  # 0 * inf of a run that diverged
        beyond = direction[:, None] * ex
    still = direction == 0  # at x_ref at swing-up: any side counts
    beyond[still] = np.abs(ex[still])
    beyond[~after] = -np.inf
    overshoot = np.maximum(0.0, np.nanmax(beyond, axis=1))  # nanmax: NaN after an early stop is not reached
    np.abs(ex, out=beyond)
    beyond[~after] = -np.inf
    return overshoot, np.max(beyond, axis=1)


def energy_used(t, states, u, *, roles: Roles | None = None) -> float | np.ndarray:
    """The mechanical work the force does in either direction, the integral of ``|u xdot|`` over the run, J.

    The trapezoidal rule on the output grid (so, like the other metrics, it
    resolves the run only as finely as its output times).

    Parameters
    ----------
    t : array_like, shape (N,)
        Output times, s, increasing.
    states : array_like, shape (N, 4) or (B, N, 4)
        ``[x, theta, xdot, thetadot]`` of one run or a batch.
    u : array_like, shape (N,) or (B, N)
        Control force, N.
    roles : Roles, optional
        The plant's roles, for another plant's states (N, n) or (B, N, n): the work is then the integral of
        ``|u|`` times the rate of its track coordinate (the cart's, or the Furuta arm's: N m x rad/s = W).

    Returns
    -------
    float or numpy.ndarray, shape (B,)

    Raises
    ------
    ValueError
        If the shapes do not match or fewer than two samples are given.

    Examples
    --------
    A constant 2 N pushing a cart that moves at 3 m/s for 1 s does 6 J:

    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> states = np.zeros((11, 4)); states[:, 2] = 3.0
    >>> energy_used(t, states, np.full(11, 2.0))
    6.0
    """
    t = np.asarray(t, dtype=float)
    states = np.asarray(states, dtype=float)
    u = np.asarray(u, dtype=float)
    n, rate = (4, 2) if roles is None else (roles.n, roles.track_rate)
    if t.ndim != 1 or t.size < 2 or states.shape[-2:] != (t.size, n) or u.shape != states.shape[:-1]:
        raise InputError(
            f"expected t (N,), states (N, {n}) or (B, N, {n}), u (N,) or (B, N) with N >= 2; "
            f"got {t.shape}, {states.shape}, {u.shape}"
        )
    power = np.abs(u * states[..., rate])
    work = np.sum(0.5 * (power[..., 1:] + power[..., :-1]) * np.diff(t), axis=-1)
    return float(work) if work.ndim == 0 else work


def compute_metrics(
    t, states, u, *, x_ref: float = 0.0, threshold: float = _DEG, basis: str = "grid", roles: Roles | None = None
) -> Metrics:
    """The :class:`Metrics` of one run (definitions in :mod:`pendulum.simulation._metrics`).

    Parameters
    ----------
    t : array_like, shape (N,)
        Output times, s.
    states : array_like, shape (N, 4)
        ``[x, theta, xdot, thetadot]`` (theta not wrapped).
    u : array_like, shape (N,)
        Control force, N.
    x_ref : float
        Commanded cart position, m.
    threshold : float
        Smallest swing counted by ``oscillations``, rad (default 1 degree).
    basis : {"grid", "steps"}
        What the samples are: an output grid, or an integrator's steps and dense output (then the peaks
        and crossing times are refined between samples, see :func:`metric_arrays`); kept as
        ``Metrics.basis``.
    roles : Roles, optional
        The plant's roles, for another plant's states (N, n) (see the module's docstring).

    Returns
    -------
    Metrics

    Raises
    ------
    ValueError
        If the shapes do not match or fewer than two samples are given.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 2.0, 5)
    >>> states = np.zeros((5, 4)); states[:, 0] = [1.0, 0.5, 0.1, 0.0, 0.0]
    >>> m = compute_metrics(t, states, np.zeros(5))
    >>> m.swing_up_time, m.settling_time_x, m.peak_x
    (0.0, 1.5, 1.0)
    """
    t = np.asarray(t, dtype=float)
    states = np.asarray(states, dtype=float)
    u = np.asarray(u, dtype=float)
    size = len(STATE_NAMES) if roles is None else roles.n
    if t.ndim != 1 or t.size < 2 or states.shape != (t.size, size) or u.shape != t.shape:
        raise InputError(
            f"expected t (N,), states (N, {size}), u (N,) with N >= 2; got {t.shape}, {states.shape}, {u.shape}"
        )
    if basis not in ("grid", "steps"):
        raise InputError(f"basis must be 'grid' or 'steps', got {basis!r}")
    arrays = metric_arrays(t, states[None], u[None], x_ref, threshold=threshold, refine=basis == "steps", roles=roles)
    return replace(metrics_at(arrays, 0), basis=basis)


def undefined_metrics(basis: str = "grid") -> Metrics:
    """The :class:`Metrics` of a run with fewer than two samples (it stopped at t = 0): NaN, and -1 for counts."""
    return Metrics(**{name: -1 if name in _INTEGER else math.nan for name in METRIC_NAMES}, basis=basis)


def metrics_at(arrays: dict[str, np.ndarray], i: int) -> Metrics:
    """Run ``i`` of the arrays of :func:`metric_arrays` as a :class:`Metrics` (integers as int).

    Parameters
    ----------
    arrays : dict of str to numpy.ndarray
        As returned by :func:`metric_arrays`.
    i : int
        Index of the run.

    Returns
    -------
    Metrics

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 3)
    >>> states = np.zeros((1, 3, 4)); states[0, :, 1] = [3.0, 1.0, 0.0]
    >>> metrics_at(metric_arrays(t, states, np.zeros((1, 3)), 0.0), 0).swing_up_time
    0.5
    """
    return Metrics(**{k: int(v[i]) if k in _INTEGER else float(v[i]) for k, v in arrays.items()})
