"""Linearisation of the closed loop (eq. (11)): Jacobians, characteristic polynomials, eigenvalues.

At the named equilibria of a controller whose analysis derive/ emitted
(for law (9): ``"up"``, theta = 0, and ``"down"``, theta = pi, at rest at
``x_ref``, eq. (10)) the Jacobians and the monic coefficients of their
characteristic polynomials are the generated closed forms (general J and
beta).  At any other state, and for any controller, the Jacobian is the
algorithmic derivative of the composed closed loop, and its polynomial comes
from Newton's identities.

Every function takes ``params`` and ``controller`` by keyword, and an optional
``gains`` batch (B, j): the first j gains of each run, the rest from
``controller`` (:func:`pendulum.model.gain_rows`).  Results carry a leading
batch axis exactly when a batch was given (in ``gains`` or in the state).
A controller written for another plant (its ``plant`` member, e.g.
:class:`pendulum.FurutaUnified`) takes that plant's parameters and state.
"""

from __future__ import annotations

import numpy as np

from pendulum._validate import vector_or_batch
from pendulum.errors import InputError
from pendulum.model import (
    Controller,
    Params,
    Unified,
    check_controller,
    check_params,
    check_plants_match,
    closed_loop_of,
    controller_plant,
    evaluate,
    evaluate_function,
    gain_rows,
    numpy_expressions,
)

__all__ = ["EQUILIBRIA", "charpoly", "checked", "eigenvalues", "emitted_name", "linearize"]

#: The named equilibria of law (9), eq. (10): theta = 0 (up) and theta = pi (down), at rest, x = x_ref.
EQUILIBRIA = ("up", "down")


def checked(params, controller) -> tuple:
    """``(params, controller)`` checked: a cart-pole controller takes a :class:`Params`, and a controller written
    for another plant that plant's parameters (a TypeError names both plants otherwise)."""
    owner = getattr(controller, "plant", None)
    if owner is None or getattr(owner, "name", None) == "cartpole":
        return check_params(params), check_controller(controller)  # the paper's plant: as it always was
    controller = check_controller(controller)
    check_plants_match(controller, params)
    return params, controller


def emitted_name(controller: Controller, what: str) -> str:
    """The name of the controller's emitted analysis, or ValueError saying ``what`` does not apply to it."""
    if controller.emitted is None:
        raise InputError(
            f"{what} needs the closed-form linearisation that derive/ emits for its controllers; "
            f"controller {controller.name!r} has none (linearize or eigenvalues at a state array "
            "work for any controller)"
        )
    return controller.emitted


def _equilibrium(equilibrium, controller: Controller) -> str | np.ndarray:
    if isinstance(equilibrium, str):
        if equilibrium not in EQUILIBRIA:
            raise InputError(f"equilibrium must be 'up', 'down' or a state array, got {equilibrium!r}")
        return equilibrium
    return vector_or_batch("equilibrium state", equilibrium, controller_plant(controller).n_states)


def _finite(values: np.ndarray, what: str) -> np.ndarray:
    """``values`` if finite, else ValueError: a gain or parameter too large for float64 overflowed."""
    if not np.all(np.isfinite(values)):
        raise InputError(
            f"{what} overflows at these gains and plant (a value too large for float64); "
            "use gains and parameters of a physical design"
        )
    return values


