"""Fixed-step RK4 integrators of any closed loop, as CasADi graphs and as compiled C.

One integrator is built per configuration (closed loop, steps per output,
outputs, optionally a shared plant): ``rk4(x0, gains, params, h) -> X`` takes
``n_outputs`` output intervals of ``steps_per_output`` classical Runge-Kutta
steps of size ``h`` each on the composed closed loop
(:func:`pendulum.model.closed_loop_of`), and returns the states at the end of
every output interval as a (4, n_outputs) matrix.

:func:`rk4_graph` is the CasADi Function itself (evaluated by CasADi's
virtual machine; used by ``simulate(method="rk4")``).  :func:`rk4_compiled`
is the same Function turned into C by CasADi's code generator and loaded from
the content-addressed cache of :mod:`pendulum.simulation._cache`.
:func:`rk4_numpy` is the numpy-vectorised RK4 used where no compiler exists.

With ``track=True`` the integrator also stops each run at the edge of a
track ``|x| <= x_max``: after every step, a run not yet off the track whose
new ``|x|`` exceeds ``x_max`` is frozen (its state no longer advances) and
the step is recorded; :func:`track_events` then locates the crossing inside
that step by cubic Hermite interpolation.  The steps themselves are the same
expressions, so a run that stays on the track gives the untracked result bit
for bit.

Memory does not grow with the number of steps: CasADi's ``fold`` keeps every
intermediate state of its loop, so an interval of N steps is a fold of folds
of at most :data:`MAX_FOLD` steps each (plus a remainder).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from pendulum.errors import InputError
from pendulum.model import ClosedLoop, evaluate_function
from pendulum.simulation._cache import load_function
from pendulum.simulation._events import first_crossing

__all__ = ["MAX_FOLD", "rk4_compiled", "rk4_graph", "rk4_numpy", "rk4_source", "track_events"]

#: Longest loop of steps in one CasADi fold; longer intervals nest folds (memory ~ its square root).
MAX_FOLD = 4096


def _sizes(loop: ClosedLoop) -> tuple[int, int, int, int]:
    """The sizes of the state and the params of a loop's plant, the index of its track coordinate, and the size of
    the event record of a tracked run: [off (0 or 1), steps taken on the track, the state before the crossing step].
    """
    nx = loop.n_states
    return nx, loop.n_params, loop.plant.roles.track, 2 + nx


def _rk4_update(f, x, gains, params, h):
    """The classical RK4 step of f from x (the same expressions for the plain and the tracked steps)."""
    k1 = f(x, gains, params)
    k2 = f(x + h / 2 * k1, gains, params)
    k3 = f(x + h / 2 * k2, gains, params)
    k4 = f(x + h * k3, gains, params)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _step(loop: ClosedLoop, plant: tuple[float, ...] | None) -> ca.Function:
    """One classical RK4 step on the augmented state z = [x, gains, params, h].

    With ``plant`` given, the plant parameters are numeric constants instead
    (z = [x, gains, h]): CasADi then folds every parameter-only subexpression
    of the closed loop at generation time.  Used when all runs of a batch share one plant.
    """
    k, (nx, n_params, _, _) = loop.n_gains, _sizes(loop)
    z = ca.SX.sym("z", nx + k + (0 if plant is not None else n_params) + 1)
    x, gains, h = z[:nx], z[nx : nx + k], z[-1]
    params = ca.DM(plant) if plant is not None else z[nx + k : nx + k + n_params]
    # gains, params and h ride along unchanged, so the loops need no broadcast copies.
    return ca.Function("rk4_step", [z], [ca.vertcat(_rk4_update(loop.rhs, x, gains, params, h), z[nx:])])


@lru_cache(maxsize=128)  # bounded, as _step
def _tracked_step(loop: ClosedLoop, plant: tuple[float, ...] | None) -> ca.Function:
    """One RK4 step on z = [x, gains, params, h, x_max, off, steps, x_prev] that stops at the track's edge.

    A run with ``off`` = 0 whose new ``|x|`` exceeds ``x_max`` gets ``off`` = 1 and keeps, in ``x``, the
    state after its crossing step and, in ``x_prev``, the state before it; ``steps`` counts the steps taken
    before it.  From then on its state is frozen.
    """
    nx, n_params, ix, ne = _sizes(loop)
    k, n_p = loop.n_gains, 0 if plant is not None else n_params
    z = ca.SX.sym("z", nx + k + n_p + 2 + ne)
    x, gains, h = z[:nx], z[nx : nx + k], z[nx + k + n_p]
    params = ca.DM(plant) if plant is not None else z[nx + k : nx + k + n_params]
    x_max, off, steps, x_prev = z[nx + k + n_p + 1], z[-ne], z[-ne + 1], z[-nx:]
    x_new = _rk4_update(loop.rhs, x, gains, params, h)
    leave = ca.logic_and(off == 0, ca.fabs(x_new[ix]) > x_max)
    now_off = ca.logic_or(off, leave)
    return ca.Function(
        "rk4_tracked_step",
        [z],
        [
            ca.vertcat(
                ca.if_else(off, x, x_new),
                z[nx : nx + k + n_p + 2],
                now_off,
                steps + (1 - now_off),
                ca.if_else(leave, x, x_prev),
            )
        ],
    )


def _repeat(step: ca.Function, n: int) -> ca.Function:
    """``step`` applied n times, as folds nested so that no fold is longer than :data:`MAX_FOLD`."""
    if n <= MAX_FOLD:
        return step.fold(n)
    inner = step.fold(MAX_FOLD)
    outer = _repeat(inner, n // MAX_FOLD)
    rest = n % MAX_FOLD
    if rest == 0:
        return outer
    tail = step.fold(rest)
    z = ca.MX.sym("z", step.size1_in(0))
    return ca.Function(f"repeat_{n}", [z], [tail(outer(z))])


def _name(loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant, track: bool = False) -> str:
    kind = "rk4_track" if track else "rk4"
    return f"pendulum_{kind}_{loop.key}_{steps_per_output}x{n_outputs}" + ("" if plant is None else "_plant")


def _plant(loop: ClosedLoop, plant) -> tuple[float, ...] | None:
    if plant is None:
        return None
    values = tuple(float(v) for v in np.asarray(plant, dtype=float).ravel())
    names = [p.name for p in loop.plant.parameters]
    if len(values) != len(names):
        raise InputError(f"plant must hold the {len(names)} parameters [{', '.join(names)}], got {len(values)}")
    return values


def rk4_graph(
    loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant=None, *, track: bool = False
) -> ca.Function:
    """The RK4 integrator ``rk4(x0, gains, params, h) -> X (4, n_outputs)`` as a CasADi Function.

    Built once per configuration and cached.  The loops are CasADi ``fold``
    (steps within an output interval, nested for long intervals) and
    ``mapaccum`` (output intervals).  With ``track=True`` it is
    ``rk4(x0, gains, params, h, x_max) -> (X, E)``: a run stops at the first
    step after which ``|x| > x_max`` (its later columns of ``X`` repeat the
    state after that step), and ``E`` (6) records ``[off, steps, x_prev]``:
    1 if it left the track, the number of steps taken before the crossing
    step (all steps if none), and the state before the crossing step; give
    ``E`` and ``X[:, -1]`` to :func:`track_events`.

    Parameters
    ----------
    loop : ClosedLoop
        The composed closed loop (:func:`pendulum.model.closed_loop_of`).
    steps_per_output : int
        RK4 steps of size ``h`` between two outputs (>= 1).
    n_outputs : int
        Number of output intervals (>= 1); the states after each are returned.
    plant : array_like of 6 floats, optional
        If given, these plant parameters ``[M, m, l, g, beta, J]`` are built
        into the Function as constants and its ``params`` input is ignored.
    track : bool
        Whether the Function stops runs at the track's edge (input
        ``x_max``, output ``E``); the steps are the same expressions either way.

    Returns
    -------
    casadi.Function
        Inputs ``x0`` (4), ``gains`` (k), ``params`` (6), ``h`` (1) (and
        ``x_max`` (1)); output ``X`` (4 x n_outputs), column j the state at
        time ``(j + 1) h steps_per_output`` (and ``E`` (6)).

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> from pendulum.model import closed_loop_of
    >>> F = rk4_graph(closed_loop_of(Unified()), 10, 2)
    >>> X = np.array(F([0.0, 0.0, 0.0, 0.0], Unified().vector(), Params().vector(), 1e-3))
    >>> X.shape, float(abs(X).max())
    ((4, 2), 0.0)

    Tracked, on a track of half-length 0.5 m (case 1 leaves it during its first 0.3 s):

    >>> G = rk4_graph(closed_loop_of(Unified()), 100, 3, track=True)
    >>> X, E = G([0.01, np.pi, 0.0, 0.0], Unified().vector(), Params().vector(), 1e-3, 0.5)
    >>> np.array(E).ravel()[:2].tolist()
    [1.0, 257.0]
    """
    if steps_per_output < 1 or n_outputs < 1:
        raise InputError(f"steps_per_output and n_outputs must be >= 1, got {steps_per_output}, {n_outputs}")
    return _graph(loop, int(steps_per_output), int(n_outputs), _plant(loop, plant), bool(track))


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _graph(
    loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant: tuple[float, ...] | None, track: bool = False
) -> ca.Function:
    nx, n_params, _, ne = _sizes(loop)
    step = _tracked_step(loop, plant) if track else _step(loop, plant)
    interval = _repeat(step, steps_per_output)
    outputs = interval.mapaccum("outputs", n_outputs)
    x0, gains = ca.MX.sym("x0", nx), ca.MX.sym("gains", loop.n_gains)
    params, h, x_max = ca.MX.sym("params", n_params), ca.MX.sym("h"), ca.MX.sym("x_max")
    start = [x0, gains] + ([] if plant is not None else [params]) + [h]
    if not track:
        Z = outputs(ca.vertcat(*start))
        return ca.Function(
            _name(loop, steps_per_output, n_outputs, plant),
            [x0, gains, params, h],
            [Z[:nx, :]],
            ["x0", "gains", "params", "h"],
            ["X"],
        )
    Z = outputs(ca.vertcat(*start, x_max, ca.DM.zeros(ne)))
    return ca.Function(
        _name(loop, steps_per_output, n_outputs, plant, track=True),
        [x0, gains, params, h, x_max],
        [Z[:nx, :], Z[-ne:, -1]],
        ["x0", "gains", "params", "h", "x_max"],
        ["X", "E"],
    )


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _source(
    loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant: tuple[float, ...] | None, track: bool = False
) -> str:
    name = _name(loop, steps_per_output, n_outputs, plant, track)
    generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    generator.add(_graph(loop, steps_per_output, n_outputs, plant, track))
    return generator.dump()


def rk4_source(
    loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant=None, *, track: bool = False
) -> tuple[str, str]:
    """The C source of :func:`rk4_graph` and the name of its entry point.

    Parameters
    ----------
    loop, steps_per_output, n_outputs, plant, track
        As for :func:`rk4_graph`.

    Returns
    -------
    tuple of (str, str)
        The Function's name and the generated C.

    Examples
    --------
    >>> from pendulum import Unified
    >>> from pendulum.model import closed_loop_of
    >>> name, source = rk4_source(closed_loop_of(Unified()), 10, 2)
    >>> print(next(line for line in source.splitlines() if line.startswith(f"/* {name}:")))  # doctest: +ELLIPSIS
    /* pendulum_rk4_..._10x2:(x0[4],gains[6],params[6],h)->(X[4x2]) */
    """
    plant, track = _plant(loop, plant), bool(track)
    rk4_graph(loop, steps_per_output, n_outputs, plant, track=track)  # validates the sizes
    return (
        _name(loop, steps_per_output, n_outputs, plant, track),
        _source(loop, steps_per_output, n_outputs, plant, track),
    )


def rk4_compiled(
    loop: ClosedLoop, steps_per_output: int, n_outputs: int, compiler: str, plant=None, *, track: bool = False
) -> ca.Function:
    """The integrator of :func:`rk4_graph` as compiled C, from the verified on-disk cache.

    Parameters
    ----------
    loop, steps_per_output, n_outputs, plant, track
        As for :func:`rk4_graph`.
    compiler : str
        Path of the C compiler (see :func:`pendulum.simulation.find_compiler`).

    Returns
    -------
    casadi.Function
        Same inputs and outputs as :func:`rk4_graph`; map it over a batch.

    Raises
    ------
    CompilerError
        If the compiler fails.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> from pendulum.model import closed_loop_of
    >>> from pendulum.simulation import find_compiler
    >>> loop = closed_loop_of(Unified())
    >>> F = rk4_compiled(loop, 10, 2, find_compiler())
    >>> args = ([0.01, np.pi, 0.0, 0.0], Unified().vector(), Params().vector(), 1e-3)
    >>> bool(np.allclose(np.array(F(*args)), np.array(rk4_graph(loop, 10, 2)(*args)), rtol=0, atol=1e-14))
    True
    """
    name, source = rk4_source(loop, steps_per_output, n_outputs, plant, track=track)
    return load_function(name, source, compiler)


def _numpy_rhs(loop: ClosedLoop, gains: np.ndarray, plants: np.ndarray, batch: int):
    """The closed loop's right-hand side on (4, B) states, by its numpy expressions or a mapped CasADi Function."""
    if loop.numpy_rhs is not None:
        g, p = list(gains), list(plants)

        def rhs(state: np.ndarray) -> np.ndarray:
            rows = loop.numpy_rhs(state, g, p)
            return np.stack(np.broadcast_arrays(*rows, np.empty(batch))[: loop.n_states])

        return rhs
    mapped = loop.rhs.map(batch)
    g, p = np.broadcast_to(gains, (gains.shape[0], batch)), np.broadcast_to(plants, (loop.n_params, batch))

    def rhs(state: np.ndarray) -> np.ndarray:
        return np.asarray(mapped(state, g, p))

    return rhs


