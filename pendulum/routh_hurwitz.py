"""The Routh-Hurwitz criterion: exact stability of a polynomial from its coefficients.

For p(s) = s^n + a1 s^(n-1) + ... + an, all roots have negative real parts if
and only if every leading principal minor Delta_1, ..., Delta_n of the Hurwitz
matrix is positive.  For the quartics of this model these are

    Delta1 = a1,  Delta2 = a1 a2 - a3,  Delta3 = a3 Delta2 - a1^2 a4,  Delta4 = a4 Delta3,

the same closed forms ``derive/`` emits as ``hurwitz_up``/``hurwitz_down``.
Unlike Descartes' rule (:mod:`pendulum.descartes_rule`), this is both necessary and
sufficient.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pendulum._validate import polynomial_rows

__all__ = ["HurwitzResult", "hurwitz", "hurwitz_determinants"]


@dataclass(frozen=True)
class HurwitzResult:
    """Routh-Hurwitz verdict for one polynomial or a batch.

    Attributes
    ----------
    stable : numpy.ndarray of bool, shape () or (B,)
        Every Hurwitz determinant is positive: all roots have Re < 0.
    unstable : numpy.ndarray of bool, shape () or (B,)
        A coefficient or a Hurwitz determinant is negative: some root has
        Re > 0 (a polynomial with all roots in the closed left half-plane has
        no negative coefficient or determinant).  Where neither ``stable`` nor
        ``unstable`` holds the polynomial is on the boundary: no negative
        determinant but some zero one (e.g. a root at 0 or a pair on the
        imaginary axis).
    determinants : numpy.ndarray, shape (n,) or (B, n)
        Delta_1 ... Delta_n of the monic polynomial.
    first_failure : numpy.ndarray of int, shape () or (B,)
        The index k of the first Delta_k <= 0, which decides against
        stability; 0 where stable.

    Examples
    --------
    >>> result = hurwitz([1, 3, 3, 1])  # (s + 1)^3
    >>> bool(result.stable), int(result.first_failure)
    (True, 0)
    """

    stable: np.ndarray
    unstable: np.ndarray
    determinants: np.ndarray
    first_failure: np.ndarray


def hurwitz_determinants(coeffs: np.ndarray) -> np.ndarray:
    """Hurwitz determinants of monic coefficients, without validation (the fast path).

    Closed forms up to degree 4 (plain numpy over the batch); batched
    determinants of the Hurwitz matrix above that.

    Parameters
    ----------
    coeffs : numpy.ndarray, shape (B, n + 1)
        Monic coefficients, highest power first, finite.

    Returns
    -------
    numpy.ndarray, shape (B, n)
        Delta_1 ... Delta_n.

    Examples
    --------
    >>> hurwitz_determinants(np.array([[1.0, 3.0, 3.0, 3.0, 2.0]]))
    array([[3., 6., 0., 0.]])
    """
    n = coeffs.shape[1] - 1
    if n <= 4:
        return _quartic_rows(coeffs.T).T
    padded = np.concatenate([coeffs, np.zeros((coeffs.shape[0], 2 * n))], axis=1)
    i, j = np.indices((n, n))
    index = 2 * (j + 1) - (i + 1)  # H[i, j] = a_{2j - i}, one-based, zero outside 0..n
    H = np.where(index >= 0, padded[:, np.clip(index, 0, None)], 0.0)
    return np.stack([np.linalg.det(H[:, :k, :k]) for k in range(1, n + 1)], axis=1)


def _quartic_rows(rows: np.ndarray) -> np.ndarray:
    """Delta_1..Delta_n (n, B) from monic coefficient rows (n + 1, B), n <= 4."""
    n = rows.shape[0] - 1
    a1, a2, a3, a4 = (rows[k] if k <= n else 0.0 for k in range(1, 5))
    d2 = a1 * a2 - a3
    d3 = a3 * d2 - a1 * a1 * a4
    return np.stack(np.broadcast_arrays(a1, d2, d3, a4 * d3)[:n])


def hurwitz(coeffs) -> HurwitzResult:
    """Routh-Hurwitz stability of polynomials given by their coefficients, vectorised.

    Parameters
    ----------
    coeffs : array_like, shape (n + 1,) or (B, n + 1)
        Real coefficients, highest power first (as :func:`pendulum.charpoly`
        returns them); each row is divided by its leading coefficient, which
        must be nonzero.

    Returns
    -------
    HurwitzResult
        Verdict, determinants, and which determinant decided.

    Raises
    ------
    ValueError
        If the coefficients are not finite real numbers, the degree is below
        one, or a leading coefficient is zero.

    Examples
    --------
    The upright equilibrium at the paper's gains is stable:

    >>> from pendulum import charpoly
    >>> r = hurwitz(charpoly("up"))
    >>> bool(r.stable), int(r.first_failure)
    (True, 0)

    (s^2 + 1)(s + 1)(s + 2) = s^4 + 3 s^3 + 3 s^2 + 3 s + 2 has roots +-j on the
    imaginary axis: Delta3 = 0 exactly, neither stable nor unstable.

    >>> r = hurwitz([1, 3, 3, 3, 2])
    >>> r.determinants, bool(r.stable), bool(r.unstable), int(r.first_failure)
    (array([3., 6., 0., 0.]), False, False, 3)
    """
    a, batched = polynomial_rows(coeffs)
    a = a / a[:, :1]
    deltas = hurwitz_determinants(a)
    positive = deltas > 0
    stable = positive.all(axis=1)
    unstable = (deltas < 0).any(axis=1) | (a < 0).any(axis=1)
    first_failure = np.where(stable, 0, np.argmin(positive, axis=1) + 1)
    if not batched:
        stable, unstable, deltas, first_failure = stable[0], unstable[0], deltas[0], first_failure[0]
    return HurwitzResult(stable=stable, unstable=unstable, determinants=deltas, first_failure=first_failure)
