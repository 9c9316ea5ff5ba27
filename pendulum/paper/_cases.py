"""The two simulated cases of Section IV of the paper."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pendulum.errors import InputError
from pendulum.model import Params, Unified

__all__ = ["CASES", "Case", "paper_case"]


@dataclass(frozen=True)
class Case:
    """A simulated case: plant, gains, initial state and horizon.

    Attributes
    ----------
    number : int
        The case number in Section IV (1 or 2).
    figure : int
        The paper's figure that shows it (2 or 3).
    x0 : tuple of float
        Initial state ``[x, theta, xdot, thetadot]``.
    t_final : float
        Horizon, s.
    params : Params
        The paper's plant.
    controller : Unified
        The paper's gains with the case's ``x_ref``.

    Examples
    --------
    >>> CASES[1].figure, CASES[1].initial_state().tolist()[:2]
    (2, [0.01, 3.141592653589793])
    """

    number: int
    figure: int
    x0: tuple[float, float, float, float]
    t_final: float
    params: Params
    controller: Unified

    def initial_state(self) -> np.ndarray:
        """``x0`` as a numpy array."""
        return np.array(self.x0, dtype=float)


def _case(number: int, x_ref: float) -> Case:
    # Section IV: x(0) = 0.01 m, theta(0) = 180 deg, velocities zero; x_ref = 0 (case 1) or 3 m (case 2).
    return Case(
        number=number,
        figure=number + 1,
        x0=(0.01, math.pi, 0.0, 0.0),
        t_final=30.0,
        params=Params(),
        controller=Unified(x_ref=x_ref),
    )


#: Case 1 (Fig. 2, x_ref = 0) and case 2 (Fig. 3, x_ref = 3 m), keyed by number.
CASES: dict[int, Case] = {1: _case(1, 0.0), 2: _case(2, 3.0)}


def paper_case(number: int) -> Case:
    """The paper's case 1 or 2.

    Parameters
    ----------
    number : int
        1 (Fig. 2, x_ref = 0) or 2 (Fig. 3, x_ref = 3 m).

    Returns
    -------
    Case

    Raises
    ------
    ValueError
        For any other number.

    Examples
    --------
    >>> paper_case(2).controller.x_ref
    3.0
    >>> paper_case(1).x0[1] == math.pi
    True
    """
    if number not in CASES:
        raise InputError(f"the paper has cases 1 and 2, got {number!r}")
    return CASES[number]