def _output_view(out: np.ndarray | None, n_outputs: int, batch: int, nx: int) -> np.ndarray:
    """A (n, n_outputs, B) array for the states: a new one, or the transposed view of a (B, n_outputs, n) ``out``."""
    if out is None:
        return np.empty((nx, n_outputs, batch))
    if out.shape != (batch, n_outputs, nx):
        raise InputError(f"out must have shape {(batch, n_outputs, nx)}, got {out.shape}")
    return out.transpose(2, 1, 0)


def _rk4_numpy_tracked(
    loop: ClosedLoop,
    x0: np.ndarray,
    gains: np.ndarray,
    plants: np.ndarray,
    h: float,
    steps_per_output: int,
    n_outputs: int,
    x_max: float,
    out: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`rk4_numpy` on a track, as the tracked :func:`rk4_graph`: (4, n_outputs, B) and the (B, 6) events."""
    rhs = _numpy_rhs(loop, gains, plants, x0.shape[1])
    batch = x0.shape[1]
    out = _output_view(out, n_outputs, batch, loop.n_states)
    state = np.array(x0, dtype=float)
    nx, _, ix, _ = _sizes(loop)
    off, steps, before = np.zeros(batch, dtype=bool), np.zeros(batch), np.zeros((nx, batch))
    with np.errstate(all="ignore"):
        for j in range(n_outputs):
            for _ in range(steps_per_output):
                k1 = rhs(state)
                k2 = rhs(state + h / 2 * k1)
                k3 = rhs(state + h / 2 * k2)
                k4 = rhs(state + h * k3)
                new = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
                leave = ~off & (np.abs(new[ix]) > x_max)
                before[:, leave] = state[:, leave]
                state = np.where(off, state, new)
                off |= leave
                steps += ~off
            out[:, j, :] = state
    return out, np.column_stack([off.astype(float), steps, before.T])


def rk4_numpy(
    loop: ClosedLoop,
    x0: np.ndarray,
    gains: np.ndarray,
    plants: np.ndarray,
    h: float,
    steps_per_output: int,
    n_outputs: int,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """The same RK4 integration, vectorised with numpy over the batch (no compiler needed).

    Uses the closed loop's numpy expressions where the law has them; a user's
    CasADi law is evaluated by CasADi's virtual machine, mapped over the batch.

    Parameters
    ----------
    loop : ClosedLoop
        The composed closed loop.
    x0 : numpy.ndarray, shape (4, B)
        Initial states, one column per run.
    gains : numpy.ndarray, shape (k, B) or (k, 1)
        Per-run or shared gains.
    plants : numpy.ndarray, shape (6, B) or (6, 1)
        Per-run or shared plant parameters ``[M, m, l, g, beta, J]``.
    h : float
        Step, s.
    steps_per_output, n_outputs : int
        As for :func:`rk4_graph`.
    out : numpy.ndarray, shape (B, n_outputs, 4), optional
        Where to write the states (a batch's trajectory array), so that
        they are held once, not also in a (4, n_outputs, B) copy.

    Returns
    -------
    numpy.ndarray, shape (4, n_outputs, B)
        States after each output interval (a transposed view of ``out``
        where given).

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> from pendulum.model import closed_loop_of
    >>> loop = closed_loop_of(Unified())
    >>> X = rk4_numpy(loop, np.zeros((4, 3)), Unified().vector()[:, None], Params().vector()[:, None], 1e-3, 5, 2)
    >>> X.shape
    (4, 2, 3)
    """
    rhs = _numpy_rhs(loop, gains, plants, x0.shape[1])
    batch = x0.shape[1]
    out = _output_view(out, n_outputs, batch, loop.n_states)
    state = np.array(x0, dtype=float)
    with np.errstate(all="ignore"):  # divergent runs overflow to inf/NaN; they are flagged by the caller
        for j in range(n_outputs):
            for _ in range(steps_per_output):
                k1 = rhs(state)
                k2 = rhs(state + h / 2 * k1)
                k3 = rhs(state + h / 2 * k2)
                k4 = rhs(state + h * k3)
                state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            out[:, j, :] = state
    return out


def track_events(
    loop: ClosedLoop,
    events: np.ndarray,
    after: np.ndarray,
    gains: np.ndarray,
    plants: np.ndarray,
    h: float,
    x_max: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Where tracked RK4 runs left the track: the time and state of each crossing of ``|x| = x_max``.

    The crossing step of a run goes from ``x_prev`` (time ``steps * h``) to
    ``after`` (one step later).  On it, every state component is the cubic
    Hermite interpolant of its values and derivatives (the closed loop's
    right-hand side) at both ends, on which the one locator of the methods
    outside the compiled driver (:func:`pendulum.simulation._events.first_crossing`:
    8 samples, then the Illinois method) finds the crossing of the edge.  The
    interpolant's error, O(h^4) in the state, is of
    the order of RK4's own.

    Parameters
    ----------
    loop : ClosedLoop
        The closed loop that was integrated.
    events : numpy.ndarray, shape (B, 6)
        The ``E`` output of the tracked :func:`rk4_graph` per run: ``[off, steps, x_prev]``.
    after : numpy.ndarray, shape (B, 4)
        The last state of each run (the state after the crossing step for a run that left the track).
    gains : numpy.ndarray, shape (B, k) or (1, k)
        The gains of the runs.
    plants : numpy.ndarray, shape (B, 6) or (1, 6)
        The plant parameters of the runs.
    h : float
        The RK4 step, s.
    x_max : float
        The track's half-length, m.

    Returns
    -------
    t_off : numpy.ndarray, shape (B,)
        The time each run reached the edge, s (NaN for runs that stayed on the track).
    state : numpy.ndarray, shape (B, 4)
        The state there, ``|x| = x_max`` to rounding (NaN for runs that stayed on the track).

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> from pendulum.model import closed_loop_of
    >>> loop = closed_loop_of(Unified())
    >>> X, E = rk4_graph(loop, 300, 1, track=True)([0.01, np.pi, 0, 0], Unified().vector(), Params().vector(),
    ...                                            1e-3, 0.5)
    >>> t_off, state = track_events(loop, np.array(E).T, np.array(X).T, Unified().vector()[None],
    ...                             Params().vector()[None], 1e-3, 0.5)
    >>> round(float(t_off[0]), 5), round(float(state[0, 0]), 12)
    (0.25736, 0.5)
    """
    events, after = np.asarray(events, dtype=float), np.asarray(after, dtype=float)
    nx, _, ix, _ = _sizes(loop)
    t_off, state = np.full(events.shape[0], np.nan), np.full((events.shape[0], nx), np.nan)
    off = np.flatnonzero(events[:, 0] == 1)
    if off.size == 0:
        return t_off, state
    before, end = events[off, 2:], after[off]
    rows = [np.broadcast_to(r, (events.shape[0], r.shape[1]))[off] for r in (gains, plants)]
    (slopes,) = evaluate_function(loop.rhs, np.concatenate([before, end]), *(np.concatenate([r, r]) for r in rows))
    slopes = slopes.reshape(2 * off.size, nx) * h  # derivatives in the step's unit time theta

    d0, d1 = slopes[: off.size], slopes[off.size :]

    def hermite(theta: np.ndarray, i) -> np.ndarray:
        """The interpolant of component(s) i at theta, broadcast: (n, m) thetas and one i, or (n, 1) and all."""
        t2, t3 = theta * theta, theta * theta * theta
        h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + theta, 3 * t2 - 2 * t3, t3 - t2
        column = (lambda a: a[:, i, None]) if isinstance(i, int) else (lambda a: a)
        return h00 * column(before) + h10 * column(d0) + h01 * column(end) + h11 * column(d1)

    for j, run in enumerate(off):  # the one locator of the methods outside the compiled driver, on the interpolant
        if abs(before[j, ix]) > x_max:  # the run started off the track: the event is at t = 0
            t_off[run], state[run] = events[run, 1] * h, before[j]
            continue
        found = first_crossing(lambda theta, j=j: hermite(np.array([[theta]]), slice(None))[j], before[j], end[j],
                               x_max, ix)  # fmt: skip
        theta, at = found if found is not None else (1.0, end[j])  # (the crossing step ends off the track)
        t_off[run], state[run] = (events[run, 1] + theta) * h, at
    return t_off, state
