"""Nonlinear model-predictive control (NMPC) in a sampled-data loop: :class:`MPC`.

At every sample the controller solves, from the measured state, a finite-horizon optimal-control problem by
multiple shooting (RK4 substeps on each interval, the input constant on it) and applies the first input of
its plan; the next solve starts from that plan shifted by the time that passed (states, inputs and the
solver's multipliers).  The NLP is built once (a ``casadi.nlpsol``; the model, weights and target are its
parameters), the measured state enters through the bounds of the first node, so a sample costs one call of the
solver.  Its functions are generated as C and compiled once into the package's verified cache
(``pendulum.simulation.cache_dir()``) where a C compiler is found; else the NLP is expanded to SX and CasADi's
virtual machine evaluates it, two to four times slower (a 4-iteration solve near upright: fatrop 3.7 ms
compiled, 14 ms in the virtual machine).
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from pendulum._validate import limit, real_number
from pendulum.errors import InputError
from pendulum.model import LQR, plant, plant_of
from pendulum.optimal._swing_up import OptimalTrajectory, swing_up
from pendulum.simulation import CompilerError, compiled_library, find_compiler

__all__ = ["MPC", "SOLVERS"]

#: The NLP solvers :class:`MPC` can use: fatrop (interior point on the optimal-control structure, a Riccati
#: recursion; the default) and IPOPT (general interior point, sparse LDL^T), both in the casadi wheel.
SOLVERS = ("fatrop", "ipopt")

#: IPOPT's statuses taken as a solved problem (an acceptable point is one within IPOPT's looser tolerances).
_IPOPT_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


#: The swing-ups tried in turn for the first plan (:meth:`MPC._first_guess`): a coarse one is cheap (~0.3 s),
#: but from some starts (case 1's, x = 0.01 m) IPOPT reports it infeasible where a finer one or a longer
#: initial horizon is solved.
GUESS_ATTEMPTS: tuple[dict, ...] = ({"intervals": 20}, {"intervals": 40}, {"intervals": 20, "t_guess": 5.0})


class MPC:
    """Nonlinear MPC: re-solve a warm-started optimal-control problem at every sample, apply its first input.

    At each call of :meth:`sample` the plan over ``horizon`` seconds from the measured state minimises

    ``sum_k h (e(x_k)' Q e(x_k) + R u_k^2) + (x_N - x*)' P (x_N - x*)``

    over ``intervals`` intervals of length ``h = horizon / intervals`` (the input constant on each, the state
    propagated by ``substeps`` RK4 steps per interval: multiple shooting), subject to ``|u_k| <= u_max`` and
    ``|track coordinate| <= x_max`` at the nodes.  ``x*`` is the upright equilibrium, ``P`` the Riccati solution
    of :class:`pendulum.LQR` on the same ``params``, ``Q`` and ``R`` (the LQR's cost-to-go, so the tail beyond
    the horizon is priced as the LQR would pay near upright).  In the stage error ``e`` every pendulum angle
    error ``d`` is replaced by ``2 sin(d / 2)``: equal to ``d`` to second order, its square ``2 (1 - cos d)`` is
    2 pi-periodic, so a full turn costs nothing and a state past the bottom is not priced as if it had to unwind.
    The terminal cost is the plain quadratic (it is only meaningful near upright); its upright is the one
    (``theta* = 2 pi k``) nearest the end of the previous plan, so the target does not jump between samples.

    The periodic cost has a stationary point at hanging at rest (``sin`` of the error's half is 1, its slope
    0): a solver started there with ``u = 0`` has no gradient to leave it.  So the first call (and the first
    after :meth:`reset`) starts from an honest swing-up guess: the minimum-time swing-up
    :func:`pendulum.optimal.swing_up` of the same plant from the measured state to upright under the same
    ``u_max`` and ``x_max`` (20 Radau intervals, ~0.3 s: part of that first sample's compute time); if that
    fails, from the state held at the measurement with ``u = 0``.

    Timing (the default settings, the paper's cart-pole from hanging at 50 Hz, ``u_max = 20`` N, ``x_max = 0.5``
    m, ``bench/optimal.py``; 2 cores shared with other jobs): fatrop with compiled functions takes 2.0 ms per
    sample (median) and 9.0 ms at the 99th percentile at a load average of 2.5 (6.3 ms and 13.8 ms at 5), so it
    keeps up with 50 Hz; IPOPT 3.3 ms and 13.6 ms (8.2 ms and 20.9 ms at 5).

    Parameters
    ----------
    params : Params, optional
        The model the controller predicts with (default: the paper's cart-pole, ``pendulum.Params()``).  Any
        plant's parameters.  The plant it controls may differ (model error): the loop closes through the
        measured state.
    horizon : float
        The prediction horizon, s (> 0).
    intervals : int
        Number of shooting intervals N over the horizon (2 to 1000; each new N compiles its own library, ~5 s
        once).  Their length ``h = horizon / N`` need not
        be the sample time: the warm start interpolates the previous plan at the times shifted by the time
        between the samples.  A common choice is ``h`` equal to the sample time (the default 1 s / 25 = 40 ms
        is two samples at 50 Hz: fewer variables per solve, the same horizon).
    u_max : float
        Input limit, ``|u| <= u_max`` (N or N m; > 0, finite).
    x_max : float, optional
        Bound of the track coordinate at the nodes, ``|x_k| <= x_max`` (m; None or inf: none).  Between nodes
        it holds to the accuracy of the plan, and on the real plant to the accuracy of the model.
    Q : array_like, shape (n, n) or (n,), optional
        State weight (symmetric positive semidefinite; a vector is its diagonal; default: 50 on the track
        coordinate, 10 on the angles, 5 on the track rate, 1 on the angle rates).  The heavy track weights make
        the swing-up keep to the track even when the plant is 20 % off the model.
    R : float, optional
        Input weight (> 0; default 0.01).
    sample_time : float, optional
        The period the controller is sampled at, s (> 0).  None: the time since the previous call, as the
        sampled-data loop calls it (``pendulum.simulate(..., sample_time=dt)``).  It only sets how far the
        warm start is shifted.
    solver : {"fatrop", "ipopt"}
        The NLP solver (:data:`SOLVERS`): fatrop on the problem's stage structure (the default: about twice as
        fast per sample as IPOPT, the same solutions to the tolerance), or IPOPT.
    substeps : int
        RK4 steps per interval (1 to 50; the default 2 is 20 ms steps, whose plans agree with 4 steps' to
        ~1e-6 in the cost and compile in a third of the time).
    max_iter : int
        Iteration limit of each solve (1 to 10000); a solve that reaches it counts as failed.
    tol : float
        The solver's convergence tolerance (> 0).
    compiled : bool
        Generate the NLP's functions as C and compile them (once, cached) if a C compiler is found (default);
        False: CasADi's virtual machine.  The attribute ``compiled`` says which one runs.

    Attributes
    ----------
    name : str
        ``"mpc"``.
    x_ref : float
        0: the commanded value of the track coordinate.
    plant : Plant
    log : list of dict
        One entry per call of :meth:`sample`: ``t``, ``solve_s`` (wall time of the call, s; includes the
        swing-up guess on a first call), ``status`` and ``success`` of the solver, ``iterations``, ``cost``,
        ``fallback`` (True when the shifted previous plan was applied instead) and ``guess`` (``"swing-up"``,
        ``"hold"`` or ``"shift"``).
    compiled : bool
        Whether the solver runs compiled C (False: no compiler was found, it failed, or ``compiled=False``).
    failures : int
        Solves that failed (each then applies the previous plan shifted to the sample: its input at that
        time, and that plan is shifted again at the next call; no exception is raised mid-run).
    plan : OptimalTrajectory or None
        The plan of the last call, on its own time axis (t = 0 at that sample), ``objective="mpc"``.

    Raises
    ------
    InputError
        For a horizon, intervals, u_max, x_max, sample_time, substeps, max_iter or tol out of range, an unknown
        solver, bad weights or a ``compiled`` that is not a bool (the message names the argument).
    InputTypeError
        For params that are no plant's.

    Examples
    --------
    From hanging, on a +-0.5 m track at 20 N, sampled at 50 Hz:

    >>> import numpy as np
    >>> import pendulum
    >>> mpc = MPC(u_max=20.0, x_max=0.5)
    >>> run = pendulum.simulate([0, np.pi, 0, 0], 4.0, controller=mpc, sample_time=0.02, u_max=20.0, x_max=0.5)
    >>> run.status, mpc.failures
    ('converged', 0)
    """

    name = "mpc"
    x_ref = 0.0

    def __init__(
        self,
        *,
        params=None,
        horizon: float = 1.0,
        intervals: int = 25,
        u_max: float = 20.0,
        x_max: float | None = None,
        Q=None,
        R=None,
        sample_time: float | None = None,
        solver: str = "fatrop",
        substeps: int = 2,
        max_iter: int = 100,
        tol: float = 1e-6,
        compiled: bool = True,
    ) -> None:
        params = params if params is not None else plant("cartpole").Params()
        owner = plant_of(params)
        self.params, self.plant = params, owner
        horizon = real_number("MPC", "horizon", horizon)
        if not horizon > 0:
            raise InputError(f"MPC.horizon must be a positive number of seconds, got {horizon!r}")
        self.intervals = _integer("intervals", intervals, 2, 1000)
        self.substeps = _integer("substeps", substeps, 1, 50)
        self.max_iter = _integer("max_iter", max_iter, 1, 10_000)
        self.tol = real_number("MPC", "tol", tol)
        if not self.tol > 0:
            raise InputError(f"MPC.tol must be positive, got {tol!r}")
        u_max = limit("MPC", "u_max", u_max, unit="N", allow_inf=False)
        if u_max is None:
            raise InputError("MPC.u_max must be a positive finite limit of the input (the NLP needs a bound)")
        x_max = limit("MPC", "x_max", x_max, unit="m", allow_inf=True)
        self.horizon, self.u_max, self.x_max = horizon, u_max, None if x_max == math.inf else x_max
        if sample_time is not None:
            sample_time = real_number("MPC", "sample_time", sample_time)
            if not sample_time > 0:
                raise InputError(f"MPC.sample_time must be a positive number of seconds or None, got {sample_time!r}")
        self.sample_time = sample_time
        if solver not in SOLVERS:
            raise InputError(f"MPC.solver must be one of {', '.join(map(repr, SOLVERS))}, got {solver!r}")
        self.solver = solver
        if not isinstance(compiled, bool):
            raise InputError(f"MPC.compiled must be True or False, got {compiled!r}")
        n, roles = owner.n_states, owner.roles
        # the LQR checks the weights as every LQR of the package does (its messages name Q and R)
        try:
            lqr = LQR(params=params, Q=_default_state_weight(owner) if Q is None else Q, R=0.01 if R is None else R)
        except InputError as error:
            raise InputError(str(error).replace("LQR.R", "MPC.R", 1)) from None
        self.Q, self.R, self.P = np.asarray(lqr.Q, dtype=float), float(lqr.R), np.asarray(lqr.P, dtype=float)
        self.upright = np.array(owner.equilibrium(owner.upright), dtype=float)
        self._angles = np.array(roles.angles, dtype=int)
        self._solver, self.compiled = _build(owner, self, compiled)
        self._p = np.concatenate([np.zeros(n), params.vector(), [horizon / self.intervals], self.Q.ravel(order="F"),
                                  [self.R], np.asarray(self.P, dtype=float).ravel(order="F")])  # fmt: skip
        self._n_w = (n + 1) * self.intervals + n
        self.log: list[dict] = []
        self.failures = 0
        self.plan: OptimalTrajectory | None = None
        self.reset()

    def reset(self) -> None:
        """Forget the previous plan: the next :meth:`sample` starts from a swing-up guess (a new run).

        :meth:`sample` calls it itself when the time goes back (a new run with the same controller)."""
        self._previous = None  # (t, w, lam_w, lam_g) of the last solve

    def sample(self, t: float, state) -> float:
        """The input at sample time ``t`` from the measured ``state``: the first input of a new plan.

        Parameters
        ----------
        t : float
            The sample time, s.
        state : array_like, shape (n,)
            The measured state.

        Returns
        -------
        float
            ``u`` (within ``+-u_max``).

        Examples
        --------
        >>> mpc = MPC(u_max=20.0, x_max=0.5)
        >>> u = mpc.sample(0.0, mpc.plant.equilibrium("up"))
        >>> abs(u) < 1e-6, mpc.log[-1]["success"]
        (True, True)
        """
        started = time.perf_counter()
        t = real_number("MPC.sample", "t", t)
        x0 = self.plant.check_state(state)
        if self._previous is not None and t <= self._previous[0]:
            self.reset()
        if self._previous is None:
            w0, lam_w0, lam_g0 = self._first_guess(x0), None, None
            guess = self._guess_kind
        else:
            w0, lam_w0, lam_g0 = self._shifted(t)
            guess = "shift"
        n, N = self.plant.n_states, self.intervals
        X0 = w0[_x_index(n, N)].reshape(N + 1, n)
        # the angle branch of the guess follows the measurement: shift it by whole turns onto it
        turns = np.round((x0[self._angles] - X0[0, self._angles]) / (2 * np.pi))
        X0[:, self._angles] += 2 * np.pi * turns
        X0[0] = x0
        w0[_x_index(n, N)] = X0.ravel()
        target = self.upright.copy()
        target[self._angles] += 2 * np.pi * np.round((X0[-1, self._angles] - target[self._angles]) / (2 * np.pi))
        lbw, ubw = self._bounds(x0)
        self._p[:n] = target
        arguments = {"x0": w0, "lbx": lbw, "ubx": ubw, "lbg": 0.0, "ubg": 0.0, "p": self._p}
        if lam_w0 is not None:
            arguments.update(lam_x0=lam_w0, lam_g0=lam_g0)
        result = self._solver(**arguments)
        stats = self._solver.stats()
        # IPOPT names its status; fatrop returns a number, so take CasADi's name for it
        status = str(stats.get("return_status" if self.solver == "ipopt" else "unified_return_status", ""))
        success = bool(stats.get("success", False)) or status in _IPOPT_SUCCESS
        w = np.array(result["x"]).ravel()
        success = success and bool(np.isfinite(w).all())
        if success:
            self._previous = (t, w, np.array(result["lam_x"]).ravel(), np.array(result["lam_g"]).ravel())
        else:
            self.failures += 1
            w = w0  # the shifted previous plan (or the first guess)
            self._previous = (t, w0, lam_w0, lam_g0) if lam_w0 is not None else (t, w0, None, None)
        X, U = w[_x_index(n, N)].reshape(N + 1, n), w[_u_index(n, N)]
        h = self.horizon / N
        report = {"status": status, "success": success, "iterations": stats.get("iter_count"),
                  "solve_s": time.perf_counter() - started}  # fmt: skip
        self.plan = OptimalTrajectory(
            plant=self.plant, params=self.params, objective="mpc", transcription="multiple-shooting",
            times=np.arange(N + 1) * h, states=X, inputs=U.copy(), value=float(result["f"]) if success else math.nan,
            u_max=self.u_max, x_max=self.x_max, coordinate=self.plant.roles.track, report=report,
        )  # fmt: skip
        u = float(np.clip(U[0], -self.u_max, self.u_max))
        self.log.append(
            {"t": t, "solve_s": time.perf_counter() - started, "status": status, "success": success,
             "iterations": stats.get("iter_count"), "cost": self.plan.value, "fallback": not success, "guess": guess}
        )  # fmt: skip
        return u

    def _bounds(self, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The variable bounds: the first node fixed at the measurement, the input and track limits elsewhere."""
        n, N = self.plant.n_states, self.intervals
        lbw, ubw = np.full(self._n_w, -np.inf), np.full(self._n_w, np.inf)
        lbw[_u_index(n, N)], ubw[_u_index(n, N)] = -self.u_max, self.u_max
        if self.x_max is not None:
            track = _x_index(n, N).reshape(N + 1, n)[1:, self.plant.roles.track]
            lbw[track], ubw[track] = -self.x_max, self.x_max
        lbw[:n], ubw[:n] = x0, x0
        return lbw, ubw

    def _first_guess(self, x0: np.ndarray) -> np.ndarray:
        """A plan for the first solve: the minimum-time swing-up from ``x0`` under the same limits, on the MPC's
        grid (upright at rest after it ends); the state held with u = 0 if it is not found."""
        n, N = self.plant.n_states, self.intervals
        times = np.arange(N + 1) * (self.horizon / N)
        target = self.upright.copy()
        target[self._angles] += 2 * np.pi * np.round((x0[self._angles] - target[self._angles]) / (2 * np.pi))
        w = np.zeros(self._n_w)
        best = None
        if self.x_max is None or abs(x0[self.plant.roles.track]) < self.x_max:
            for attempt in GUESS_ATTEMPTS:  # non-convex: a start IPOPT fails from is no proof of infeasibility
                try:
                    best = swing_up(params=self.params, u_max=self.u_max, x_max=self.x_max, start=x0,
                                    target=target, transcription="radau", **attempt)  # fmt: skip
                    break
                except InputError:
                    continue
        if best is None:
            self._guess_kind = "hold"
            w[_x_index(n, N)] = np.tile(x0, N + 1)
            return w
        self._guess_kind = "swing-up"
        states = np.array([np.interp(times, best.times, best.states[:, i]) for i in range(n)]).T
        w[_x_index(n, N)] = states.ravel()
        w[_u_index(n, N)] = np.where(times[:-1] < best.t_final, best.u(times[:-1]), 0.0)
        return w

    def _shifted(self, t: float) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """The previous plan (and its multipliers) moved on by the time since it was made, on the same grid:
        interpolated at the shifted node times, its last node (at rest, near upright) held beyond its end."""
        t_before, w, lam_w, lam_g = self._previous
        shift = self.sample_time if self.sample_time is not None else t - t_before
        n, N = self.plant.n_states, self.intervals
        h = self.horizon / N
        nodes = np.arange(N + 1) * h
        at = np.minimum(nodes + shift, nodes[-1])
        # inputs are constant on intervals: take the one each shifted interval starts in
        which = np.minimum(np.floor((nodes[:-1] + shift) / h + 1e-9).astype(int), N - 1)

        def move(vector: np.ndarray, size_g: bool = False) -> np.ndarray:
            out = vector.copy()
            X = vector[_x_index(n, N)].reshape(N + 1, n)
            out[_x_index(n, N)] = np.array([np.interp(at, nodes, X[:, i]) for i in range(n)]).T.ravel()
            out[_u_index(n, N)] = vector[_u_index(n, N)][which]
            return out

        w_new = move(w)
        if lam_w is None:
            return w_new, None, None
        lam_w_new = move(lam_w)
        G = lam_g.reshape(N, n)  # one defect per interval, in order
        lam_g_new = G[which].ravel()
        return w_new, lam_w_new, lam_g_new

    def __repr__(self) -> str:
        return (
            f"MPC(plant={self.plant.name!r}, horizon={self.horizon:g}, intervals={self.intervals}, "
            f"u_max={self.u_max:g}, x_max={self.x_max}, solver={self.solver!r})"
        )


def _default_state_weight(owner) -> list[float]:
    """50 on the track coordinate, 10 on the other coordinates, 5 on the track rate, 1 on the other rates.

    The track's weights keep the cart (arm) from using the whole track at speed: with 10 and 1 there the
    swing-up of a plant 20 % off the model (m = 1.2 or l = 0.36) ran off the +-0.5 m track or fell back to
    hanging; with 50 and 5 it settles, the cart within 0.45 m (tests/test_mpc.py)."""
    n, roles = owner.n_states, owner.roles
    weights = [10.0] * (n // 2) + [1.0] * (n // 2)
    weights[roles.track], weights[roles.track_rate] = 50.0, 5.0
    return weights


def _integer(name: str, value, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        raise InputError(f"MPC.{name} must be an integer from {low} to {high}, got {value!r}")
    return int(value)


def _x_index(n: int, N: int) -> np.ndarray:
    """Where the nodes' states are in the decision vector ``[x_0, u_0, x_1, u_1, ..., x_N]`` (stage-wise, as
    fatrop's structure detection wants)."""
    return (np.arange(N + 1)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()


def _u_index(n: int, N: int) -> np.ndarray:
    return np.arange(N) * (n + 1) + n


#: Optimisation of the generated C: -O1 compiles the default problem's 0.58 MB of C in ~5 s, once (cached); at 4
#: substeps (0.95 MB) -O1 took 14 s and -O2 23 s, and -O3 (the cache's default) longer still.
_C_FLAGS = ("-O1",)


def _nlp(owner, mpc: MPC) -> dict:
    """The NLP of :class:`MPC`: one interval's RK4 map over the N intervals (MX), so that its generated C holds
    one interval's derivatives and not N copies.  Its parameter is ``[target, params, h, vec(Q), R, vec(P)]``:
    nothing numeric is built in, so one compiled library serves every model, horizon and weight."""
    n, N, substeps = owner.n_states, mpc.intervals, mpc.substeps
    f = owner.dynamics_function
    x, u = ca.SX.sym("x", n), ca.SX.sym("u")
    params, h = ca.SX.sym("params", len(owner.parameters)), ca.SX.sym("h")
    step, end = h / substeps, x
    for _ in range(substeps):
        k1 = f(end, u, params)
        k2 = f(end + step / 2 * k1, u, params)
        k3 = f(end + step / 2 * k2, u, params)
        k4 = f(end + step * k3, u, params)
        end = end + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    interval = ca.Function(f"mpc_interval_{owner.name}", [x, u, params, h], [end]).map(N, "serial")
    w = ca.MX.sym("w", (n + 1) * N + n)
    p = ca.MX.sym("p", _n_p(owner))
    target, params_p, h_p, Q, R, P = _unpack(p, owner)
    stages = ca.reshape(w[: (n + 1) * N], n + 1, N)
    X, U = stages[:n, :], stages[n, :]
    X_next = ca.horzcat(stages[:n, 1:], w[(n + 1) * N :])
    error = X - ca.repmat(target, 1, N)
    angles = set(owner.roles.angles)
    periodic = ca.vertcat(*[2 * ca.sin(error[i, :] / 2) if i in angles else error[i, :] for i in range(n)])
    cost = h_p * (ca.sum2(ca.sum1(periodic * (Q @ periodic))) + R * ca.sumsqr(U))
    cost += ca.bilin(P, w[(n + 1) * N :] - target)
    # gap closing, x_{k+1} - F(x_k, u_k), stage by stage: fatrop's form
    defects = ca.vec(X_next - interval(X, U, params_p, h_p))
    return {"x": w, "p": p, "f": cost, "g": defects}


def _n_p(owner) -> int:
    n = owner.n_states
    return n + len(owner.parameters) + 1 + n * n + 1 + n * n


def _unpack(p, owner):
    n, k = owner.n_states, len(owner.parameters)
    at = np.cumsum([0, n, k, 1, n * n, 1, n * n])
    return (p[at[0] : at[1]], p[at[1] : at[2]], p[at[2]], ca.reshape(p[at[3] : at[4]], n, n), p[at[4]],
            ca.reshape(p[at[5] : at[6]], n, n))  # fmt: skip


def _options(owner, mpc: MPC) -> dict:
    n, N = owner.n_states, mpc.intervals
    if mpc.solver == "ipopt":
        return {
            "print_time": False,
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": mpc.max_iter, "tol": mpc.tol,
                      "warm_start_init_point": "yes", "mu_init": 1e-3, "warm_start_bound_push": 1e-6,
                      "warm_start_mult_bound_push": 1e-6, "warm_start_slack_bound_push": 1e-6},
        }  # fmt: skip
    return {
        "print_time": False, "structure_detection": "auto", "equality": [True] * (n * N),
        "fatrop": {"print_level": 0, "max_iter": mpc.max_iter, "tol": mpc.tol, "mu_init": 1e-3},
    }  # fmt: skip


def _build(owner, mpc: MPC, compiled: bool) -> tuple[ca.Function, bool]:
    """The solver of :class:`MPC` and whether its functions are compiled C.

    Compiled: the NLP's functions (cost, defects and their first and second derivatives) generated as C,
    compiled once into the package's verified cache and loaded by ``nlpsol``.  Otherwise, or if no compiler
    is found or it fails: the NLP expanded to SX and run by CasADi's virtual machine, slower (a 4-iteration solve
    near upright: fatrop 14 ms against 3.7 ms compiled, IPOPT 15 ms against 7.0 ms)."""
    nlp, options = _nlp(owner, mpc), _options(owner, mpc)
    name = f"mpc_{owner.name}_{mpc.solver}"
    compiler = find_compiler() if compiled else None
    if compiler is not None:
        try:
            symbolic = ca.nlpsol(name, mpc.solver, nlp, options)
            generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
            generator.add(symbolic.oracle())  # the loader looks for the oracle "nlp" itself too
            for function in symbolic.get_function():
                generator.add(symbolic.get_function(function))
            library = compiled_library(f"{name}_{mpc.intervals}_{mpc.substeps}", generator.dump(), compiler, _C_FLAGS)
            return ca.nlpsol(name, mpc.solver, str(library), options), True
        except (CompilerError, RuntimeError):
            pass  # the virtual machine below: slower, the same solution
    return ca.nlpsol(name, mpc.solver, nlp, {**options, "expand": True}), False
