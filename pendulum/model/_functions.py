"""The generated CasADi Functions: built once, cached, and evaluated on numpy arrays.

The names, argument orders and sizes come from what derive/ emitted
(``pendulum.generated.functions.SIGNATURES``), never from literals here.
"""

from __future__ import annotations

import hashlib
from functools import cache, lru_cache, partial
from types import SimpleNamespace

import casadi as ca
import numpy as np

from pendulum.errors import InputError
from pendulum.generated import functions as _generated

__all__ = [
    "EMITTED_CONTROLLERS",
    "FUNCTION_NAMES",
    "NUMPY_OPS",
    "PARAM_NAMES",
    "SIGNATURES",
    "STATE_NAMES",
    "casadi_function",
    "evaluate",
    "evaluate_function",
    "function_key",
    "numpy_expressions",
]

#: Every input's (name, size) and output's (name, rows, cols), per generated Function.
SIGNATURES: dict = _generated.SIGNATURES

#: Per controller emitted by derive/: gain names and meanings, smoothness, equilibria, linearised gains.
EMITTED_CONTROLLERS: dict = _generated.CONTROLLERS
FUNCTION_NAMES: tuple[str, ...] = tuple(SIGNATURES)

#: State order used everywhere: cart position (m), angle from upright (rad),
#: cart velocity (m/s), angular velocity (rad/s).
STATE_NAMES: tuple[str, ...] = _generated.STATE_NAMES

#: Order of the parameter vector every generated Function takes.
PARAM_NAMES: tuple[str, ...] = _generated.PARAM_NAMES

#: The ``ops`` namespace of the generated ``*_expressions`` for numpy arrays (what ``casadi`` is for SX).
NUMPY_OPS = SimpleNamespace(
    sin=np.sin,
    cos=np.cos,
    tan=np.tan,
    exp=np.exp,
    log=np.log,
    tanh=np.tanh,
    atan=np.arctan,
    atan2=np.arctan2,
    asin=np.arcsin,
    acos=np.arccos,
    sqrt=np.sqrt,
    pi=np.pi,
    fabs=np.fabs,
    sign=np.sign,
    fmax=np.fmax,
    fmin=np.fmin,
    if_else=np.where,
    logic_and=np.logical_and,
    logic_or=np.logical_or,
    logic_not=np.logical_not,
)


def _known(name: str) -> str:
    if name not in SIGNATURES:
        raise KeyError(f"no generated Function {name!r}; known: {', '.join(FUNCTION_NAMES)}")
    return name


@cache
def casadi_function(name: str) -> ca.Function:
    """The generated CasADi Function ``name``, built on first use and then reused.

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES` (e.g. ``"f"``, ``"u_unified"``, ``"A_unified_up"``).

    Returns
    -------
    casadi.Function
        With named inputs and outputs in the order of :data:`SIGNATURES`.

    Raises
    ------
    KeyError
        If no generated Function has that name.

    Examples
    --------
    >>> f = casadi_function("f")
    >>> f.name_in(), f.name_out()
    (['state', 'u', 'params'], ['state_dot'])
    """
    return getattr(_generated, _known(name))()


@lru_cache(maxsize=128)
def function_key(function: ca.Function) -> str:
    """A content hash of a CasADi Function (its serialisation): equal graphs, equal keys.

    Parameters
    ----------
    function : casadi.Function
        Any Function.

    Returns
    -------
    str
        The first 16 hex digits of the SHA-256 of ``function.serialize()``.

    Examples
    --------
    >>> import casadi as ca
    >>> def power(n):
    ...     x = ca.SX.sym("x")
    ...     return ca.Function("power", [x], [x**n])
    >>> function_key(power(3)) == function_key(power(3)), function_key(power(3)) == function_key(power(4))
    (True, False)
    """
    return hashlib.sha256(function.serialize().encode()).hexdigest()[:16]


#: Largest map :func:`evaluate_function` builds; longer batches go through it chunk by chunk.
_MAP_CHUNK = 4096


@lru_cache(maxsize=128)  # bounded: one map per (Function, batch size)
def _mapped(function: ca.Function, batch: int) -> ca.Function:
    return function.map(batch)


