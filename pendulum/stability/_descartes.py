"""Descartes' rule of signs, the paper's guide for choosing gains (Section IV, ref. [25]).

The number of positive real roots of a real polynomial, counted with
multiplicity, equals the number of sign changes in its coefficient sequence
(zeros skipped) or is less than it by an even number; the negative real roots
are counted the same way on p(-s).  An odd count therefore *proves* a positive
real root; no count can prove that all roots lie in the left half-plane,
because complex roots are invisible to the rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pendulum._validate import polynomial_rows
from pendulum.errors import InputError

__all__ = ["DescartesResult", "descartes"]


@dataclass(frozen=True)
class DescartesResult:
    """Sign changes of p(s) and p(-s) for one polynomial or a batch.

    Attributes
    ----------
    positive : numpy.ndarray of int, shape () or (B,)
        Sign changes of the coefficients of p(s): an upper bound on the number
        of positive real roots, exact up to an even number.
    negative : numpy.ndarray of int, shape () or (B,)
        The same for p(-s), bounding the negative real roots.
    zero : numpy.ndarray of int, shape () or (B,)
        Multiplicity of the root s = 0 (trailing zero coefficients).
    degree : int
        Degree of the polynomial(s).

    Examples
    --------
    >>> result = descartes([1, -3, 2])  # (s - 1)(s - 2)
    >>> int(result.positive), int(result.negative), bool(result.proves_positive_root)
    (2, 0, False)
    """

    positive: np.ndarray
    negative: np.ndarray
    zero: np.ndarray
    degree: int

    @property
    def proves_positive_root(self) -> np.ndarray:
        """True where the count of sign changes of p(s) is odd: at least one real root s > 0."""
        return self.positive % 2 == 1

    def possible_positive(self) -> tuple[int, ...]:
        """Possible numbers of positive real roots of a single polynomial, largest first.

        Raises
        ------
        ValueError
            For a batch (ask for one polynomial at a time).
        """
        return _possible(self.positive)

    def possible_negative(self) -> tuple[int, ...]:
        """Possible numbers of negative real roots of a single polynomial, largest first."""
        return _possible(self.negative)


def _possible(count: np.ndarray) -> tuple[int, ...]:
    if np.ndim(count) != 0:
        raise InputError("possible counts are defined for one polynomial; index the batch first")
    return tuple(range(int(count), -1, -2))


def descartes(coeffs) -> DescartesResult:
    """Descartes' rule of signs for p(s) and p(-s), vectorised over a batch.

    Parameters
    ----------
    coeffs : array_like, shape (n + 1,) or (B, n + 1)
        Real coefficients, highest power first (as :func:`pendulum.charpoly`
        returns them).  The leading coefficient must be nonzero.

    Returns
    -------
    DescartesResult

    Raises
    ------
    ValueError
        If the coefficients are not finite real numbers, the degree is below
        one, or a leading coefficient is zero.

    Examples
    --------
    The hanging equilibrium at the paper's gains: three sign changes, so one
    or three positive real roots, and never none.

    >>> from pendulum import charpoly
    >>> result = descartes(charpoly("down"))
    >>> int(result.positive), result.possible_positive(), bool(result.proves_positive_root)
    (3, (3, 1), True)

    (s - 1)(s + 2)(s + 3) = s^3 + 4 s^2 + s - 6 has one positive and two negative roots:

    >>> r = descartes([1, 4, 1, -6])
    >>> int(r.positive), int(r.negative)
    (1, 2)
    """
    a, batched = polynomial_rows(coeffs)
    degree = a.shape[1] - 1
    alternate = (-1.0) ** np.arange(degree, -1, -1)  # p(-s) = sum a_k (-s)^(n-k)
    positive, negative = _sign_changes(np.sign(a)), _sign_changes(np.sign(a * alternate))
    zero = np.sum(np.cumprod(a[:, ::-1] == 0, axis=1), axis=1)  # trailing zero coefficients
    if not batched:
        positive, negative, zero = positive[0], negative[0], zero[0]
    return DescartesResult(positive=positive, negative=negative, zero=zero, degree=degree)


def _sign_changes(signs: np.ndarray) -> np.ndarray:
    """Sign changes along each row, zeros skipped; a loop over the degree, not the batch."""
    last = np.zeros(signs.shape[0])
    count = np.zeros(signs.shape[0], dtype=int)
    for column in signs.T:
        count += (column != 0) & (last != 0) & (column != last)
        last = np.where(column != 0, column, last)
    return count
