"""The closed loop of any controller, composed in CasADi as ``f(x, u(x))``: the one place it is built.

Every simulator (single runs, the compiled batch, the numpy fallback) and the
state-space wrappers take their right-hand side from :func:`closed_loop_of`.
That composition is also where an optional force limit ``|u| <= u_max`` is
applied, so that what is simulated is the saturated law.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from pendulum.model._controllers import Controller, check_controller, controller_plant
from pendulum.model._functions import casadi_function, function_key, numpy_expressions
from pendulum.model._plant import Plant

__all__ = ["ClosedLoop", "closed_loop_of"]


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """The composed closed loop of one control law (see :func:`closed_loop_of`).

    Attributes
    ----------
    key : str
        Content hash of the law and the force limit: equal laws, equal keys
        (names compiled code and in-process caches).
    rhs : casadi.Function
        ``(state, gains, params) -> state_dot``.
    force : casadi.Function
        ``(state, gains, params) -> u``, the (saturated) force.
    jacobian : casadi.Function
        ``(state, gains, params) -> A``, the state Jacobian of ``rhs`` by
        algorithmic differentiation.
    n_gains : int
        Size of the gain vector.
    numpy_rhs : callable or None
        ``numpy_rhs(state_rows, gain_rows, param_rows)`` on (size, B) rows,
        where the law's numpy expressions were emitted; else None.
    plant : Plant
        The plant the loop closes (the controller's: :func:`pendulum.model.controller_plant`).

    Examples
    --------
    >>> from pendulum import Params, Unified
    >>> loop = closed_loop_of(Unified())
    >>> loop.rhs([0.0, 0.0, 0.0, 0.0], Unified().vector(), Params().vector()).full().ravel().tolist()
    [0.0, 0.0, 0.0, 0.0]
    """

    key: str
    rhs: ca.Function
    force: ca.Function
    jacobian: ca.Function
    n_gains: int
    numpy_rhs: Callable | None
    plant: Plant

    @property
    def n_states(self) -> int:
        return self.plant.n_states

    @property
    def n_params(self) -> int:
        return len(self.plant.parameters)


def closed_loop_of(controller: Controller, u_max: float | None = None) -> ClosedLoop:
    """The closed loop ``f(x, sat(u(x)))`` of a controller, built once per law and force limit.

    Parameters
    ----------
    controller : Controller
        Any controller (its ``law()`` is composed with the dynamics of its plant: the generated ``f`` of the
        cart-pole, the generated ``D(q) qddot = forcing`` of another).
    u_max : float, optional
        Force limit, N: the law's force is clipped to ``[-u_max, u_max]``.
        A non-finite force (NaN or +-inf) is not clipped: it stays what it
        is, so that a law that fails is reported non-finite with or without
        a limit.

    Returns
    -------
    ClosedLoop

    Raises
    ------
    TypeError
        If ``controller`` is not a controller.

    Examples
    --------
    >>> from pendulum import Unified
    >>> loop = closed_loop_of(Unified())
    >>> loop.rhs.name_in(), loop.n_gains
    (['state', 'gains', 'params'], 6)
    """
    controller = check_controller(controller)
    law, emitted, limit = controller.law(), controller.emitted, None if u_max is None else float(u_max)
    owner = controller_plant(controller)
    # by identity first: hashing a casadi.Function costs a microsecond or two
    key = (id(law), emitted, limit, id(owner))
    known = _RECENT.get(key)
    if known is not None and known[0] is law:
        return known[1]
    loop = _compose(law, emitted, limit, owner)
    if len(_RECENT) >= 128:  # bounded, as _compose's cache is
        _RECENT.clear()
    _RECENT[key] = (law, loop)  # (the law kept alive, so that its id is not reused)
    return loop


# The loops last composed, by the identity of the law, its emitted name and the limit (see closed_loop_of).
_RECENT: dict[tuple, tuple[ca.Function, ClosedLoop]] = {}


@lru_cache(maxsize=128)  # bounded: one entry per law and limit
def _compose(law: ca.Function, emitted: str | None, u_max: float | None, owner: Plant) -> ClosedLoop:
    cartpole = owner.name == "cartpole" and owner is _cartpole()
    # the cart-pole's f is the paper pipeline's emitted one (the same numbers as ever); another plant's solves D
    f = casadi_function("f") if cartpole else owner.dynamics_function
    n_gains = law.nnz_in(1)
    state = ca.SX.sym("state", owner.n_states)
    gains = ca.SX.sym("gains", n_gains)
    params = ca.SX.sym("params", len(owner.parameters))
    u = law(state, gains, params)
    if u_max is not None:
        # The limit never hides a failed law: fmin/fmax (C's and CasADi's) turn NaN into a bound, and a
        # force of +-inf is no control either, so a non-finite u passes through unclipped (and the state
        # it drives is reported non-finite).  if_else of SX is evaluated as c ? a : 0 + !c ? b : 0, so the
        # branch not taken, NaN or not, does not leak into the result.
        u = ca.if_else(ca.fabs(u) < ca.inf, ca.fmin(ca.fmax(u, -u_max), u_max), u)
    state_dot = ca.cse(f(state, u, params))
    names = (["state", "gains", "params"],)
    # a C identifier fragment: it names compiled code
    key = function_key(law) + ("" if u_max is None else "s" + hashlib.sha256(repr(u_max).encode()).hexdigest()[:8])
    if not cartpole:  # the plant's dynamics are part of the compiled code
        key += "p" + function_key(f)
    rhs = ca.Function(f"closed_loop_{law.name()}", [state, gains, params], [state_dot], *names, ["state_dot"])
    force = ca.Function(f"force_{law.name()}", [state, gains, params], [u], *names, ["u"])
    jacobian = ca.Function(
        f"jacobian_{law.name()}", [state, gains, params], [ca.jacobian(state_dot, state)], *names, ["A"]
    )
    numpy_rhs = _numpy_rhs(emitted, u_max) if emitted is not None and cartpole else None
    return ClosedLoop(
        key=key, rhs=rhs, force=force, jacobian=jacobian, n_gains=n_gains, numpy_rhs=numpy_rhs, plant=owner
    )  # fmt: skip


def _cartpole() -> Plant:
    from pendulum.model._plants import plant

    return plant("cartpole")


def _numpy_rhs(emitted: str, u_max: float | None) -> Callable:
    """The same composition over the generated numpy expressions, for the no-compiler batch path."""
    law, plant = numpy_expressions(f"u_{emitted}"), numpy_expressions("f")

    def rhs(state, gains, params):
        (u,) = law(state, gains, params)[0]
        if u_max is not None:  # a non-finite u passes through unclipped, as in _compose
            u = np.where(np.isfinite(u), np.clip(u, -u_max, u_max), u)
        return plant(state, [u], params)[0]

    return rhs
