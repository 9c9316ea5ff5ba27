"""The generated CasADi Functions: built once, cached, and evaluated on numpy arrays."""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from pendulum.generated import functions as _generated

__all__ = ["FUNCTION_NAMES", "casadi_function", "evaluate", "numpy_expressions"]

FUNCTION_NAMES: tuple[str, ...] = _generated.FUNCTIONS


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
    """
    if name not in FUNCTION_NAMES:
        raise KeyError(f"no generated Function {name!r}; known: {', '.join(FUNCTION_NAMES)}")
    return getattr(_generated, name)()


@cache
def _mapped(name: str, batch: int) -> ca.Function:
    return casadi_function(name).map(batch)


def evaluate(name: str, *args: np.ndarray) -> tuple[np.ndarray, ...]:
    """Evaluate a generated Function on numpy inputs, one point or a batch.

    Each input is either a vector of the Function's input size or a
    (B, size) batch; vectors are shared by every member of the batch.

    Returns
    -------
    tuple of numpy.ndarray
        Each output with shape (rows,) or (rows, cols) for one point, and
        (B, rows) or (B, rows, cols) for a batch.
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
    """
    if name not in FUNCTION_NAMES:
        raise KeyError(f"no generated Function {name!r}; known: {', '.join(FUNCTION_NAMES)}")
    return getattr(_generated, f"{name}_expressions")
