"""Linearisation of the closed loop (eq. (11)): Jacobians, characteristic polynomials, eigenvalues.

The upright (``"up"``, theta = 0) and hanging (``"down"``, theta = pi)
equilibria of law (9) are those of eq. (10).  Their Jacobians and the monic
coefficients of their characteristic polynomials come from the generated code
(general J and beta, any c and x_ref); at any other state the Jacobian comes
from the generated ``jac_f_cl`` and its polynomial from Newton's identities.

Every function takes one controller or a batch of them: a :class:`Unified`,
a sequence of :class:`Unified`, or an array of gains of shape (4,), (6,),
(B, 4) or (B, 6) (columns ordered as :data:`GAIN_NAMES`; with four columns,
``c`` and ``x_ref`` take :class:`Unified`'s defaults, which do not affect the
equilibria).  Results carry a leading batch axis exactly when the input had one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pendulum._validate import finite_array, vector_or_batch
from pendulum.controller import Unified
from pendulum.functions import evaluate, numpy_expressions
from pendulum.params import Params

__all__ = ["EQUILIBRIA", "charpoly", "eigenvalues", "gain_batch", "linearize"]

#: The named equilibria of eq. (10): theta = 0 (up) and theta = pi (down), at rest, x = x_ref.
EQUILIBRIA = ("up", "down")

_DEFAULT_TAIL = Unified().vector()[4:]  # c, x_ref for four-column gain arrays


def gain_batch(controller) -> tuple[np.ndarray, bool]:
    """Gains as a (B, 6) array, and whether the input was a batch.

    Parameters
    ----------
    controller : Unified, sequence of Unified, or array_like
        One controller, a sequence of them, or gains of shape (4,), (6,),
        (B, 4) or (B, 6), columns ordered as :data:`GAIN_NAMES`.  Four columns
        mean ``k1..k4``; ``c`` and ``x_ref`` then take :class:`Unified`'s
        defaults.

    Returns
    -------
    gains : numpy.ndarray, shape (B, 6)
        B = 1 for a single controller.
    batched : bool
        True for a sequence of controllers or a 2-D array.

    Raises
    ------
    ValueError
        If the array has another shape, is empty, or holds NaN or infinite values.

    Examples
    --------
    >>> gains, batched = gain_batch([[2.0, 140.0, 6.0, 60.0]])
    >>> gains, batched
    (array([[  2., 140.,   6.,  60.,   3.,   0.]]), True)
    """
    if isinstance(controller, Unified):
        return controller.vector()[None, :], False
    if isinstance(controller, Sequence) and controller and all(isinstance(c, Unified) for c in controller):
        return np.stack([c.vector() for c in controller]), True
    array = finite_array("gains", controller, "of shape (4,), (6,), (B, 4) or (B, 6)")
    if array.ndim not in (1, 2) or array.shape[-1] not in (4, 6) or array.size == 0:
        raise ValueError(f"gains must have shape (4,), (6,), (B, 4) or (B, 6) with B >= 1, got {array.shape}")
    batched = array.ndim == 2
    array = np.atleast_2d(array)
    if array.shape[1] == 4:
        array = np.hstack([array, np.broadcast_to(_DEFAULT_TAIL, (array.shape[0], 2))])
    return array, batched


def _params(params: Params) -> np.ndarray:
    if not isinstance(params, Params):
        raise ValueError(f"params must be a pendulum.Params, got {type(params).__name__}")
    return params.vector()


def _equilibrium(equilibrium) -> str | np.ndarray:
    if isinstance(equilibrium, str):
        if equilibrium not in EQUILIBRIA:
            raise ValueError(f"equilibrium must be 'up', 'down' or a state array, got {equilibrium!r}")
        return equilibrium
    return vector_or_batch("equilibrium state", equilibrium, 4)


def _coefficient_rows(equilibrium: str, columns: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Monic coefficients (5, B) at ``"up"``/``"down"`` for gains given as (6, B) rows, unvalidated.

    Vectorised numpy evaluation of the generated ``charpoly_up``/``charpoly_down``.
    """
    rows = numpy_expressions(f"charpoly_{equilibrium}")(columns, params, np)[0]
    return np.stack(np.broadcast_arrays(*rows, columns[0])[:5]).astype(float, copy=False)


