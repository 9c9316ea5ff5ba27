"""The paper's two cases on an independent reference solution, and their metrics, for tests only.

The reference integrates eqs. (1)-(2) and law (9) of tests/reference_model.py (written from the
paper, not from derive/; its plain-float form :func:`tests.reference_model.scalar_closed_loop`)
with SciPy's DOP853 at rtol = atol = 1e-12 and keeps the dense output.  The paper's data
(Section IV) are written here again, not read from pendulum.

Each metric is written again from the definitions in the docstring of
pendulum/simulation/_metrics.py, without calling pendulum, and in continuous time rather than on
the output grid: a crossing is located by bracketing the sign changes of a fine sample of the dense
output (a tenth of the output spacing) and refining each with brentq; a peak by the largest fine
sample, refined with a bounded scalar search.

:func:`grid_bounds` turns each reference metric into the interval in which a value computed on an
output grid of spacing ``dt`` must lie, and says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from tests import reference_model

# Section IV: M = m = 1 kg, l = 0.3 m, beta = 1e-4, g = 9.81, J = m l^2 / 3 (Section II, after eq. (3));
# k1..k4 = 2, 140, 6, 60 and c = 3; x(0) = 0.01 m, theta(0) = 180 deg, zero velocities; x_ref = 0 or 3 m.
PLANT = np.array([1.0, 1.0, 0.3, 9.81, 1e-4, 1.0 * 0.3**2 / 3])  # M, m, l, g, beta, J
GAINS = (2.0, 140.0, 6.0, 60.0, 3.0)  # k1, k2, k3, k4, c
X0 = (0.01, math.pi, 0.0, 0.0)
X_REF = {1: 0.0, 2: 3.0}
T_FINAL = 30.0
TOLERANCE = 1e-12
DEG = math.pi / 180

# How far the project's run may be from this reference, per state ([x, theta, xdot, thetadot]),
# from tests/test_simulate.py: CVODES at rtol = atol = 1e-10 agrees with DOP853 to 1e-6 in x and
# theta and to 5e-5 in the velocities (measured 1.5e-5 m/s and 2.6e-5 rad/s, in the ~30 ms kick).
STATE_ERROR = np.array([1e-6, 1e-6, 5e-5, 5e-5])


@dataclass(frozen=True)
class Reference:
    """One case integrated by DOP853: dense solution, the output grid, and a fine sample."""

    number: int
    x_ref: float
    t: np.ndarray  # the output grid, as the project's
    states: np.ndarray  # (N, 4) on the output grid
    solution: object = field(repr=False)  # scipy OdeSolution, state at any t in [0, T]
    t_fine: np.ndarray = field(repr=False)
    states_fine: np.ndarray = field(repr=False)

    @property
    def gains(self) -> np.ndarray:
        return np.array([*GAINS, self.x_ref])

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    def state(self, t):
        """State(s) at time(s) ``t`` from the dense output, shape (..., 4)."""
        return np.moveaxis(self.solution(t), 0, -1)

    def samples(self, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
        """The fine sample restricted to [a, b], with a and b themselves included."""
        inside = (self.t_fine > a) & (self.t_fine < b)
        t = np.concatenate([[a], self.t_fine[inside], [b]])
        return t, np.concatenate([self.state(a)[None], self.states_fine[inside], self.state(b)[None]])


def solve_reference(number: int, n_points: int = 30_001, refine: int = 10) -> Reference:
    """Case ``number`` over [0, T_FINAL]; output grid of ``n_points``, fine sample ``refine`` times denser."""
    x_ref = X_REF[number]
    gains = np.array([*GAINS, x_ref])
    t = np.linspace(0.0, T_FINAL, n_points)
    result = solve_ivp(
        reference_model.scalar_closed_loop(PLANT, gains),
        (0.0, T_FINAL),
        X0,
        method="DOP853",
        rtol=TOLERANCE,
        atol=TOLERANCE,
        t_eval=t,
        dense_output=True,
    )
    assert result.success, result.message
    t_fine = np.linspace(0.0, T_FINAL, refine * (n_points - 1) + 1)
    return Reference(
        number=number,
        x_ref=x_ref,
        t=t,
        states=result.y.T,
        solution=result.sol,
        t_fine=t_fine,
        states_fine=result.sol(t_fine).T,
    )


# Signals: functions of states (..., 4).
def wrapped_angle(s):
    """phi in (-pi, pi], 0 upright: the angle of the point (cos theta, sin theta)."""
    return np.arctan2(np.sin(s[..., 1]), np.cos(s[..., 1]))


def force(reference: Reference):
    return lambda s: reference_model.unified_force(s, reference.gains)


def crossings(reference: Reference, f, a: float, b: float) -> list[float]:
    """Every time in (a, b) at which ``f`` changes sign (exact zeros of the sample are skipped over)."""
    t, s = reference.samples(a, b)
    values = f(s)
    keep = np.nonzero(values != 0)[0]
    positive = values[keep] > 0
    found = []
    for k in np.nonzero(positive[1:] != positive[:-1])[0]:  # a sign change between samples keep[k], keep[k + 1]
        found.append(brentq(lambda time: float(f(reference.state(time))), t[keep[k]], t[keep[k + 1]], xtol=1e-13))
    return found


def peak(reference: Reference, f, a: float, b: float) -> tuple[float, float]:
    """``(t, f(t))`` at the largest value of ``f`` over [a, b]."""
    t, s = reference.samples(a, b)
    values = f(s)
    i = int(np.argmax(values))
    lo, hi = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
    refined = minimize_scalar(
        lambda time: -float(f(reference.state(time))), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12}
    )
    if -refined.fun > values[i]:
        return float(refined.x), float(-refined.fun)
    return float(t[i]), float(values[i])


def last_crossing(reference: Reference, f) -> float:
    """The time after which ``f < 0`` until T: 0 if always, NaN if ``f(T) >= 0``."""
    if f(reference.state(T_FINAL)) >= 0:
        return math.nan
    times = crossings(reference, f, 0.0, T_FINAL)
    return times[-1] if times else 0.0


@dataclass(frozen=True)
class Event:
    """A reference metric with what :func:`grid_bounds` needs to know about it."""

    value: float
    kind: str  # "crossing", "peak", "count" or "final"
    f: object = field(default=None, repr=False)  # the signal that crosses zero or peaks
    time: float = math.nan  # where the crossing or the peak is
    window: tuple[float, float] = (0.0, T_FINAL)  # where a peak is taken
    error: float = 0.0  # how far a value of the project's run may be off through integration error


def swings_through_upright(reference: Reference, t_swing: float) -> list[float]:
    """After swing-up, the largest |phi| between each pass through upright and the next (or T), rad.

    A pass is a sign change of phi; after swing-up cos theta > 0, so it is a sign change of sin theta.
    """
    passes = crossings(reference, lambda s: np.sin(s[..., 1]), t_swing, T_FINAL)
    abs_phi = lambda s: np.abs(wrapped_angle(s))  # noqa: E731
    return [peak(reference, abs_phi, a, b)[1] for a, b in zip(passes, [*passes[1:], T_FINAL], strict=True)]


def reference_metrics(reference: Reference, threshold: float = DEG) -> dict[str, Event]:
    """Every field of pendulum's Metrics, from its documented definition, on the dense reference."""
    r = reference
    x_ref = r.x_ref
    ex = lambda s: s[..., 0] - x_ref  # noqa: E731
    abs_ex = lambda s: np.abs(ex(s))  # noqa: E731
    abs_phi = lambda s: np.abs(wrapped_angle(s))  # noqa: E731
    u = force(r)
    # Errors STATE_ERROR in the state move u (law (9)) by at most sum |du/ds_i| STATE_ERROR_i, with
    # |du/dxdot| <= k3 + c thetadot^2 and |du/dthetadot| <= k4 + 2 c |thetadot xdot| at the run's largest speeds.
    k1, k2, k3, k4, c = GAINS
    xd_max = np.abs(r.states_fine[:, 2]).max()
    thd_max = np.abs(r.states_fine[:, 3]).max()
    u_error = float(np.dot([k1, k2, k3 + c * thd_max**2, k4 + 2 * c * thd_max * xd_max], STATE_ERROR))
    err_x, err_theta, err_xd, err_thd = STATE_ERROR
    T = T_FINAL
    out: dict[str, Event] = {}

    # swing_up_time: the pendulum stays in the upper half-plane (|phi| < pi/2, i.e. cos theta > 0) from then on.
    not_up = lambda s: -np.cos(s[..., 1])  # noqa: E731  (>= 0 where |phi| >= pi/2)
    t_swing = last_crossing(r, not_up)
    out["swing_up_time"] = Event(t_swing, "crossing", not_up, t_swing, error=err_theta)
    swung = math.isfinite(t_swing)

    # oscillations: after swing-up, passes through upright each followed by a swing of at least `threshold`.
    count = 0
    for size in swings_through_upright(r, t_swing) if swung else []:
        if size >= threshold:
            count += 1
    out["oscillations"] = Event(count if swung else -1, "count")

    # swing_reversals: sign changes of thetadot before swing-up.
    reversals = crossings(r, lambda s: s[..., 3], 0.0, t_swing if swung else T)
    out["swing_reversals"] = Event(len(reversals), "count")

    if swung:
        direction = np.sign(x_ref - r.state(t_swing)[0])
        beyond = (lambda s: direction * ex(s)) if direction != 0 else (lambda s: np.abs(ex(s)))
        t_over, over = peak(r, beyond, t_swing, T)
        out["overshoot"] = Event(max(0.0, over), "peak", beyond, t_over, (t_swing, T), err_x)
        t_dev, dev = peak(r, abs_ex, t_swing, T)
        out["peak_deviation"] = Event(dev, "peak", abs_ex, t_dev, (t_swing, T), err_x)
    else:
        out["overshoot"] = out["peak_deviation"] = Event(math.nan, "final")

    # 2 % settling: |e_x| (|phi|) stays within 2 % of its largest value over the run.
    for name, g, error in (("x", abs_ex, err_x), ("theta", abs_phi, err_theta)):
        band = 0.02 * peak(r, g, 0.0, T)[1]
        outside = lambda s, g=g, band=band: g(s) - band  # noqa: E731
        settle = last_crossing(r, outside)
        out[f"settling_time_{name}"] = Event(settle, "crossing", outside, settle, error=error)

    for name, g, error in (
        ("peak_u", lambda s: np.abs(u(s)), u_error),
        ("peak_x", lambda s: np.abs(s[..., 0]), err_x),
        ("peak_xdot", lambda s: np.abs(s[..., 2]), err_xd),
        ("peak_thetadot", lambda s: np.abs(s[..., 3]), err_thd),
    ):
        t_peak, value = peak(r, g, 0.0, T)
        out[name] = Event(value, "peak", g, t_peak, (0.0, T), error)

    x, theta, xdot, thetadot = (float(v) for v in r.state(T))
    phi = float(wrapped_angle(r.state(T)))
    out["final_x_error"] = Event(x - x_ref, "final", error=err_x)
    out["final_theta_error"] = Event(phi, "final", error=err_theta)
    out["final_error"] = Event(
        max(abs(x - x_ref), abs(phi), abs(xdot), abs(thetadot)), "final", error=float(STATE_ERROR.max())
    )
    out["turns"] = Event(round((theta - phi) / (2 * math.pi)), "count")
    return out


