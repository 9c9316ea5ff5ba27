"""The generated CasADi Functions: built once, cached, and evaluated on numpy arrays."""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from pendulum.generated import functions as _generated

__all__ = ["FUNCTION_NAMES", "casadi_function", "evaluate", "numpy_expressions"]

FUNCTION_NAMES: tuple[str, ...] = _generated.FUNCTIONS


def _known(name: str) -> str:
    if name not in FUNCTION_NAMES:
        raise KeyError(f"no generated Function {name!r}; known: {', '.join(FUNCTION_NAMES)}")
    return name


@cache
def casadi_function(name: str) -> ca.Function:
    """The generated CasADi Function ``name``, built on first use and then reused.

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES` (e.g. ``"f_cl"``, ``"A_up"``).

    Returns
    -------
    casadi.Function
        With named inputs and outputs; see ``generated/functions.py`` for the
        argument orders.

    Raises
    ------
    KeyError
        If no generated Function has that name.

    Examples
    --------
    >>> f = casadi_function("f_cl")
    >>> f.name_in(), f.name_out()
    (['state', 'gains', 'params'], ['state_dot'])
    """
    return getattr(_generated, _known(name))()


@cache
def _mapped(name: str, batch: int) -> ca.Function:
    return casadi_function(name).map(batch)


def evaluate(name: str, *args: np.ndarray) -> tuple[np.ndarray, ...]:
    """Evaluate a generated Function on numpy inputs, one point or a batch.

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES`.
    *args : array_like
        The Function's inputs in its order (see ``generated/functions.py``),
        each a vector of the input's size or a (B, size) batch; vectors are
        shared by every member of the batch.  Batches go through a cached
        ``Function.map(B)``, not a Python loop.

    Returns
    -------
    tuple of numpy.ndarray
        Each output with shape (rows,) or (rows, cols) for one point, and
        (B, rows) or (B, rows, cols) for a batch.

    Raises
    ------
    ValueError
        If the batched inputs have different batch sizes.

    Examples
    --------
    >>> from pendulum import Params, Unified
    >>> (coeffs,) = evaluate("charpoly_up", Unified().vector(), Params(beta=0.0).vector())
    >>> [round(float(a), 4) for a in coeffs]  # s^4 + 115.2 s^3 + 239.16 s^2 + 117.72 s + 39.24
    [1.0, 115.2, 239.16, 117.72, 39.24]
    """
    fn = casadi_function(name)
    arrays = [np.asarray(a, dtype=float) for a in args]
    batches = {a.shape[0] for a in arrays if a.ndim == 2}
    if len(batches) > 1:
        raise ValueError(f"{name}: inputs have different batch sizes {sorted(batches)}")
    if not batches:
        results = fn(*arrays)
        results = results if isinstance(results, tuple) else (results,)
        return tuple(_squeeze(np.asarray(r)) for r in results)
    (batch,) = batches
    columns = [a.T if a.ndim == 2 else a[:, None] for a in arrays]
    results = _mapped(name, batch)(*columns)
    results = results if isinstance(results, tuple) else (results,)
    shaped = []
    for j, out in enumerate(results):
        rows, cols = fn.size_out(j)
        data = np.asarray(out).reshape(rows, batch, cols).transpose(1, 0, 2)
        shaped.append(data[:, :, 0] if cols == 1 else data)
    return tuple(shaped)


def _squeeze(value: np.ndarray) -> np.ndarray:
    return value[:, 0] if value.ndim == 2 and value.shape[1] == 1 else value


def numpy_expressions(name: str):
    """The generated ``<name>_expressions`` function, to call with numpy arrays and ``ops=numpy``.

    Useful for very large batches: every operation is a numpy ufunc over the
    batch axis.  Constant entries come back as Python numbers, so broadcast the
    result (``numpy.broadcast_arrays``) where arrays are needed.

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES`.

    Returns
    -------
    callable
        ``<name>_expressions(*inputs, ops)``; each input a sequence unpacked in
        the documented order (rows of a (size, B) array work).

    Raises
    ------
    KeyError
        If no generated Function has that name.

    Examples
    --------
    >>> import numpy as np
    >>> energy = numpy_expressions("energy")
    >>> states = np.array([[0.0, 0.0], [np.pi, 0.0], [0.0, 0.0], [0.0, 0.0]])  # (4, B): hanging, upright
    >>> params = np.array([1.0, 1.0, 0.3, 9.81, 0.0, 0.03])
    >>> np.round(energy(states, params, ops=np)[0][0], 6).tolist()
    [-5.886, 0.0]
    """
    return getattr(_generated, f"{_known(name)}_expressions")
