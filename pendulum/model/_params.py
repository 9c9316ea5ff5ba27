"""Plant parameters of the cart-pole (Section II of the paper), and their one set of rules."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields
from operator import attrgetter

import numpy as np

from pendulum._validate import named_rows, real_number
from pendulum.errors import InputError, InputTypeError
from pendulum.model._functions import PARAM_NAMES

_PARAMS_OF = attrgetter(*PARAM_NAMES)  # the fields in the generated code's order, as one tuple

__all__ = ["NORMAL_MIN", "PARAM_NAMES", "Params", "check_params", "plant_rows"]

# The rules every plant obeys, per parameter: masses, length and gravity positive; friction and inertia not negative.
_POSITIVE = ("M", "m", "l", "g")
_NON_NEGATIVE = ("beta", "J")
#: The smallest positive normal float64 (2.2e-308): a nonzero parameter, and every quantity the model is
#: built from, must be at least this large in magnitude.  Below it a float is subnormal, keeps fewer
#: than 53 bits, and 1/x overflows (1e-320 kg made the dynamics divide by zero at t = 0).
NORMAL_MIN = sys.float_info.min


def _derived_problem(M: float, m: float, l: float, g: float, J: float) -> str | None:
    """Which derived quantity of the model overflows or underflows, if any, as a phrase for a message.

    The generated model divides by det D = J (M + m) + M m l^2 (eq. (4)) and multiplies m g l, and
    its longest product is m^2 l^3; each must be a finite, normal float64.
    """
    M, m, l, g, J = (np.float64(v) for v in (M, m, l, g, J))  # numpy floats overflow to inf, not OverflowError
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        derived = {
            "J + m l^2": J + m * l * l,
            "(M + m)(J + m l^2)": (M + m) * (J + m * l * l),
            "m g l": m * g * l,
            "(m l)^2": (m * l) ** 2,
            "J (M + m) + M m l^2": J * (M + m) + M * m * l * l,
            "m^2 l^3": m * m * l * l * l,
        }
    for name, value in derived.items():
        if not math.isfinite(value):
            return f"{name} overflows"
    for name, value in derived.items():
        if value < NORMAL_MIN:
            return f"{name} underflows (below {NORMAL_MIN:.4g}, the smallest normal float64)"
    return None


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
        positive, beta or J is negative, a nonzero value is subnormal (below
        :data:`NORMAL_MIN` = 2.2e-308 in magnitude), or a quantity the model is
        built from (``m l^2 / 3``, ``J + m l^2``, ``(M + m)(J + m l^2)``,
        ``m g l``, ``(m l)^2``, ``J (M + m) + M m l^2``, ``m^2 l^3``) overflows
        or underflows below 2.2e-308.  The message names the field or the quantity.

    Notes
    -----
    The allowed range is what float64 can represent in the equations: every
    nonzero field a normal float, and every derived quantity above finite and
    normal.  For the paper's l, g and J = m l^2 / 3 this admits masses from
    about 1e-153 kg to 1e153 kg; the analysis of :func:`pendulum.admissible_intervals`
    and :func:`pendulum.is_admissible` is checked against exact arithmetic for
    M = m from 1e-6 to 1e15 kg.

    Examples
    --------
    >>> p = Params()
    >>> round(p.J, 6)
    0.03
    >>> Params(l=-1.0)
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: Params.l must be positive, got -1.0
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
            if field.name in _POSITIVE and value <= 0:
                raise InputError(f"Params.{field.name} must be positive, got {value!r}")
            if field.name in _NON_NEGATIVE and value < 0:
                raise InputError(f"Params.{field.name} must be non-negative, got {value!r}")
            if value != 0 and abs(value) < NORMAL_MIN:
                raise InputError(
                    f"Params.{field.name} = {value!r} is subnormal: a nonzero value must be at least "
                    f"{NORMAL_MIN:.4g} (the smallest normal float64); use units in which it is larger"
                )
            object.__setattr__(self, field.name, value)
        if self.J is None:
            with np.errstate(over="ignore"):
                rod = float(np.float64(self.m) * self.l * self.l / 3)
            if not math.isfinite(rod):
                raise InputError(f"Params.J: the rod inertia m l^2/3 overflows for m = {self.m!r}, l = {self.l!r}")
            if rod < NORMAL_MIN:
                raise InputError(
                    f"Params.J: the rod inertia m l^2/3 = {rod!r} underflows (below {NORMAL_MIN:.4g}) for "
                    f"m = {self.m!r}, l = {self.l!r}; use values of a physical plant"
                )
            object.__setattr__(self, "J", rod)
        problem = _derived_problem(self.M, self.m, self.l, self.g, self.J)
        if problem:
            raise InputError(f"Params: {problem} for {self}; use values of a physical plant")

    def vector(self) -> np.ndarray:
        """The parameters as the vector ``[M, m, l, g, beta, J]`` the generated code takes."""
        return np.array(_PARAMS_OF(self), dtype=float)


def check_params(value: object, name: str = "params") -> Params:
    """``value`` if it is a :class:`Params`, else TypeError naming the argument.

    Parameters
    ----------
    value : object
        What the caller passed.
    name : str
        The argument's name, for the message.

    Returns
    -------
    Params

    Raises
    ------
    TypeError
        If ``value`` is not a Params (for example a controller passed in its place).

    Examples
    --------
    >>> check_params(Params()).l
    0.3
    >>> check_params("M=1")
    Traceback (most recent call last):
    ...
    pendulum.errors.InputTypeError: params must be a pendulum.Params, got str
    """
    if not isinstance(value, Params):
        raise InputTypeError(f"{name} must be a pendulum.Params, got {type(value).__name__}")
    return value


def plant_rows(plants: object, name: str = "plants") -> np.ndarray:
    """Per-run plants ``[M, m, l, g, beta, J]`` as a (B, 6) array, checked by the rules of :class:`Params`.

    Parameters
    ----------
    plants : array_like, shape (6,) or (B, 6)
        One plant or one per run, columns ordered as :data:`PARAM_NAMES`.
    name : str
        The argument's name, for messages.

    Returns
    -------
    numpy.ndarray, shape (B, 6)

    Raises
    ------
    ValueError
        For a bad shape, a non-finite value, a value that breaks a rule of
        :class:`Params` (the row and field are named; subnormal values
        included), or a derived quantity that overflows or underflows.

    Examples
    --------
    >>> plant_rows([[1, 1, 0.3, 9.81, 0, 0.03], [2, 1, 0.5, 9.81, 0.1, 0.08]]).shape
    (2, 6)
    >>> plant_rows([1, 1, -0.3, 9.81, 0, 0.03])
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: plants[0] l must be positive, got -0.3
    """
    array = named_rows(name, plants, PARAM_NAMES)
    for k, field in enumerate(PARAM_NAMES):
        bad = array[:, k] <= 0 if field in _POSITIVE else array[:, k] < 0
        if bad.any():
            row = int(np.argmax(bad))
            kind = "positive" if field in _POSITIVE else "non-negative"
            raise InputError(f"{name}[{row}] {field} must be {kind}, got {float(array[row, k])!r}")
    tiny = (array != 0) & (np.abs(array) < NORMAL_MIN)
    if tiny.any():
        row, k = (int(i) for i in np.argwhere(tiny)[0])
        raise InputError(
            f"{name}[{row}] {PARAM_NAMES[k]} = {float(array[row, k])!r} is subnormal: a nonzero value must be "
            f"at least {NORMAL_MIN:.4g} (the smallest normal float64)"
        )
    # Every derived quantity grows with each parameter, so the column maxima bound them all from above
    # and the column minima from below.
    for bound, which in ((array.max(axis=0), "largest"), (array.min(axis=0), "smallest")):
        values = dict(zip(PARAM_NAMES, bound, strict=True))
        problem = _derived_problem(*(float(values[k]) for k in ("M", "m", "l", "g", "J")))
        if problem and (which == "largest") == problem.endswith("overflows"):
            raise InputError(f"{name}: {problem} for the {which} values given")
    return array