def coefficient_rows(emitted: str, equilibrium: str, columns: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Monic coefficients (n + 1, B) at a named equilibrium for gains given as (k, B) rows, unvalidated.

    Vectorised numpy evaluation of the generated ``charpoly_<emitted>_<equilibrium>``.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is checked by the callers that must be finite
        rows = numpy_expressions(f"charpoly_{emitted}_{equilibrium}")(columns, params)[0]
    return np.stack(np.broadcast_arrays(*rows, columns[0])[:-1]).astype(float, copy=False)


def linearize(equilibrium, *, params: Params = Params(), controller: Controller = Unified(), gains=None) -> np.ndarray:
    """Closed-loop Jacobian at an equilibrium or any state, eq. (11) for general J and beta.

    Parameters
    ----------
    equilibrium : {"up", "down"} or array_like, shape (4,) or (B, 4)
        A named equilibrium of eq. (10) (controllers with an emitted analysis)
        or a state ``[x, theta, xdot, thetadot]`` (any controller).
    params : Params
        The plant.
    controller : Controller
        The law and its gains (default: the paper's law (9)).
    gains : array_like, shape (j,) or (B, j), optional
        A batch of gains (see :func:`pendulum.model.gain_rows`).

    Returns
    -------
    numpy.ndarray, shape (4, 4) or (B, 4, 4)

    Raises
    ------
    TypeError
        If ``params`` or ``controller`` has the wrong type.
    ValueError
        For an unknown equilibrium name, a named equilibrium of a controller
        without an emitted analysis, badly shaped or non-finite input,
        batches of different sizes, or a Jacobian that overflows.

    Examples
    --------
    >>> A = linearize("up")
    >>> A[3].round(3)   # last row of A_1 in eq. (11) at the paper's gains and plant
    array([  -4.  , -240.76,  -12.  , -120.  ])
    """
    params, controller = checked(params, controller)
    where = _equilibrium(equilibrium, controller)
    rows, batched = gain_rows(controller, gains)
    arg = rows if batched else rows[0]
    if isinstance(where, str):
        A = evaluate(f"A_{emitted_name(controller, 'a named equilibrium')}_{where}", arg, params.vector())[0]
    else:
        A = evaluate_function(closed_loop_of(controller).jacobian, where, arg, params.vector())[0]
    return _finite(A, "the closed-loop Jacobian")


def charpoly(equilibrium, *, params: Params = Params(), controller: Controller = Unified(), gains=None) -> np.ndarray:
    """Monic characteristic polynomial of the closed-loop Jacobian: ``[1, a1, a2, a3, a4]``.

    For ``"up"``/``"down"`` the coefficients are the generated closed forms;
    for a state they come from the Jacobian through Newton's identities
    (traces of its powers), vectorised over the batch.

    Parameters
    ----------
    equilibrium : {"up", "down"} or array_like, shape (4,) or (B, 4)
        As for :func:`linearize`.
    params : Params
        The plant.
    controller : Controller
        The law and its gains.
    gains : array_like, shape (j,) or (B, j), optional
        A batch of gains.

    Returns
    -------
    numpy.ndarray, shape (5,) or (B, 5)
        Highest power first.

    Raises
    ------
    TypeError, ValueError
        As for :func:`linearize`.

    Examples
    --------
    >>> charpoly("up", params=Params(beta=0.0))   # the paper's gains and plant
    array([  1.  , 115.2 , 239.16, 117.72,  39.24])
    >>> bool(charpoly("down")[-1] < 0)     # a4 < 0 for k1 > 0: a positive real root
    True
    """
    params, controller = checked(params, controller)
    where = _equilibrium(equilibrium, controller)
    rows, batched = gain_rows(controller, gains)
    if isinstance(where, str):
        name = emitted_name(controller, "a named equilibrium")
        coeffs = _finite(
            coefficient_rows(name, where, np.ascontiguousarray(rows.T), params.vector()).T,
            "the characteristic polynomial",
        )
        return coeffs if batched else coeffs[0]
    return _newton(linearize(where, params=params, controller=controller, gains=rows if batched else None))


def _newton(A: np.ndarray) -> np.ndarray:
    """Monic characteristic coefficients of a (..., n, n) stack from traces of powers."""
    n = A.shape[-1]
    power = A
    traces = []
    for _ in range(n):
        traces.append(np.trace(power, axis1=-2, axis2=-1))
        power = power @ A
    e = [np.ones_like(traces[0])]  # elementary symmetric functions of the eigenvalues
    for k in range(1, n + 1):
        e.append(sum((-1) ** (i - 1) * e[k - i] * traces[i - 1] for i in range(1, k + 1)) / k)
    return np.stack([(-1) ** k * e[k] for k in range(n + 1)], axis=-1)


def eigenvalues(
    equilibrium, *, params: Params = Params(), controller: Controller = Unified(), gains=None
) -> np.ndarray:
    """Eigenvalues of the closed-loop Jacobian (:func:`linearize`), sorted by real part.

    Parameters
    ----------
    equilibrium : {"up", "down"} or array_like, shape (4,) or (B, 4)
        As for :func:`linearize`.
    params : Params
        The plant.
    controller : Controller
        The law and its gains.
    gains : array_like, shape (j,) or (B, j), optional
        A batch of gains.

    Returns
    -------
    numpy.ndarray of complex, shape (4,) or (B, 4)
        From ``numpy.linalg.eigvals`` of the Jacobian.

    Raises
    ------
    TypeError, ValueError
        As for :func:`linearize`.

    Examples
    --------
    >>> bool(eigenvalues("up").real.max() < 0), bool(eigenvalues("down").real.max() > 0)
    (True, True)
    """
    eig = np.linalg.eigvals(linearize(equilibrium, params=params, controller=controller, gains=gains)).astype(complex)
    order = np.argsort(eig.real, axis=-1, kind="stable")
    return np.take_along_axis(eig, order, axis=-1)
