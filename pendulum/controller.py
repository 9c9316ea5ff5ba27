"""The unified swing-up and stabilising controller, law (9) of the paper."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from pendulum._validate import real_number

__all__ = ["GAIN_NAMES", "Unified"]

#: Order of the gains vector every generated Function takes.
GAIN_NAMES = ("k1", "k2", "k3", "k4", "c", "x_ref")


@dataclass(frozen=True)
class Unified:
    """Gains of the unified state feedback, eq. (9) with the command of Section IV.

    ``u = k1 (x - x_ref) + k2 sin(theta) + (k3 - c thetadot^2) xdot + k4 thetadot``

    Defaults are the paper's gains (k1 = 2, k2 = 140, k3 = 6, k4 = 60, c = 3)
    with ``x_ref = 0`` (case 1).  Any finite values are accepted, so that
    gain regions can be explored on both sides of the stability boundary; the
    paper's design takes all gains positive.

    Parameters
    ----------
    k1 : float
        Cart position gain, N/m.
    k2 : float
        Gain on sin(theta), N.
    k3 : float
        Cart velocity gain, N s/m.
    k4 : float
        Angular velocity gain, N s/rad.
    c : float
        Coupled-dissipation coefficient, N s^3/(m rad^2).
    x_ref : float
        Commanded cart position, m.

    Raises
    ------
    ValueError
        If a value is not a finite real number (the message names the field).

    Examples
    --------
    >>> Unified().vector()
    array([  2., 140.,   6.,  60.,   3.,   0.])
    >>> Unified(x_ref=3.0).x_ref
    3.0
    """

    k1: float = 2.0
    k2: float = 140.0
    k3: float = 6.0
    k4: float = 60.0
    c: float = 3.0
    x_ref: float = 0.0

    def __post_init__(self) -> None:
        for field in fields(self):
            object.__setattr__(self, field.name, real_number("Unified", field.name, getattr(self, field.name)))

    def vector(self) -> np.ndarray:
        """The gains as the vector ``[k1, k2, k3, k4, c, x_ref]`` the generated code takes."""
        return np.array([getattr(self, name) for name in GAIN_NAMES], dtype=float)

    def force(self, state) -> np.ndarray:
        """The control force u for a state (4,) or a batch of states (B, 4), in N."""
        from pendulum.model import control_force

        return control_force(state, self)