def rate(reference: Reference, f, t: float, h: float = 1e-6) -> float:
    """df/dt at t, central difference on the dense output."""
    return float(f(reference.state(t + h)) - f(reference.state(t - h))) / (2 * h)


def grid_bounds(reference: Reference, event: Event, dt: float) -> tuple[float, float]:
    """The interval in which the same metric, computed on an output grid of spacing ``dt``, must lie.

    ``crossing``: the grid metric is the first output time after the last sample at or outside
    the band, i.e. the first output time after the crossing: in (t, t + dt].  An error ``e`` of the
    run in the crossing signal moves the crossing by ``e / |df/dt|``.

    ``peak``: the grid maximum is at most the true maximum, and at least the smallest value of the
    signal within one output spacing of the peak (the grid has a sample within dt/2 of any time
    inside the window; the grid's window of the metrics taken after swing-up starts up to one
    spacing after the true swing-up time).  Widened by the run's error in the signal.

    ``final``: the value at T, which is an output time; only the run's error.  ``count``: exact.
    """
    if event.kind == "count" or not math.isfinite(event.value):
        return event.value, event.value
    if event.kind == "final":
        return event.value - event.error, event.value + event.error
    if event.kind == "crossing":
        if event.value == 0.0:
            return 0.0, 0.0
        shift = event.error / abs(rate(reference, event.f, event.time))
        return event.time - shift, event.time + dt + shift
    a, b = event.window
    _, s = reference.samples(max(a, event.time - dt), min(b, event.time + dt))
    return float(event.f(s).min()) - event.error, event.value + event.error
