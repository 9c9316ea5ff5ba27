"""The LQR weights Q and R as every LQR of the package takes them (:class:`EnergyLQR`, :class:`LQR`)."""

from __future__ import annotations

import numpy as np

from pendulum._validate import finite_array, real_number
from pendulum.errors import InputError

__all__ = ["input_weight", "state_weight"]


def state_weight(Q, names: tuple[str, ...], *, diagonal: bool) -> np.ndarray:
    """``Q`` as a symmetric positive semidefinite (n, n) matrix over the state ``names``; with ``diagonal``, an
    (n,) vector is its diagonal."""
    n = len(names)
    hint = f"of shape ({n}, {n}) or ({n},)" if diagonal else f"of shape ({n}, {n})"
    array = finite_array("Q", Q, hint)
    if diagonal and array.shape == (n,):
        array = np.diag(array)
    if array.shape != (n, n):
        form = f"a ({n}, {n}) matrix or its ({n},) diagonal," if diagonal else f"a ({n}, {n}) matrix"
        raise InputError(f"Q must be {form} ordered [{', '.join(names)}], got shape {array.shape}")
    if not np.allclose(array, array.T, rtol=1e-12, atol=0.0):
        raise InputError("Q must be symmetric")
    if np.linalg.eigvalsh(array).min() < -1e-12 * max(1.0, np.abs(array).max()):
        raise InputError("Q must be positive semidefinite")
    return array


def input_weight(R, *, owner: str, what: str, meaning: str) -> float:
    """``R`` (a number, or ``control.lqr``'s (1, 1) matrix or a (1,) vector) as a positive float; the messages
    name ``owner.R``, the one input ``what`` it weighs and its ``meaning``."""
    if np.ndim(R) > 0:
        array = finite_array("R", R, "of shape (1, 1)")
        if array.size != 1 or array.ndim > 2:
            raise InputError(f"{owner}.R weighs the one {what}: a number or a (1, 1) matrix, got shape {array.shape}")
        R = float(array.reshape(()))
    value = real_number(owner, "R", R)
    if value <= 0:
        raise InputError(f"{owner}.R must be positive ({meaning}), got {value!r}")
    return value
