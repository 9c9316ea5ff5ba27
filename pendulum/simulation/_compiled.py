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

Memory does not grow with the number of steps: CasADi's ``fold`` keeps every
intermediate state of its loop, so an interval of N steps is a fold of folds
of at most :data:`MAX_FOLD` steps each (plus a remainder).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from pendulum.model import PARAM_NAMES, STATE_NAMES, ClosedLoop
from pendulum.simulation._cache import load_function

__all__ = ["MAX_FOLD", "rk4_compiled", "rk4_graph", "rk4_numpy", "rk4_source"]

#: Longest loop of steps in one CasADi fold; longer intervals nest folds (memory ~ its square root).
MAX_FOLD = 4096

_NX, _NP = len(STATE_NAMES), len(PARAM_NAMES)


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _step(loop: ClosedLoop, plant: tuple[float, ...] | None) -> ca.Function:
    """One classical RK4 step on the augmented state z = [x, gains, params, h].

    With ``plant`` given, the plant parameters are numeric constants instead
    (z = [x, gains, h]): CasADi then folds every parameter-only subexpression
    of the closed loop at generation time.  Used when all runs of a batch share one plant.
    """
    k = loop.n_gains
    z = ca.SX.sym("z", _NX + k + (0 if plant is not None else _NP) + 1)
    x, gains, h = z[:_NX], z[_NX : _NX + k], z[-1]
    params = ca.DM(plant) if plant is not None else z[_NX + k : _NX + k + _NP]
    f = loop.rhs
    k1 = f(x, gains, params)
    k2 = f(x + h / 2 * k1, gains, params)
    k3 = f(x + h / 2 * k2, gains, params)
    k4 = f(x + h * k3, gains, params)
    # gains, params and h ride along unchanged, so the loops need no broadcast copies.
    return ca.Function("rk4_step", [z], [ca.vertcat(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), z[_NX:])])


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


def _name(loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant) -> str:
    return f"pendulum_rk4_{loop.key}_{steps_per_output}x{n_outputs}" + ("" if plant is None else "_plant")


def _plant(plant) -> tuple[float, ...] | None:
    if plant is None:
        return None
    values = tuple(float(v) for v in np.asarray(plant, dtype=float).ravel())
    if len(values) != _NP:
        raise ValueError(f"plant must hold the {_NP} parameters [{', '.join(PARAM_NAMES)}], got {len(values)}")
    return values


def rk4_graph(loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant=None) -> ca.Function:
    """The RK4 integrator ``rk4(x0, gains, params, h) -> X (4, n_outputs)`` as a CasADi Function.

    Built once per configuration and cached.  The loops are CasADi ``fold``
    (steps within an output interval, nested for long intervals) and
    ``mapaccum`` (output intervals).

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

    Returns
    -------
    casadi.Function
        Inputs ``x0`` (4), ``gains`` (k), ``params`` (6), ``h`` (1); output
        ``X`` (4 x n_outputs), column j the state at time ``(j + 1) h steps_per_output``.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> from pendulum.model import closed_loop_of
    >>> F = rk4_graph(closed_loop_of(Unified()), 10, 2)
    >>> X = np.array(F([0.0, 0.0, 0.0, 0.0], Unified().vector(), Params().vector(), 1e-3))
    >>> X.shape, float(abs(X).max())
    ((4, 2), 0.0)
    """
    if steps_per_output < 1 or n_outputs < 1:
        raise ValueError(f"steps_per_output and n_outputs must be >= 1, got {steps_per_output}, {n_outputs}")
    return _graph(loop, int(steps_per_output), int(n_outputs), _plant(plant))


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _graph(loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant: tuple[float, ...] | None) -> ca.Function:
    interval = _repeat(_step(loop, plant), steps_per_output)
    outputs = interval.mapaccum("outputs", n_outputs)
    x0, gains = ca.MX.sym("x0", _NX), ca.MX.sym("gains", loop.n_gains)
    params, h = ca.MX.sym("params", _NP), ca.MX.sym("h")
    Z = outputs(ca.vertcat(x0, gains, h) if plant is not None else ca.vertcat(x0, gains, params, h))
    return ca.Function(
        _name(loop, steps_per_output, n_outputs, plant),
        [x0, gains, params, h],
        [Z[:_NX, :]],
        ["x0", "gains", "params", "h"],
        ["X"],
    )


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _source(loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant: tuple[float, ...] | None) -> str:
    generator = ca.CodeGenerator(f"{_name(loop, steps_per_output, n_outputs, plant)}.c", {"with_header": False})
    generator.add(_graph(loop, steps_per_output, n_outputs, plant))
    return generator.dump()


def rk4_source(loop: ClosedLoop, steps_per_output: int, n_outputs: int, plant=None) -> tuple[str, str]:
    """The C source of :func:`rk4_graph` and the name of its entry point.

    Parameters
    ----------
    loop, steps_per_output, n_outputs, plant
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
    >>> name in source
    True
    """
    plant = _plant(plant)
    rk4_graph(loop, steps_per_output, n_outputs, plant)  # validates the sizes
    return _name(loop, steps_per_output, n_outputs, plant), _source(loop, steps_per_output, n_outputs, plant)


def rk4_compiled(loop: ClosedLoop, steps_per_output: int, n_outputs: int, compiler: str, plant=None) -> ca.Function:
    """The integrator of :func:`rk4_graph` as compiled C, from the verified on-disk cache.

    Parameters
    ----------
    loop, steps_per_output, n_outputs, plant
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
    name, source = rk4_source(loop, steps_per_output, n_outputs, plant)
    return load_function(name, source, compiler)


def rk4_numpy(
    loop: ClosedLoop,
    x0: np.ndarray,
    gains: np.ndarray,
    plants: np.ndarray,
    h: float,
    steps_per_output: int,
    n_outputs: int,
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

    Returns
    -------
    numpy.ndarray, shape (4, n_outputs, B)
        States after each output interval.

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
    batch = x0.shape[1]
    if loop.numpy_rhs is not None:
        g, p = list(gains), list(plants)

        def rhs(state: np.ndarray) -> np.ndarray:
            rows = loop.numpy_rhs(state, g, p)
            return np.stack(np.broadcast_arrays(*rows, np.empty(batch))[:_NX])
    else:
        mapped = loop.rhs.map(batch)
        g, p = np.broadcast_to(gains, (gains.shape[0], batch)), np.broadcast_to(plants, (_NP, batch))

        def rhs(state: np.ndarray) -> np.ndarray:
            return np.asarray(mapped(state, g, p))

    out = np.empty((_NX, n_outputs, batch))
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
