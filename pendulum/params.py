"""Plant parameters of the cart-pole (Section II of the paper)."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from pendulum._validate import real_number

__all__ = ["PARAM_NAMES", "Params"]

#: Order of the parameter vector every generated Function takes.
PARAM_NAMES = ("M", "m", "l", "g", "beta", "J")


@dataclass(frozen=True)
class Params:
    """Physical parameters of the inverted pendulum on a cart.

    Defaults are the paper's plant (Section IV): M = m = 1 kg, l = 0.3 m,
    beta = 1e-4 N s/m, g = 9.81 m/s^2 and J = m l^2 / 3.

    Parameters
    ----------
    M : float
        Cart mass, kg (> 0).
    m : float
        Pendulum mass, kg (> 0).
    l : float
        Distance from the pivot to the pendulum's centre of mass, m (> 0).
    g : float
        Gravitational acceleration, m/s^2 (> 0).
    beta : float
        Viscous friction coefficient of the cart, N s/m (>= 0).
    J : float or None
        Pendulum moment of inertia about its centre of mass, kg m^2 (>= 0).
        ``None`` (the default) means a uniform rod, ``m l**2 / 3``, as in the
        paper; the resolved number is stored.

    Raises
    ------
    ValueError
        If a value is not a finite real number, a mass, the length or g is not
        positive, or beta or J is negative.  The message names the field.

    Examples
    --------
    >>> p = Params()
    >>> round(p.J, 6)
    0.03
    >>> Params(l=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: Params.l must be positive, got -1.0
    """

    M: float = 1.0
    m: float = 1.0
    l: float = 0.3
    g: float = 9.81
    beta: float = 1e-4
    J: float | None = None

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if field.name == "J" and value is None:
                continue
            value = real_number("Params", field.name, value)
            if field.name in ("M", "m", "l", "g") and value <= 0:
                raise ValueError(f"Params.{field.name} must be positive, got {value!r}")
            if field.name in ("beta", "J") and value < 0:
                raise ValueError(f"Params.{field.name} must be non-negative, got {value!r}")
            object.__setattr__(self, field.name, value)
        if self.J is None:
            object.__setattr__(self, "J", self.m * self.l**2 / 3)

    def vector(self) -> np.ndarray:
        """The parameters as the vector ``[M, m, l, g, beta, J]`` the generated code takes."""
        return np.array([getattr(self, name) for name in PARAM_NAMES], dtype=float)