def evaluate_function(function: ca.Function, *args) -> tuple[np.ndarray, ...]:
    """Evaluate a CasADi Function on numpy inputs, one point or a batch.

    Parameters
    ----------
    function : casadi.Function
        Inputs and outputs are dense vectors or matrices.
    *args : array_like
        The Function's inputs in its order, each a vector of the input's size
        or a (B, size) batch; vectors are shared by every member of the batch.
        Batches go through a cached ``Function.map(B)``, not a Python loop.

    Returns
    -------
    tuple of numpy.ndarray
        Each output with shape (rows,) or (rows, cols) for one point, and
        (B, rows) or (B, rows, cols) for a batch.

    Raises
    ------
    ValueError
        If the number of inputs is wrong, an input has the wrong size, or the
        batched inputs have different batch sizes.

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x", 2)
    >>> evaluate_function(ca.Function("sq", [x], [x**2]), [[1.0, 2.0], [3.0, 4.0]])[0]
    array([[ 1.,  4.],
           [ 9., 16.]])
    """
    if len(args) != function.n_in():
        raise InputError(
            f"{function.name()} takes {function.n_in()} inputs ({', '.join(function.name_in())}), got {len(args)}"
        )
    arrays = [np.asarray(a, dtype=float) for a in args]
    for k, a in enumerate(arrays):
        size = function.nnz_in(k)
        if a.ndim not in (1, 2) or a.shape[-1] != size:
            raise InputError(
                f"{function.name()}: input {function.name_in(k)} must have shape ({size},) or "
                f"(B, {size}), got {a.shape}"
            )
    batches = {a.shape[0] for a in arrays if a.ndim == 2}
    if len(batches) > 1:
        raise InputError(f"{function.name()}: inputs have different batch sizes {sorted(batches)}")
    if not batches:
        results = function.call([ca.DM(a) for a in arrays])
        return tuple(_squeeze(np.asarray(r)) for r in results)
    (batch,) = batches
    if any(function.nnz_out(j) != function.numel_out(j) for j in range(function.n_out())):
        # a buffer holds the nonzeros only: through DM, which densifies, chunk by chunk as below
        chunks = [
            _evaluate_sparse(function, [a[start : start + _MAP_CHUNK] if a.ndim == 2 else a for a in arrays])
            for start in range(0, batch, _MAP_CHUNK)
        ]
        return tuple(np.concatenate(parts) for parts in zip(*chunks, strict=True))
    # Through a buffer of the mapped Function, with no DM conversions (they cost ~200 ns per element): a
    # C-contiguous (B, size) array is the column-major (size, B) input the map takes, and the map's output
    # (rows, B * cols) lies in memory as a C-contiguous (B, cols, rows) array.
    # Maps of at most _MAP_CHUNK members, called chunk by chunk: building Function.map(n) costs ~2 us per member.
    inputs = [np.ascontiguousarray(a if a.ndim == 2 else np.broadcast_to(a, (batch, a.size))) for a in arrays]
    outputs = [np.empty((batch, *function.size_out(j)[::-1])) for j in range(function.n_out())]
    for start in range(0, batch, _MAP_CHUNK):
        stop = min(start + _MAP_CHUNK, batch)
        buffer, run = _mapped(function, stop - start).buffer()
        for k, a in enumerate(inputs):
            buffer.set_arg(k, memoryview(a[start:stop]))
        for j, out in enumerate(outputs):
            buffer.set_res(j, memoryview(out[start:stop]))
        run()
    return tuple(out[:, 0, :] if out.shape[1] == 1 else out.transpose(0, 2, 1) for out in outputs)


def _evaluate_sparse(function: ca.Function, arrays: list[np.ndarray]) -> tuple[np.ndarray, ...]:
    """The batch path of :func:`evaluate_function` through DM, which densifies sparse outputs."""
    batch = next(a.shape[0] for a in arrays if a.ndim == 2)
    columns = [a.T if a.ndim == 2 else a[:, None] for a in arrays]
    results = _mapped(function, batch).call([ca.DM(c) for c in columns])
    shaped = []
    for j, out in enumerate(results):
        rows, cols = function.size_out(j)
        data = np.asarray(out).reshape(rows, batch, cols).transpose(1, 0, 2)
        shaped.append(data[:, :, 0] if cols == 1 else data)
    return tuple(shaped)


def evaluate(name: str, *args) -> tuple[np.ndarray, ...]:
    """Evaluate the generated Function ``name`` on numpy inputs (see :func:`evaluate_function`).

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES`.
    *args : array_like
        Its inputs in the order of :data:`SIGNATURES`, single or batched.

    Returns
    -------
    tuple of numpy.ndarray

    Raises
    ------
    KeyError
        If no generated Function has that name.
    ValueError
        As for :func:`evaluate_function`.

    Examples
    --------
    >>> from pendulum import Params, Unified
    >>> (coeffs,) = evaluate("charpoly_unified_up", Unified().vector(), Params(beta=0.0).vector())
    >>> [round(float(a), 4) for a in coeffs]  # s^4 + 115.2 s^3 + 239.16 s^2 + 117.72 s + 39.24
    [1.0, 115.2, 239.16, 117.72, 39.24]
    """
    return evaluate_function(casadi_function(name), *args)


def _squeeze(value: np.ndarray) -> np.ndarray:
    return value[:, 0] if value.ndim == 2 and value.shape[1] == 1 else value


def numpy_expressions(name: str):
    """The generated ``<name>_expressions`` with numpy ops bound: call it with arrays.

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
        ``<name>_expressions(*inputs)`` with ``ops`` = :data:`NUMPY_OPS`; each
        input a sequence unpacked in the documented order (rows of a (size, B)
        array work).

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
    >>> np.round(energy(states, params)[0][0], 6).tolist()
    [-5.886, 0.0]
    """
    return partial(getattr(_generated, f"{_known(name)}_expressions"), ops=NUMPY_OPS)