def _coefficients(equilibrium: str, gains: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Monic coefficients (B, 5) for a (B, 6) gain array (see :func:`_coefficient_rows`)."""
    return _coefficient_rows(equilibrium, np.ascontiguousarray(gains.T), params).T


def linearize(equilibrium, params: Params = Params(), controller=Unified()) -> np.ndarray:
    """Closed-loop Jacobian at an equilibrium or any state, eq. (11) for general J and beta.

    Parameters
    ----------
    equilibrium : {"up", "down"} or array_like, shape (4,) or (B, 4)
        A named equilibrium of eq. (10) or a state ``[x, theta, xdot, thetadot]``.
    params : Params
        The plant.
    controller : Unified, sequence of Unified, or array_like
        See :func:`gain_batch`.

    Returns
    -------
    numpy.ndarray, shape (4, 4) or (B, 4, 4)

    Raises
    ------
    ValueError
        For an unknown equilibrium name, badly shaped or non-finite input, or
        batches of different sizes.

    Examples
    --------
    >>> A = linearize("up")
    >>> A[3].round(3)   # last row of A_1 in eq. (11) at the paper's gains and plant
    array([  -4.  , -240.76,  -12.  , -120.  ])
    """
    where = _equilibrium(equilibrium)
    gains, batched = gain_batch(controller)
    p = _params(params)
    arg = gains if batched else gains[0]
    if isinstance(where, str):
        return evaluate(f"A_{where}", arg, p)[0]
    return evaluate("jac_f_cl", where, arg, p)[0]


def charpoly(equilibrium, params: Params = Params(), controller=Unified()) -> np.ndarray:
    """Monic characteristic polynomial of the closed-loop Jacobian: ``[1, a1, a2, a3, a4]``.

    For ``"up"``/``"down"`` the coefficients are the generated closed forms;
    for a state they come from the generated Jacobian through Newton's
    identities (traces of its powers), vectorised over the batch.

    Parameters
    ----------
    equilibrium : {"up", "down"} or array_like, shape (4,) or (B, 4)
        As for :func:`linearize`.
    params : Params
        The plant.
    controller : Unified, sequence of Unified, or array_like
        See :func:`gain_batch`.

    Returns
    -------
    numpy.ndarray, shape (5,) or (B, 5)
        Highest power first.

    Raises
    ------
    ValueError
        As for :func:`linearize`.

    Examples
    --------
    >>> charpoly("up", Params(beta=0.0))   # the paper's gains and plant
    array([  1.  , 115.2 , 239.16, 117.72,  39.24])
    >>> bool(charpoly("down")[-1] < 0)     # a4 < 0 for k1 > 0: a positive real root
    True
    """
    where = _equilibrium(equilibrium)
    gains, batched = gain_batch(controller)
    p = _params(params)
    if isinstance(where, str):
        coeffs = _coefficients(where, gains, p)
        return coeffs if batched else coeffs[0]
    A = linearize(where, params, gains if batched else gains[0])
    return _newton(A)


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


def eigenvalues(equilibrium, params: Params = Params(), controller=Unified()) -> np.ndarray:
    """Eigenvalues of the closed-loop Jacobian (:func:`linearize`), sorted by real part.

    Parameters
    ----------
    equilibrium : {"up", "down"} or array_like, shape (4,) or (B, 4)
        As for :func:`linearize`.
    params : Params
        The plant.
    controller : Unified, sequence of Unified, or array_like
        See :func:`gain_batch`.

    Returns
    -------
    numpy.ndarray of complex, shape (4,) or (B, 4)
        From ``numpy.linalg.eigvals`` of the generated Jacobian.

    Raises
    ------
    ValueError
        As for :func:`linearize`.

    Examples
    --------
    >>> bool(eigenvalues("up").real.max() < 0), bool(eigenvalues("down").real.max() > 0)
    (True, True)
    """
    eig = np.linalg.eigvals(linearize(equilibrium, params, controller)).astype(complex)
    order = np.argsort(eig.real, axis=-1, kind="stable")
    return np.take_along_axis(eig, order, axis=-1)

