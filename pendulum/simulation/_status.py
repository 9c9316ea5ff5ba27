"""What happened to a run: one status vocabulary for single runs and batches, and its messages.

Every method reports, per run, how its integration ended (a *stop code*: the driver's
``"ok"``, ``"non-finite"``, ``"runaway"``, ``"max_steps"``, ``"step_too_small"``,
``"off-track"``, or ``"solver_error"`` for a CVODES failure); :func:`statuses` turns the codes
and the final states into the statuses of :data:`STATUSES`, and :func:`status_message` says in
one sentence what each means for the run, with the remedy that fits (as
``scipy.integrate.solve_ivp`` returns its ``status`` and ``message``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pendulum._validate import real_number
from pendulum.errors import InputError
from pendulum.model import STATE_NAMES, Roles

__all__ = ["STATUSES", "Tolerance", "status_message", "status_of", "statuses", "wrap_angle"]

#: Every status a run can have, single or in a batch.
#:
#: - ``"converged"``: integrated to ``t_final`` and within the :class:`Tolerance` of upright at ``x_ref``;
#: - ``"unsettled"``: integrated to ``t_final``, not within it (still moving);
#: - ``"diverged"``: ``|x - x_ref|`` or ``|xdot|`` beyond ``Tolerance.runaway`` (the run stops there);
#: - ``"non-finite"``: the state or its derivative became NaN or inf (the run stops there);
#: - ``"off-track"``: the cart left the track ``|x| <= x_max`` (the run stops at the event);
#: - ``"failed"``: the integrator gave up before ``t_final`` (``max_steps``, a step below the
#:   resolution of t, a CVODES error): the message says why and what to change;
#: - ``"inaccurate"``: would be converged or unsettled, but was made at settings that cannot give a
#:   meaningful result (see :class:`~pendulum.simulation.AccuracyWarning`).
STATUSES = ("converged", "unsettled", "diverged", "non-finite", "off-track", "failed", "inaccurate")

# The status of a run that stopped early, by its stop code (a run that reached t_final is classified by
# its final state instead).
_STOPPED = {
    "non-finite": "non-finite",
    "runaway": "diverged",
    "max_steps": "failed",
    "step_too_small": "failed",
    "solver_error": "failed",
    "off-track": "off-track",
}

_NAMES = np.array(STATUSES)
_INDEX = {name: i for i, name in enumerate(STATUSES)}
_IX, _ITHETA, _IXDOT, _ITHETADOT = (STATE_NAMES.index(name) for name in ("x", "theta", "xdot", "thetadot"))
_TAU = 2 * math.pi
# The cart-pole's roles: its state is read as it is.
CARTPOLE_ROLES = Roles(n=4, track=_IX, track_rate=_IXDOT, angles=(_ITHETA,), rates=(_ITHETADOT,), upright=(0.0,))


def reduced(final, roles: Roles | None):
    """A plant's state (n,) or states (B, n) read as the cart-pole's ``[x, theta, xdot, thetadot]`` (the
    statuses' and messages' terms): the track coordinate, the pendulum angle farthest from upright (wrapped,
    from its upright value), the track rate and the largest pendulum rate.  The cart-pole's state is itself.

    Examples
    --------
    >>> import pendulum
    >>> roles = pendulum.plant("double_cartpole").roles
    >>> reduced((0.1, 0.2, -0.3, 0.0, 1.0, -2.0), roles)
    (0.1, -0.3, 0.0, -2.0)
    """
    if roles is None or roles == CARTPOLE_ROLES:
        return final
    if isinstance(final, tuple):  # one run, in floats
        deviations = [_wrapped(final[i] - up) for i, up in zip(roles.angles, roles.upright, strict=True)]
        theta = max(deviations, key=abs) if deviations else 0.0
        rates = [final[i] for i in roles.rates]
        thetadot = max(rates, key=abs) if rates else 0.0
        if not all(map(math.isfinite, final)):
            theta = math.nan
        return (final[roles.track], theta, final[roles.track_rate], thetadot)
    final = np.asarray(final, dtype=float)
    rows = np.atleast_2d(final)
    out = np.zeros((rows.shape[0], 4))
    out[:, 0], out[:, 2] = rows[:, roles.track], rows[:, roles.track_rate]
    if roles.angles:
        with np.errstate(invalid="ignore"):
            deviation = np.mod(rows[:, list(roles.angles)] - np.array(roles.upright) + np.pi, _TAU) - np.pi
        worst = np.argmax(np.abs(deviation), axis=1)
        out[:, 1] = np.take_along_axis(deviation, worst[:, None], axis=1)[:, 0]
        rates = rows[:, list(roles.rates)]
        out[:, 3] = np.take_along_axis(rates, np.argmax(np.abs(rates), axis=1)[:, None], axis=1)[:, 0]
    out[~np.isfinite(rows).all(axis=1)] = np.nan  # a non-finite state stays non-finite
    return out if final.ndim == 2 else out[0]


def wrap_angle(theta):
    """The angle wrapped into [-pi, pi), so that 0 is upright whatever the number of turns.

    Parameters
    ----------
    theta : float or array_like
        Angle(s) from upright, rad.

    Returns
    -------
    numpy.ndarray
        Same shape, in [-pi, pi).

    Examples
    --------
    >>> import numpy as np
    >>> float(wrap_angle(2 * np.pi + 0.1).round(12))
    0.1
    >>> float(wrap_angle(np.pi))
    -3.141592653589793
    """
    return np.mod(np.asarray(theta, dtype=float) + np.pi, 2 * np.pi) - np.pi


@dataclass(frozen=True)
class Tolerance:
    """Thresholds that classify the end of a run (see :data:`STATUSES`).

    Parameters
    ----------
    x : float
        ``|x - x_ref|`` at most this for "converged", m.
    theta : float
        ``|wrap(theta)|`` at most this for "converged", rad.
    xdot, thetadot : float
        ``|xdot|`` (m/s) and ``|thetadot|`` (rad/s) at most these for "converged".
    runaway : float
        ``|x - x_ref|`` (m) or ``|xdot|`` (m/s) above this is "diverged"; the adaptive methods stop the
        run there (``math.inf``: never).

    Examples
    --------
    A run 0.3 m from ``x_ref``, at rest and upright, is "converged" with the defaults and not with a
    0.1 m band:

    >>> import numpy as np
    >>> final = np.array([[0.3, 0.0, 0.0, 0.0]])
    >>> statuses(np.array(["ok"]), final, np.zeros(1), Tolerance()).tolist()
    ['converged']
    >>> statuses(np.array(["ok"]), final, np.zeros(1), Tolerance(x=0.1)).tolist()
    ['unsettled']
    """

    x: float = 0.5
    theta: float = 0.05
    xdot: float = 0.5
    thetadot: float = 0.5
    runaway: float = 100.0

    def __post_init__(self) -> None:
        for name in ("x", "theta", "xdot", "thetadot", "runaway"):
            value = getattr(self, name)
            if name == "runaway" and value == math.inf:  # no runaway bound
                continue
            value = real_number("Tolerance", name, value)
            if not value > 0:
                raise InputError(f"Tolerance.{name} must be positive, got {value!r}")
            object.__setattr__(self, name, value)


def _near_and_runaway(x, theta, xdot, thetadot, x_ref, tolerance: Tolerance):
    """Whether a finite final state is within ``tolerance`` of upright at ``x_ref``, and whether it is beyond the
    runaway bound: the one rule, for floats (a single run) and for arrays (a batch) alike."""
    ex = abs(x - x_ref)
    phi = (theta + math.pi) % _TAU - math.pi  # wrap_angle; Python's % on floats is numpy's mod on arrays
    near = (ex <= tolerance.x) & (abs(phi) <= tolerance.theta) & (abs(xdot) <= tolerance.xdot)
    near = near & (abs(thetadot) <= tolerance.thetadot)
    return near, (ex > tolerance.runaway) | (abs(xdot) > tolerance.runaway)


def _wrapped(angle: float) -> float:
    """``angle`` in [-pi, pi): itself when it is there already (no rounding), else wrapped."""
    return angle if -math.pi <= angle < math.pi else (angle + math.pi) % _TAU - math.pi


def statuses(
    codes: np.ndarray, final: np.ndarray, x_ref: np.ndarray, tolerance: Tolerance, roles: Roles | None = None
) -> np.ndarray:
    """The status (B,) of every run, from its stop code (B,) and final state (B, 4).

    A run that reached ``t_final`` (code ``"ok"``) is classified by its final state: non-finite,
    diverged (beyond ``tolerance.runaway``), converged or unsettled; a run that stopped early has the
    status of its stop code.  ``"inaccurate"`` is the caller's (it depends on the settings).  ``roles``: the
    plant's (see :func:`reduced`; default the cart-pole's).
    """
    final = reduced(final, roles)
    finite = np.isfinite(final).all(axis=1)
    safe = np.where(finite[:, None], final, 0.0)  # (a non-finite row is classified below; no warnings from it)
    near, runaway = _near_and_runaway(
        safe[:, _IX], safe[:, _ITHETA], safe[:, _IXDOT], safe[:, _ITHETADOT], x_ref, tolerance
    )
    index = np.where(near, 0, 1)  # indices into STATUSES: converged, else unsettled
    index[runaway] = 2
    index[~finite] = 3
    stopped = codes != "ok"
    if stopped.any():
        for code, name in _STOPPED.items():
            index[codes == code] = _INDEX[name]
    return _NAMES[index]


def status_of(
    code: str, final: tuple[float, ...], x_ref: float, tolerance: Tolerance, roles: Roles | None = None
) -> str:
    """The status of one run (:func:`statuses` for a batch of one, in floats: a run of ``simulate`` pays
    microseconds, not the tens that numpy takes on arrays of one row).

    Examples
    --------
    >>> status_of("ok", (0.3, 0.0, 0.0, 0.0), 0.0, Tolerance())
    'converged'
    >>> status_of("off-track", (0.5, 0.0, 0.0, 0.0), 0.0, Tolerance())
    'off-track'
    """
    if code != "ok":
        return _STOPPED[code]
    final = reduced(final, roles)
    x, theta, xdot, thetadot = final[_IX], final[_ITHETA], final[_IXDOT], final[_ITHETADOT]
    if not (math.isfinite(x) and math.isfinite(theta) and math.isfinite(xdot) and math.isfinite(thetadot)):
        return "non-finite"
    near, runaway = _near_and_runaway(x, theta, xdot, thetadot, x_ref, tolerance)
    return "diverged" if runaway else "converged" if near else "unsettled"


def status_message(
    status: str,
    code: str,
    *,
    t_reached: float,
    t_final: float,
    final: np.ndarray,
    x_ref: float,
    tolerance: Tolerance,
    method: str,
    max_steps: int | None = None,
    x_max: float | None = None,
    diagnosis: str | None = None,
    detail: str | None = None,
    option: str = "",
    roles: Roles | None = None,
    track: tuple[str, str] = ("x", "m"),
) -> str:
    """One sentence on how a run ended, with the remedy that fits (``diagnosis``: why ``max_steps`` ran out,
    ``"stiff"``, ``"blow-up"`` or None; ``detail``: the solver's own words, for CVODES; ``option``: ``""`` to name
    the remedies' settings as the API does, ``"--"`` as the command line does; ``roles`` and ``track``, the
    plant's roles and the name and unit of its track coordinate, default the cart-pole's)."""
    final = reduced(final, roles)
    x, unit = track

    def name(setting: str) -> str:
        return f"{option}{setting.replace('_', '-')}" if option else setting

    def methods(*names: str) -> str:
        if option:
            return f"{name('method')} " + ", ".join(names[:-1]) + f" or {names[-1]}"
        return "method=" + ", ".join(repr(n) for n in names[:-1]) + f" or {names[-1]!r}"

    at = f"at t = {t_reached:.6g} s of {t_final:g} s"
    if status == "converged":
        return f"converged: upright within the tolerances at x_ref = {x_ref:g} {unit} at t = {t_final:g} s"
    if status in ("unsettled", "inaccurate"):
        ex, phi = final[_IX] - x_ref, float(wrap_angle(final[_ITHETA]))
        where = (
            f"|{x} - x_ref| = {abs(ex):.3g} {unit}, |theta| = {abs(phi):.3g} rad, "
            f"|{x}dot| = {abs(final[_IXDOT]):.3g} {unit}/s"
        )
        text = f"reached t = {t_final:g} s, not within the tolerances of upright at x_ref ({where})"
        if status == "inaccurate":
            return "inaccurate: made at settings that cannot give a meaningful result (see the warnings); " + text
        return "unsettled: " + text
    if status == "diverged":
        ex, xdot = abs(final[_IX] - x_ref), abs(final[_IXDOT])
        what = f"|{x} - x_ref| = {ex:.3g} {unit}" if ex > tolerance.runaway else f"|{x}dot| = {xdot:.3g} {unit}/s"
        return (
            f"diverged: {what} beyond the runaway bound {tolerance.runaway:g} {at} (Tolerance.runaway); "
            "the controller does not bring this run back: try other gains or initial state"
        )
    if status == "off-track":
        limit = "" if x_max is None else f" = {x_max:g} {unit}"
        edge = "the cart reached the edge of the track" if x == "x" else f"{x} reached the edge of its range"
        return f"off-track: {edge}, |{x}| = x_max{limit}, {at}"
    if status == "non-finite":
        return (
            f"non-finite: the state or its derivative became NaN or inf {at}; "
            f"try other gains or initial state, or a shorter {name('t_final')}"
        )
    # failed: the integrator gave up
    if code == "max_steps":
        spent = f"failed: {method} used its {name('max_steps')} = {max_steps} steps {at}"
        if diagnosis == "blow-up":
            return (
                f"{spent}, because the state was blowing up (|thetadot| = {abs(final[_ITHETADOT]):.3g} rad/s): "
                "more steps will not help; try other gains or initial state"
            )
        if diagnosis == "stiff":
            return (
                f"{spent}: the problem is stiff there (the step is held by stability, not accuracy); "
                f"use an implicit method, {methods('auto', 'bdf', 'cvodes')}"
            )
        return f"{spent}; raise {name('max_steps')}, loosen {name('rtol')}/{name('atol')} or shorten {name('t_final')}"
    if code == "step_too_small":
        return (
            f"failed: the step size of {method} fell below the resolution of t {at}: the solution is "
            "(nearly) singular there; try other gains or initial state"
        )
    return (
        f"failed: {method} failed {at}"
        + ("" if detail is None else f" ({detail})")
        + (f"; try other gains or initial state, a shorter {name('t_final')} or a looser {name('rtol')}/{name('atol')}")
    )


def diagnose(
    jacobian: np.ndarray | None, final: np.ndarray, h_mean: float, explicit: bool, roles: Roles | None = None
) -> str | None:
    """Why a run ran out of steps: ``"blow-up"`` (the state is huge), ``"stiff"`` (an explicit method whose
    mean step sits near its stability limit on the closed loop's fastest decaying mode), or None (neither: it needed
    more steps for accuracy).

    ``jacobian`` is the closed loop's (4, 4) Jacobian at the final state (None if unknown)."""
    final = reduced(final, roles)
    if not np.isfinite(final).all() or abs(final[_ITHETADOT]) > 1e4 or abs(final[_IXDOT]) > 1e4:
        return "blow-up"
    if explicit and jacobian is not None and np.isfinite(jacobian).all() and math.isfinite(h_mean):
        eigenvalues = np.linalg.eigvals(jacobian)
        stable = eigenvalues[eigenvalues.real < 0]
        fastest = float(np.abs(stable).max()) if stable.size else 0.0
        # The explicit pairs are stable along the negative real axis up to |h lambda| of about 3.3 (DOPRI5) to
        # 6 (DOP853): a mean step within a factor of 3 to 6 of that, on a decaying mode, is held by stability.
        if fastest * h_mean > 1.0:
            return "stiff"
    return None
