"""Optimal swing-up by direct transcription with ``casadi.Opti`` and IPOPT: :func:`swing_up` and its result."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from pendulum._validate import limit, real_number
from pendulum.errors import InputError, InputTypeError
from pendulum.model import plant, plant_of
from pendulum.optimal._transcriptions import TRANSCRIPTIONS

__all__ = ["OBJECTIVES", "OptimalTrajectory", "swing_up"]

#: What :func:`swing_up` can minimise: the time, the peak ``|u|`` (an epigraph variable), the integral of u^2.
OBJECTIVES = ("time", "force", "effort")


@dataclass(frozen=True, eq=False)
class OptimalTrajectory:
    """An optimal open-loop manoeuvre, as its transcription defines it.

    Attributes
    ----------
    times : numpy.ndarray, shape (N + 1,)
        The interval boundaries, s.
    states : numpy.ndarray, shape (N + 1, n)
        The states there.
    inputs : numpy.ndarray, shape (N,)
        The input on each interval (constant on it: :meth:`u` is that piecewise-constant function).
    value : float
        The optimal objective (s, N or N^2 s, by ``objective``).
    report : dict
        IPOPT's ``status`` and ``success``, its ``iterations`` and the ``solve_s`` it took.

    Examples
    --------
    >>> best = swing_up(u_max=20.0, x_max=0.5, intervals=40)
    >>> best.states.shape, best.inputs.shape, float(abs(best.u(0.5))) <= 20.0 + 1e-6
    ((41, 4), (40,), True)
    """

    plant: object
    params: object
    objective: str
    transcription: str
    times: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    value: float
    u_max: float
    x_max: float | None
    coordinate: int
    report: dict = field(default_factory=dict)

    @property
    def t_final(self) -> float:
        return float(self.times[-1])

    def u(self, t) -> np.ndarray:
        """The input at times ``t``: the value of the interval each falls in (the last one at and after its end)."""
        index = np.clip(
            np.searchsorted(self.times, np.asarray(t, dtype=float), side="right") - 1, 0, self.inputs.size - 1
        )
        return self.inputs[index]

    def verify(self, *, rtol: float = 1e-10, atol: float = 1e-10, samples: int = 20) -> dict:
        """Re-integrate the input with CVODES (SUNDIALS, adaptive) and compare with the transcription.

        Each interval is integrated from the transcribed state at its start with its constant input, so the
        deviation measures the transcription's own error on that interval (an open-loop replay from the start
        alone would also amplify it by the unstable modes it passes).

        Returns
        -------
        dict
            ``max_state_deviation`` (at the interval ends, over all states), ``max_input_violation``
            (``|u| - u_max``, 0 if within) and ``max_track_violation`` (``|coordinate| - x_max`` on ``samples``
            points of every re-integrated interval, 0 if within or unbounded).
        """
        f = self.plant.dynamics_function
        n = self.plant.n_states
        x, u = ca.MX.sym("x", n), ca.MX.sym("u")
        grid = list(np.linspace(0.0, 1.0, samples + 1)[1:])
        deviation, track = 0.0, 0.0
        p = self.params.vector()
        for k in range(self.inputs.size):
            h = float(self.times[k + 1] - self.times[k])
            ode = {"x": x, "p": u, "ode": h * f(x, u, p)}  # time scaled to [0, 1]
            step = ca.integrator("verify", "cvodes", ode, 0.0, grid, {"abstol": atol, "reltol": rtol})
            path = np.array(step(x0=self.states[k], p=self.inputs[k])["xf"])
            deviation = max(deviation, float(np.abs(path[:, -1] - self.states[k + 1]).max()))
            if self.x_max is not None:
                track = max(track, float(np.abs(path[self.coordinate]).max()) - self.x_max)
        return {
            "max_state_deviation": deviation,
            "max_input_violation": max(0.0, float(np.abs(self.inputs).max()) - self.u_max),
            "max_track_violation": max(0.0, track),
        }


def swing_up(
    *,
    params=None,
    objective: str = "time",
    u_max: float = 20.0,
    x_max: float | None = None,
    coordinate: str | None = None,
    t_final: float | None = None,
    intervals: int = 100,
    transcription: str = "radau",
    start=None,
    target=None,
    t_guess: float = 2.0,
    t_max: float = 20.0,
    initial=None,
) -> OptimalTrajectory:
    """The optimal swing-up (or any rest-to-rest manoeuvre) of a plant under an input and a track limit.

    Parameters
    ----------
    params : Params, optional
        Any plant's parameters (default: the paper's cart-pole, ``pendulum.Params()``).
    objective : {"time", "force", "effort"}
        Minimum time; the least peak ``|u|`` (needs ``t_final``); the least integral of u^2 (needs ``t_final``).
        The problems are not convex: IPOPT returns a local optimum, from a straight-line initial guess.
    u_max : float
        Input limit, ``|u| <= u_max`` (N or N m).
    x_max : float, optional
        Bound ``|coordinate| <= x_max`` at every collocation point (the interval ends for multiple shooting);
        between them the bound holds to the transcription's accuracy (:meth:`OptimalTrajectory.verify`
        measures it).  None: no bound.
    coordinate : str, optional
        The bounded coordinate (default: the plant's first, the cart's x or the arm's phi).
    t_final : float, optional
        A fixed horizon, s; None for a free one (``objective="time"``).
    intervals : int
        Number of intervals N (the input is constant on each).
    transcription : str
        ``"radau"`` or ``"legendre"`` (orthogonal collocation, degree 3) or ``"multiple-shooting"`` (RK4).
    start, target : array_like, optional
        The state at t = 0 (default: the plant's "down" equilibrium, hanging at rest) and at the end (default:
        its upright equilibrium at rest).
    t_guess : float
        The horizon of the initial guess (a straight line from ``start`` to ``target``, u = 0), s.
    t_max : float
        Upper bound of a free horizon, s.
    initial : OptimalTrajectory or Trajectory, optional
        A warm start instead of the straight line: another solution (of a neighbouring problem, say) or a
        simulated swing-up (:func:`pendulum.simulate` under law (9) or :class:`pendulum.EnergyLQR`), of the
        same plant.  Its states and input are interpolated onto the transcription's points, and its length
        is the initial horizon (``t_guess`` is then not used).  The problems are not convex: a good warm start
        can find a better local optimum, or one where the straight line finds none.

    Returns
    -------
    OptimalTrajectory

    Raises
    ------
    InputError
        For an unknown objective or transcription, a bad limit, a missing ``t_final`` that the objective needs,
        or an NLP that IPOPT does not solve (the message gives IPOPT's status).

    Examples
    --------
    The paper's plant from hanging to upright at rest, in least time at ``|u| <= 20`` N on a +-0.5 m track:

    >>> best = swing_up(u_max=20.0, x_max=0.5, intervals=60)
    >>> best.report["success"], round(best.t_final, 1)
    (True, 1.1)
    """
    params = params if params is not None else plant("cartpole").Params()
    owner = plant_of(params)
    if objective not in OBJECTIVES:
        raise InputError(f"objective must be one of {', '.join(map(repr, OBJECTIVES))}, got {objective!r}")
    if transcription not in TRANSCRIPTIONS:
        raise InputError(f"transcription must be one of {', '.join(map(repr, TRANSCRIPTIONS))}, got {transcription!r}")
    u_max = limit("swing_up", "u_max", u_max, unit="N", allow_inf=False)
    if u_max is None:
        raise InputError("swing_up.u_max must be a positive finite limit of the input")
    x_max = limit("swing_up", "x_max", x_max, unit="m", allow_inf=True)
    x_max = None if x_max == math.inf else x_max
    if isinstance(intervals, bool) or not isinstance(intervals, (int, np.integer)) or not 2 <= intervals <= 5000:
        raise InputError(f"intervals must be an integer from 2 to 5000, got {intervals!r}")
    names = owner.state_names[: owner.n_states // 2]
    coordinate = names[0] if coordinate is None else coordinate
    if coordinate not in names:
        raise InputError(
            f"coordinate must be one of the {owner.name!r} plant's coordinates {names}, got {coordinate!r}"
        )
    if objective != "time" and t_final is None:
        raise InputError(f"objective={objective!r} needs a fixed t_final (its optimum over a free horizon is none)")
    if t_final is not None:
        t_final = real_number("swing_up", "t_final", t_final)
        if not t_final > 0:
            raise InputError(f"swing_up.t_final must be positive, got {t_final!r}")
    x0 = owner.check_state(owner.equilibrium("down") if start is None else start, "start")
    xN = owner.check_state(owner.equilibrium(owner.upright) if target is None else target, "target")
    index = owner.state_names.index(coordinate)
    for name, state in (("start", x0), ("target", xN)):
        if x_max is not None and abs(state[index]) > x_max:
            raise InputError(f"{name}: |{coordinate}| = {abs(state[index]):g} is beyond x_max = {x_max:g}")

    opti = ca.Opti()
    horizon = opti.variable() if t_final is None else t_final
    nodes = TRANSCRIPTIONS[transcription].transcribe(
        opti, owner.dynamics_function, owner.n_states, int(intervals), horizon, params.vector()
    )
    opti.subject_to(nodes.X[:, 0] == x0)
    opti.subject_to(nodes.X[:, -1] == xN)
    opti.subject_to(opti.bounded(-u_max, nodes.U, u_max))
    if x_max is not None:
        opti.subject_to(opti.bounded(-x_max, nodes.path[index, :], x_max))
    h = horizon / int(intervals)
    if objective == "time":
        opti.subject_to(opti.bounded(1e-3, horizon, t_max))
        opti.set_initial(horizon, t_guess)
        cost = horizon
    elif objective == "force":
        peak = opti.variable()
        opti.subject_to(opti.bounded(-peak, nodes.U, peak))
        opti.set_initial(peak, u_max)
        cost = peak
    else:
        cost = h * ca.sumsqr(nodes.U)
    opti.minimize(cost)
    if initial is None:
        # the initial guess: a straight line from start to target (at every path point: collocation states too)
        opti.set_initial(nodes.path, (x0[:, None] + (xN - x0)[:, None] * nodes.path_times[None, :]))
    else:
        length, path, inputs = _warm_start(initial, owner, nodes.path_times, int(intervals))
        inputs = np.clip(inputs, -u_max, u_max)
        opti.set_initial(nodes.path, path)
        opti.set_initial(nodes.U, inputs[None, :])
        if objective == "time":
            opti.set_initial(horizon, min(length, t_max))
        elif objective == "force":  # the guess's own peak: a feasible epigraph, not the (loose) bound
            opti.set_initial(peak, max(float(np.abs(inputs).max()), 1e-6))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "max_iter": 3000, "tol": 1e-9})
    started = time.perf_counter()
    try:
        solution = opti.solve()
        success = True
    except RuntimeError:
        solution, success = opti.debug, False
    solve_s = time.perf_counter() - started
    stats = opti.stats()
    report = {"status": stats.get("return_status"), "success": success, "iterations": stats.get("iter_count"),
              "solve_s": solve_s}  # fmt: skip
    if not success:
        raise InputError(
            f"swing_up: IPOPT did not solve the {objective!r} problem ({report['status']} after "
            f"{report['iterations']} iterations); try more intervals, a looser limit or another t_guess"
        )
    T = float(solution.value(horizon)) if t_final is None else t_final
    return OptimalTrajectory(
        plant=owner, params=params, objective=objective, transcription=transcription,
        times=np.linspace(0.0, T, int(intervals) + 1), states=np.array(solution.value(nodes.X)).T,
        inputs=np.atleast_1d(np.array(solution.value(nodes.U), dtype=float)).ravel(), value=float(solution.value(cost)),
        u_max=u_max, x_max=x_max, coordinate=index, report=report,
    )  # fmt: skip


def _warm_start(initial, owner, path_times: np.ndarray, intervals: int) -> tuple[float, np.ndarray, np.ndarray]:
    """The length, the states at ``path_times`` (fractions of it) and the input on each interval of ``initial``."""
    if isinstance(initial, OptimalTrajectory):
        times, states, plant = initial.times, initial.states, initial.plant

        def input_at(t):
            return initial.u(t)
    elif all(hasattr(initial, name) for name in ("t", "states", "u", "params")):  # a simulated Trajectory
        times, states, plant = np.asarray(initial.t), np.asarray(initial.states), plant_of(initial.params)

        def input_at(t):
            return np.interp(t, times, np.nan_to_num(np.asarray(initial.u, dtype=float)))
    else:
        raise InputTypeError(
            f"initial must be an OptimalTrajectory or a pendulum Trajectory, got {type(initial).__name__}"
        )
    if plant is not owner:
        raise InputTypeError(f"initial is a trajectory of the {plant.name!r} plant; this problem is {owner.name!r}'s")
    if not np.isfinite(states).all() or times[-1] <= 0:
        raise InputError("initial: its states must be finite over a positive length of time")
    length = float(times[-1])
    at = path_times * length
    path = np.vstack([np.interp(at, times, states[:, i]) for i in range(owner.n_states)])
    middles = (np.arange(intervals) + 0.5) / intervals * length
    return length, path, np.asarray(input_at(middles), dtype=float)
