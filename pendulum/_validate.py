"""Checks shared by the dataclasses and functions that take user input.

Each raises :class:`pendulum.errors.InputError` (a ValueError) naming the argument or option, which the
command line reports in one line with exit status 2.
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Literal

import numpy as np

from pendulum.errors import InputError

#: What a limit in each unit bounds, for the error message of :func:`limit`.
_LIMIT_KINDS = {"N": "force", "m": "track half-length"}


def real_number(owner: str, name: str, value: object) -> float:
    """Return ``value`` as a finite float, or raise ValueError naming ``owner.name``."""
    if type(value) is float and math.isfinite(value):  # the common case, without the ABC check of Real
        return value
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise InputError(f"{owner}.{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise InputError(f"{owner}.{name} must be finite, got {value!r}")
    return value


def limit(owner: str, name: str, value: object, *, unit: Literal["N", "m"], allow_inf: bool) -> float | None:
    """A force limit ``u_max`` (N) or track half-length ``x_max`` (m): None, or a positive float.

    The one rule for every such argument and command-line option.

    Parameters
    ----------
    owner : str
        The function that takes the value (``"simulate"``), or ``""`` for a
        command-line option.
    name : str
        The argument (``"u_max"``) or option (``"--u-max"``).
    value : float or None
        The limit; None means none.
    unit : {"N", "m"}
        ``"N"`` for a force limit, ``"m"`` for a track half-length.
    allow_inf : bool
        Whether ``math.inf`` (no limit) is accepted; it is returned as it is.

    Returns
    -------
    float or None
        ``value`` as a float (``math.inf`` only if ``allow_inf``), or None for None.

    Raises
    ------
    pendulum.errors.InputError
        If ``value`` is not a real number (a bool or a string is not), is NaN,
        zero or negative, or is inf and ``allow_inf`` is false; the message is
        ``"<owner>.<name> must be a positive ... in <unit>..., got <value>"``.

    Examples
    --------
    >>> [limit("simulate", "x_max", x, unit="m", allow_inf=True) for x in (0.5, math.inf)]
    [0.5, inf]
    >>> print(limit("simulate", "u_max", None, unit="N", allow_inf=False))
    None
    >>> limit("simulate", "u_max", -1, unit="N", allow_inf=False)
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: simulate.u_max must be a positive finite force in N, got -1.0
    >>> limit("", "--x-max", "0.5", unit="m", allow_inf=True)
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: --x-max must be a positive track half-length in m or inf (no limit), got '0.5'
    """
    if value is None:
        return None
    label = f"{owner}.{name}" if owner else name
    kind = _LIMIT_KINDS[unit]
    rule = f"a positive {kind} in {unit} or inf (no limit)" if allow_inf else f"a positive finite {kind} in {unit}"
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise InputError(f"{label} must be {rule}, got {value!r}")
    number = float(value)
    if not number > 0 or (number == math.inf and not allow_inf):  # not > 0: also NaN
        raise InputError(f"{label} must be {rule}, got {number!r}")
    return number


def finite_array(name: str, value: object, shape_hint: str) -> np.ndarray:
    """Return ``value`` as a float array, or raise ValueError if it is not finite real data."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} must be an array of real numbers {shape_hint}: {error}") from None
    if not np.isfinite(array).all():  # (the method: np.all adds a Python wrapper to every call)
        raise InputError(f"{name} contains NaN or infinite values")
    return array


def polynomial_rows(coeffs: object) -> tuple[np.ndarray, bool]:
    """Polynomial coefficients (highest power first) as (B, n + 1) rows, and whether a batch was given.

    Raises InputError for non-finite values, a degree below one, or a zero
    leading coefficient.
    """
    a = finite_array("coeffs", coeffs, "of shape (n + 1,) or (B, n + 1)")
    if a.ndim not in (1, 2) or a.shape[-1] < 2 or a.size == 0:
        raise InputError(f"coeffs must have shape (n + 1,) or (B, n + 1) with degree n >= 1, got {a.shape}")
    batched = a.ndim == 2
    a = np.atleast_2d(a)
    if np.any(a[:, 0] == 0):
        raise InputError("coeffs: the leading coefficient must be nonzero (drop leading zeros)")
    return a, batched


def vector_or_batch(name: str, value: object, size: int) -> np.ndarray:
    """``value`` as a finite (size,) or (B, size) array, else ValueError naming the shape."""
    array = finite_array(name, value, f"of shape ({size},) or (B, {size})")
    if array.ndim not in (1, 2) or array.shape[-1] != size or (array.ndim == 2 and array.shape[0] == 0):
        raise InputError(f"{name} must have shape ({size},) or (B, {size}) with B >= 1, got {array.shape}")
    return array


def named_rows(name: str, value: object, names: tuple[str, ...]) -> np.ndarray:
    """``value`` as finite (B, len(names)) rows (a 1-D vector is one row), else ValueError naming the order."""
    size = len(names)
    array = finite_array(name, value, f"of shape ({size},) or (B, {size})")
    if array.ndim == 1:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != size or array.shape[0] == 0:
        raise InputError(
            f"{name} must have shape ({size},) or (B, {size}) ordered [{', '.join(names)}], got {np.shape(value)}"
        )
    return array
