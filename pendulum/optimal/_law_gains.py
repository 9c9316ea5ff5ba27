"""The best gains of law (9) under an input and a track limit, by direct transcription: :func:`best_law_gains`.

Law (9), ``u = k1 (x - x_ref) + k2 sin(theta) + (k3 - c thetadot^2) xdot + k4 thetadot``, is a closed loop whose
only freedom is its five gains.  :func:`best_law_gains` makes the gains decision variables of one NLP together
with the closed-loop states of a transcription of :data:`~pendulum.optimal.TRANSCRIPTIONS` (the same one
:func:`~pendulum.optimal.swing_up` uses), with the law's own force imposed at every path point, ``|u| <= u_max``
and ``|x| <= x_max`` as constraints there (so the law never needs clipping), the swing-up from hanging to a small
neighbourhood of upright, and the Routh-Hurwitz conditions of the upright linearisation (derive/'s generated
characteristic polynomial) as constraints on the gains.  It minimises the force limit on a given track or the
track on a given force limit, from several starts, and verifies the answer by simulation.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from pendulum._validate import limit, real_number
from pendulum.errors import InputError, InputTypeError
from pendulum.model import Params, Unified, casadi_function, check_params
from pendulum.optimal._transcriptions import TRANSCRIPTIONS
from pendulum.simulation import simulate_batch
from pendulum.stability import is_admissible, quartic_determinants

__all__ = ["LAW_OBJECTIVES", "LawGains", "best_law_gains"]

#: What :func:`best_law_gains` can minimise: the force limit on a given track, or the track under a given limit.
LAW_OBJECTIVES = ("force", "track")

#: Box of the random starts, as in the repository's gain search of law (9) under limits (docs/findings.rst).
RANDOM_BOX: dict[str, tuple[float, float]] = {
    "k1": (0.0, 40.0),
    "k2": (0.0, 300.0),
    "k3": (0.0, 40.0),
    "k4": (0.0, 150.0),
    "c": (0.0, 20.0),
}

_GAINS = ("k1", "k2", "k3", "k4", "c")
# the NLP's gain variables are k / _SCALE: of order 1 near the paper's (2, 140, 6, 60, 3) and its local optima
_SCALE = np.array([1.0, 100.0, 10.0, 10.0, 1.0])
_BATCH, _MAX_BATCHES = 500, 20  # random draws simulated at once; about 1 in 10 admissible ones swings up
#: IPOPT's options for every solve (a start that needs more iterations is rarely a good one).
_IPOPT = {"print_level": 0, "sb": "yes", "max_iter": 500, "tol": 1e-8}
_PAPER_START = (0.01, math.pi, 0.0, 0.0)  # Section IV's x(0) = 0.01 m: hanging at rest is an equilibrium of (9)


@dataclass(frozen=True, eq=False)
class LawGains:
    """The best gains of law (9) that :func:`best_law_gains` found, the manoeuvre they make and its check.

    Attributes
    ----------
    controller : Unified
        Law (9) with the gains found (``x_ref = 0``).
    params : Params
        The cart-pole.
    transcription : str
        The name of the transcription in :data:`~pendulum.optimal.TRANSCRIPTIONS`.
    start : numpy.ndarray, shape (4,)
        The initial state of the swing-up (and of :meth:`verify`).
    objective : str
        ``"force"`` (the least force limit on the track ``x_max``) or ``"track"`` (the least track under
        ``u_max``).
    value : float
        The optimum of the NLP: the least peak ``|u|`` at its path points, N, or the least peak ``|x|``, m.
    u_max, x_max : float or None
        The limits of the answer: for ``"force"``, ``u_max`` is ``value`` and ``x_max`` the given track; for
        ``"track"``, ``x_max`` is ``value`` and ``u_max`` the given limit.
    times : numpy.ndarray, shape (K,)
        The interval boundaries of the transcription (swing-up phase, then settling phase), s.
    states : numpy.ndarray, shape (K, 4)
        The transcribed closed-loop states there.
    forces : numpy.ndarray, shape (K,)
        Law (9)'s force at those states, N.
    t_swing : float
        The length of the swing-up phase, s.
    t_final : float
        The horizon T, s: by it the state is within ``neighbourhood`` of upright at rest.
    report : dict
        IPOPT's ``status``, ``success``, ``iterations`` and ``solve_s`` of the kept start, its ``start`` (name),
        ``max_violation`` (the largest constraint violation of the NLP at the solution) and ``starts``: one
        dict per start tried (``name``, ``gains``, ``status``, ``success``, ``value``, ``iterations``,
        ``solve_s``, ``verified``).
    verification : dict
        :meth:`verify` of the answer over ``verify_t_final`` seconds (see there).

    Examples
    --------
    See :func:`best_law_gains`, which returns it (a solve takes seconds to minutes, so it is shown once).
    """

    controller: Unified
    params: Params
    objective: str
    transcription: str
    value: float
    u_max: float
    x_max: float | None
    start: np.ndarray
    times: np.ndarray
    states: np.ndarray
    forces: np.ndarray
    t_swing: float
    t_final: float
    report: dict = field(default_factory=dict)
    verification: dict = field(default_factory=dict)

    @property
    def gains(self) -> dict[str, float]:
        """The five gains found, by name."""
        return {name: float(getattr(self.controller, name)) for name in _GAINS}

    def verify(self, t_final: float = 30.0, *, rtol: float = 1e-2, points_per_second: int = 1000) -> dict:
        """Simulate the gains closed loop from the start under the answer's limits, and judge the run.

        The run is :func:`pendulum.simulate` with CVODES (tolerances 1e-9) and ``u_max``, ``x_max`` each widened
        by the fraction ``rtol`` (the limits hold at the transcription's points; between them to its accuracy).
        The simulator clips the force, so the unclipped law (9) is also evaluated along the run: it must stay
        within the widened ``u_max`` too, so that the clip never acted.

        Parameters
        ----------
        t_final : float
            Simulated horizon, s.
        rtol : float
            Relative tolerance on both limits (>= 0).
        points_per_second : int
            Output density of the run, on which the unclipped force is evaluated.

        Returns
        -------
        dict
            ``status`` and ``message`` of the run, ``peak_u`` (of the unclipped law, N), ``peak_x`` (m),
            ``t_final`` and ``ok``: converged, and both peaks within the widened limits.
        """
        from pendulum.simulation import simulate

        t_final = real_number("LawGains.verify", "t_final", t_final)
        rtol = real_number("LawGains.verify", "rtol", rtol)
        if not t_final > 0 or rtol < 0:
            raise InputError(f"LawGains.verify: t_final must be positive and rtol >= 0, got {t_final!r}, {rtol!r}")
        u_limit = self.u_max * (1.0 + rtol)
        x_limit = None if self.x_max is None else self.x_max * (1.0 + rtol)
        run = simulate(
            self.start, t_final, params=self.params, controller=self.controller, method="cvodes", rtol=1e-9,
            atol=1e-9, n_points=int(t_final * points_per_second) + 1, u_max=u_limit, x_max=x_limit,
        )  # fmt: skip
        unclipped = self.controller.law()(run.states.T, self.controller.vector(), self.params.vector())
        peak_u = float(np.abs(np.asarray(unclipped)).max())
        peak_x = max(float(np.abs(run.states[:, 0]).max()), float(run.metrics().peak_x))
        ok = run.status == "converged" and peak_u <= u_limit and (x_limit is None or peak_x <= x_limit)
        return {"status": run.status, "message": run.message, "peak_u": peak_u, "peak_x": peak_x,
                "t_final": t_final, "ok": bool(ok)}  # fmt: skip


def best_law_gains(
    *,
    params: Params | None = None,
    objective: str = "force",
    u_max: float | None = None,
    x_max: float | None = None,
    starts: Sequence | None = None,
    n_random: int = 4,
    seed: int = 0,
    start=None,
    intervals: int = 200,
    settle_intervals: int = 60,
    transcription: str = "radau",
    t_swing_max: float = 12.0,
    t_settle_max: float = 25.0,
    neighbourhood: float = 0.05,
    decay: float = 0.05,
    margin: float = 0.005,
    continuation: int = 4,
    verify_t_final: float = 30.0,
) -> LawGains:
    """The gains of law (9) that swing up from hanging with the least force, or on the shortest track.

    One NLP (``casadi.Opti``, IPOPT) per start, its decision variables the gains ``k1, k2, k3, k4, c``
    (``x_ref = 0``), the closed-loop states of a transcription and two horizons: a swing-up phase of
    ``intervals`` intervals and a settling phase of ``settle_intervals``, chained.  Its constraints:

    - the closed loop ``xdot = f(x, u(x, k))`` with law (9)'s own force, unclipped, at every path point;
    - ``|u| <= u_max`` and ``|x| <= x_max`` at every path point, each tightened by the fraction ``margin`` so
      that they hold between the points as well;
    - the start (hanging at rest, 0.01 m off: exactly hanging at rest is an equilibrium of law (9)) and, at the
      horizon T, the state within ``neighbourhood`` of upright at rest (theta at any multiple of 2 pi);
    - the upright linearisation stable with decay rate at least ``decay``: the Routh-Hurwitz conditions (the
      coefficients ``a1 .. a4`` and the determinants ``Delta2``, ``Delta3`` of :func:`pendulum.hurwitz`) of
      derive/'s generated characteristic polynomial ``charpoly_unified_up``, shifted by ``decay`` so that every
      eigenvalue has Re <= -``decay``; the gains are then admissible (:func:`pendulum.is_admissible`).

    It minimises an epigraph variable: the peak ``|u|`` (``"force"``) or the peak ``|x|`` (``"track"``).
    The problem is not convex: each start (the paper's gains, then ``n_random`` admissible draws from
    :data:`RANDOM_BOX` whose own unclipped closed loop swings up, drawn with ``seed``; or ``starts``) is
    simulated to give the initial guess, solved (along a continuation of the given limit from the start's own
    peak, see ``continuation``), and its answer verified (:meth:`LawGains.verify`); the best verified answer is
    kept (the best solved one if none verifies).

    Parameters
    ----------
    params : Params, optional
        The cart-pole (default: the paper's).
    objective : {"force", "track"}
        Least force limit on the track ``x_max`` (``u_max`` then an optional cap); or least track under
        ``u_max`` (``x_max`` then an optional cap).
    u_max : float, optional
        Force limit, N (needed by ``"track"``).
    x_max : float, optional
        Track half-length, m (needed by ``"force"``).
    starts : sequence of Unified or of 5 gains, optional
        The starts instead of the default ones.
    n_random : int
        Number of random admissible starts after the paper's gains (default starts only).
    seed : int
        Seed of the random starts.
    start : array_like, shape (4,), optional
        Initial state (default ``[0.01, pi, 0, 0]``, Section IV's).
    intervals, settle_intervals : int
        Intervals of the swing-up and of the settling phase.
    transcription : str
        A name of :data:`~pendulum.optimal.TRANSCRIPTIONS`.
    t_swing_max, t_settle_max : float
        Upper bounds of the two phases' lengths, s.
    neighbourhood : float
        Half-width of the box around upright at rest the state must reach by T (m, rad, m/s, rad/s).
    decay : float
        Least decay rate of the upright linearisation, 1/s (>= 0; 0: the bare Hurwitz conditions).
    margin : float
        Relative tightening of the limits in the NLP (0 <= margin < 0.5).
    continuation : int
        Number of NLP solves from a start that is outside the given limit: the limit is lowered geometrically
        from the start's own peak to it, each solve warm-started by the previous optimum (1: one solve).
    verify_t_final : float
        Horizon of the verifying simulation, s.

    Returns
    -------
    LawGains

    Raises
    ------
    InputError
        For an unknown objective or transcription, a missing or bad limit, a bad option (the message names
        it), or when IPOPT solves the problem from no start (the message lists each start's status).

    Examples
    --------
    The least force with which law (9) swings up on a +-2 m track, from the paper's gains only (which need
    443 N and 2.08 m of track):

    >>> best = best_law_gains(objective="force", x_max=2.0, n_random=0, intervals=100, settle_intervals=20)
    >>> best.report["success"], best.verification["ok"], bool(best.value < 443.0)
    (True, True, True)
    >>> sorted(best.gains)
    ['c', 'k1', 'k2', 'k3', 'k4']
    """
    params = check_params(Params() if params is None else params)
    if objective not in LAW_OBJECTIVES:
        raise InputError(f"objective must be one of {', '.join(map(repr, LAW_OBJECTIVES))}, got {objective!r}")
    if transcription not in TRANSCRIPTIONS:
        raise InputError(f"transcription must be one of {', '.join(map(repr, TRANSCRIPTIONS))}, got {transcription!r}")
    u_max = limit("best_law_gains", "u_max", u_max, unit="N", allow_inf=False)
    x_max = limit("best_law_gains", "x_max", x_max, unit="m", allow_inf=True)
    x_max = None if x_max == math.inf else x_max
    if objective == "force" and x_max is None:
        raise InputError("best_law_gains: objective='force' needs a finite x_max (the track, m) to minimise u_max on")
    if objective == "track" and u_max is None:
        raise InputError("best_law_gains: objective='track' needs u_max (the force limit, N) to minimise x_max under")
    for name, value, low in (("intervals", intervals, 2), ("settle_intervals", settle_intervals, 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= 5000:
            raise InputError(f"best_law_gains.{name} must be an integer from {low} to 5000, got {value!r}")
    if isinstance(n_random, bool) or not isinstance(n_random, (int, np.integer)) or not 0 <= n_random <= 1000:
        raise InputError(f"best_law_gains.n_random must be an integer from 0 to 1000, got {n_random!r}")
    if isinstance(continuation, bool) or not isinstance(continuation, (int, np.integer)) or not 1 <= continuation <= 50:
        raise InputError(f"best_law_gains.continuation must be an integer from 1 to 50, got {continuation!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"best_law_gains.seed must be a non-negative integer, got {seed!r}")
    numbers = {}
    for name, value, low, high in (
        ("t_swing_max", t_swing_max, 0.0, math.inf), ("t_settle_max", t_settle_max, 0.0, math.inf),
        ("neighbourhood", neighbourhood, 0.0, 1.0), ("verify_t_final", verify_t_final, 0.0, math.inf),
    ):  # fmt: skip
        numbers[name] = real_number("best_law_gains", name, value)
        if not low < numbers[name] < high:
            raise InputError(f"best_law_gains.{name} must be in ({low:g}, {high:g}), got {value!r}")
    numbers["continuation"] = int(continuation)
    decay = real_number("best_law_gains", "decay", decay)
    margin = real_number("best_law_gains", "margin", margin)
    if decay < 0:
        raise InputError(f"best_law_gains.decay must be >= 0 (a least decay rate, 1/s), got {decay!r}")
    if not 0 <= margin < 0.5:
        raise InputError(f"best_law_gains.margin must be in [0, 0.5) (a fraction of the limits), got {margin!r}")
    x0 = np.array(_PAPER_START if start is None else start, dtype=float)
    if x0.shape != (4,) or not np.isfinite(x0).all():
        raise InputError(f"best_law_gains.start must be 4 finite numbers [x, theta, xdot, thetadot], got {start!r}")
    if x_max is not None and abs(x0[0]) >= x_max * (1 - margin):
        raise InputError(f"best_law_gains.start: |x| = {abs(x0[0]):g} is not inside x_max = {x_max:g}")
    candidates = _starts(starts, n_random, seed, params, x0)

    problem = _Problem(params, objective, u_max, x_max, x0, int(intervals), int(settle_intervals), transcription,
                       numbers, decay, margin)  # fmt: skip
    tried, answers = [], []
    for name, gains in candidates:
        answer = problem.solve(gains, name)
        entry = {"name": name, "gains": gains.tolist(), **{k: answer.report[k] for k in ("status", "success")},
                 "value": answer.value, "iterations": answer.report["iterations"],
                 "solve_s": answer.report["solve_s"], "verified": None}  # fmt: skip
        if answer.report["success"]:
            entry["verified"] = answer.verification["ok"]
            answers.append(answer)
        tried.append(entry)
    if not answers:
        summary = "; ".join(f"{t['name']}: {t['status']} after {t['iterations']} iterations" for t in tried)
        raise InputError(
            f"best_law_gains: IPOPT solved the {objective!r} problem from none of {len(tried)} starts ({summary}); "
            "try a looser limit, more starts (n_random) or a longer t_swing_max"
        )
    verified = [a for a in answers if a.verification["ok"]]
    best = min(verified or answers, key=lambda a: a.value)
    best.report["starts"] = tried
    return best


def _starts(starts, n_random: int, seed: int, params: Params, x0: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """The (name, gains (5,)) of each start: ``starts``, or the paper's gains and random admissible draws that
    swing up from ``x0`` (unclipped, no track; fewer if :data:`_MAX_BATCHES` batches hold too few)."""
    if starts is not None:
        if isinstance(starts, (str, Unified)) or not isinstance(starts, Sequence) or not starts:
            raise InputTypeError("best_law_gains.starts must be a non-empty sequence of Unified or of 5 gains")
        out = []
        for i, item in enumerate(starts):
            if isinstance(item, Unified):
                gains = item.vector()[:5]
            else:
                gains = np.asarray(item, dtype=float)
                if gains.shape != (5,) or not np.isfinite(gains).all():
                    raise InputError(f"best_law_gains.starts[{i}] must be a Unified or 5 finite gains {_GAINS}")
            if not is_admissible(gains[:4], params=params, controller=Unified(c=float(gains[4]))):
                raise InputError(f"best_law_gains.starts[{i}] = {gains.tolist()} is not admissible (upright unstable)")
            out.append((f"starts[{i}]", gains))
        return out
    out = [("paper", Unified().vector()[:5])]
    rng = np.random.default_rng(seed)
    # most admissible draws of the box run away from hanging (c thetadot^2 xdot pumps without bound): a start
    # is only worth its solve if its own closed loop swings up, so draws are simulated (batched) and filtered
    for _ in range(_MAX_BATCHES):
        if len(out) > n_random:
            break
        draws = np.column_stack([rng.uniform(*RANDOM_BOX[name], _BATCH) for name in _GAINS])
        draws = draws[is_admissible(draws[:, :4], params=params)]  # c is not in the upright linearisation
        if not len(draws):
            continue
        runs = simulate_batch(x0, 30.0, params=params, gains=np.column_stack([draws, np.zeros(len(draws))]))
        for draw in draws[np.asarray(runs.status) == "converged"][: 1 + n_random - len(out)]:
            out.append((f"random[{len(out) - 1}]", draw))
    return out


class _Problem:
    """The NLP of :func:`best_law_gains`, built once and solved from each start (``Opti`` copies its state)."""

    def __init__(self, params, objective, u_max, x_max, x0, intervals, settle, transcription, numbers, decay, margin):
        self.params, self.objective, self.x0 = params, objective, x0
        self.u_max, self.x_max, self.transcription = u_max, x_max, transcription
        self.verify_t_final, self.intervals = numbers["verify_t_final"], intervals
        f, law = casadi_function("f"), casadi_function("u_unified")
        p = params.vector()
        opti = self.opti = ca.Opti()
        self.z = opti.variable(5)  # the gains over _SCALE
        gains = ca.vertcat(_SCALE * self.z, 0.0)  # x_ref = 0

        def closed(state, _u, params_):
            return f(state, law(state, gains, params_), params_)

        # two chained phases, each a transcription of TRANSCRIPTIONS with its own horizon: the swing-up is
        # fast (the force peaks within tenths of a second), the settling slow, and one mesh would waste either
        self.T1, self.T2 = opti.variable(), opti.variable()
        method = TRANSCRIPTIONS[transcription]
        swing = method.transcribe(opti, closed, 4, intervals, self.T1, p)
        settle = method.transcribe(opti, closed, 4, settle, self.T2, p)
        for nodes in (swing, settle):
            opti.subject_to(nodes.U == 0)  # the transcription's own input is unused: the law gives the force
        opti.subject_to(swing.X[:, 0] == x0)
        opti.subject_to(settle.X[:, 0] == swing.X[:, -1])
        self.swing, self.settle = swing, settle
        path = ca.horzcat(swing.path, settle.path)
        force = law(path, gains, p)  # law (9) at every path point (a Function maps over columns)
        end = settle.X[:, -1]
        r = numbers["neighbourhood"]
        opti.subject_to(opti.bounded(-r, end[[0, 2, 3]], r))
        opti.subject_to(ca.cos(end[1]) >= math.cos(r))  # theta within r of any multiple of 2 pi
        opti.subject_to(opti.bounded(0.1, self.T1, numbers["t_swing_max"]))
        opti.subject_to(opti.bounded(0.1, self.T2, numbers["t_settle_max"]))
        self.peak = opti.variable()
        self.tight = 1.0 - margin
        # the given limit is a parameter, so that one NLP is solved along a continuation from the start's own
        # peak down to it (a start far outside the limit rarely converges in one step)
        self.limit = opti.parameter()
        self.given = x_max if objective == "force" else u_max
        limited, minimised = (path[0, :], force) if objective == "force" else (force, path[0, :])
        opti.subject_to(opti.bounded(-self.peak, minimised, self.peak))
        opti.subject_to(opti.bounded(-self.limit, limited, self.limit))
        cap = u_max if objective == "force" else x_max
        if cap is not None:
            opti.subject_to(self.peak <= cap * self.tight)
        # upright admissibility: the Hurwitz conditions of p(s - decay), p derive/'s charpoly of the upright
        # linearisation; its coefficients are polynomial in the gains, so the constraints are smooth
        a = casadi_function("charpoly_unified_up")(gains, p)
        for condition in _shifted_hurwitz([a[i] for i in range(5)], decay):
            opti.subject_to(condition >= 0)
        opti.subject_to(self.z[4] >= 0)  # c >= 0: the law's coupled dissipation, as the paper designs it
        opti.minimize(self.peak)
        opti.solver("ipopt", {"print_time": False, "expand": True}, dict(_IPOPT))
        self.continuation = numbers["continuation"]
        self.t_max = numbers["t_swing_max"], numbers["t_settle_max"]

    def solve(self, gains: np.ndarray, name: str) -> LawGains:
        from pendulum.simulation import simulate

        opti, controller = self.opti, Unified().with_gains([*gains, 0.0])
        # the initial guess: the start's own closed loop, unclipped and without a track (dynamically consistent)
        guess = simulate(self.x0, 40.0, params=self.params, controller=controller, method="cvodes", n_points=8001)
        metrics = guess.metrics()
        swung = metrics.swing_up_time + 0.5 if np.isfinite(metrics.swing_up_time) else 3.0
        t1 = float(np.clip(swung, 0.5, min(8.0, self.t_max[0])))
        t2 = min(10.0, self.t_max[1])
        t, states = np.asarray(guess.t), np.nan_to_num(np.asarray(guess.states))
        for nodes, offset, length, T in ((self.swing, 0.0, t1, self.T1), (self.settle, t1, t2, self.T2)):
            at = offset + nodes.path_times * length
            opti.set_initial(nodes.path, np.vstack([np.interp(at, t, states[:, i]) for i in range(4)]))
            opti.set_initial(T, length)
        opti.set_initial(self.z, gains / _SCALE)
        u = np.abs(np.nan_to_num(np.asarray(guess.u, dtype=float)))
        within = np.abs(states[:, 0][t <= t1 + t2]).max(), u[t <= t1 + t2].max()
        opti.set_initial(self.peak, within[1] if self.objective == "force" else within[0])
        own = within[0] if self.objective == "force" else within[1]  # the start's peak of the limited quantity
        steps = self.continuation if own > self.given else 1
        levels = np.geomspace(max(own, self.given), self.given, steps) * self.tight
        started, iterations = time.perf_counter(), 0
        solution = None
        for level in levels:
            if solution is not None:
                opti.set_initial(solution.value_variables())  # each level starts from the previous optimum
            opti.set_value(self.limit, level)
            try:
                solution, success = opti.solve(), True
            except RuntimeError:
                solution, success = opti.debug, False
            stats = opti.stats()
            iterations += stats.get("iter_count", 0)
            if not success:
                break
        solve_s = time.perf_counter() - started
        g = np.asarray(solution.value(opti.g)).ravel()
        lbg, ubg = np.asarray(solution.value(opti.lbg)).ravel(), np.asarray(solution.value(opti.ubg)).ravel()
        violation = float(max(0.0, np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))
        report = {"status": stats.get("return_status"), "success": success, "iterations": iterations,
                  "solve_s": solve_s, "start": name, "max_violation": violation,
                  "continuation": [float(v / self.tight) for v in levels]}  # fmt: skip
        k = _SCALE * np.asarray(solution.value(self.z), dtype=float).ravel()
        found = Unified().with_gains([*k, 0.0])
        T1, T2 = float(solution.value(self.T1)), float(solution.value(self.T2))
        X = np.hstack([np.asarray(solution.value(self.swing.X)), np.asarray(solution.value(self.settle.X))[:, 1:]])
        times = np.concatenate([np.linspace(0.0, T1, self.intervals + 1), T1 + np.linspace(0.0, T2, X.shape[1]
                                - self.intervals)[1:]])  # fmt: skip
        value = float(solution.value(self.peak))
        u_lim, x_lim = (value, self.x_max) if self.objective == "force" else (self.u_max, value)
        answer = LawGains(
            controller=found, params=self.params, objective=self.objective, transcription=self.transcription,
            value=value, u_max=u_lim, x_max=x_lim, start=self.x0, times=times, states=X.T,
            forces=np.asarray(found.law()(X, found.vector(), self.params.vector())).ravel(), t_swing=T1,
            t_final=T1 + T2, report=report,
        )  # fmt: skip
        if success:
            object.__setattr__(answer, "verification", answer.verify(self.verify_t_final))
        return answer


def _shifted_hurwitz(a: list, decay: float) -> list:
    """The Hurwitz conditions (each ``>= 0``) of the monic quartic ``p(s - decay)``, p's coefficients ``a``.

    ``p(s - decay)`` is Hurwitz exactly when every root of p has Re < -decay.  The conditions are those
    derive/ emits for the quartic (a1 .. a4 and Delta2, Delta3 positive), by the package's
    :func:`~pendulum.stability._hurwitz.quartic_determinants`.
    """
    n = len(a) - 1
    shifted = [0.0] * (n + 1)
    for i, coefficient in enumerate(a):  # a_i s^(n - i) -> a_i (s - decay)^(n - i), expanded binomially
        power = n - i
        for j in range(power + 1):
            shifted[n - j] = shifted[n - j] + coefficient * math.comb(power, j) * (-decay) ** (power - j)
    b1, b2, b3, b4 = shifted[1:]
    _, delta2, delta3, _ = quartic_determinants(b1, b2, b3, b4)
    return [b1, b2, b3, b4, delta2, delta3]
