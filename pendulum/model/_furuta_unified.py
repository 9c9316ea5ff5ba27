"""The Furuta analogue of law (9) as a controller: :class:`FurutaUnified`.

``tau = k1 (phi - phi_ref) - k2 sin(theta) + (k3 - c thetadot^2) phidot - k4 thetadot``, the torque on the arm of
the rotary pendulum (``pendulum.plant("furuta")``), emitted by derive/ from derive/controllers/furuta_unified.py
with its closed-loop Jacobians and characteristic polynomials at rest upright and hanging.  The minus signs make
the pendulum's pivot chase its centre of mass, so that, as on the cart-pole, the admissible gains are positive
(the module docstring there derives them from the plant's coupling ``D[0][1] = -m_p L_r l_p cos(theta)``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import ClassVar

import casadi as ca
import numpy as np

from pendulum._validate import finite_array, real_number
from pendulum.errors import InputError
from pendulum.model._functions import EMITTED_CONTROLLERS, casadi_function
from pendulum.model._plant import Plant
from pendulum.model._plants import plant as _plant_named

__all__ = ["FURUTA_GAIN_NAMES", "FurutaUnified"]

#: Order of the gain vector of the Furuta law, as emitted by derive/: ``k1, k2, k3, k4, c, phi_ref``.
FURUTA_GAIN_NAMES: tuple[str, ...] = tuple(EMITTED_CONTROLLERS["furuta_unified"]["gains"])


@dataclass(frozen=True)
class FurutaUnified:
    """Gains of the Furuta analogue of the unified law (9), on the rotary pendulum.

    ``tau = k1 (phi - phi_ref) - k2 sin(theta) + (k3 - c thetadot^2) phidot - k4 thetadot``

    The state is ``[phi, theta, phidot, thetadot]`` (arm angle, pendulum angle from upright, their rates) and
    ``tau`` the torque on the arm, N m.  The defaults are the gain set that swung up best from hanging in the
    search of docs/findings.rst (*The unified law on a Furuta pendulum*), on the QUBE-Servo 2 defaults of
    ``pendulum.plant("furuta").Params()``.  Any finite values are accepted; the closed-form analysis
    (:func:`pendulum.charpoly`, :func:`pendulum.is_admissible`, ``pendulum conditions --plant furuta``) applies.

    Parameters
    ----------
    k1 : float
        Arm angle gain, N m/rad.
    k2 : float
        Gain on ``-sin(theta)``, N m.
    k3 : float
        Arm velocity gain, N m s/rad.
    k4 : float
        Gain on ``-thetadot``, N m s/rad.
    c : float
        Coupled-dissipation coefficient, N m s^3/rad^3.
    phi_ref : float
        Commanded arm angle, rad (the plant's track coordinate: runs are measured against it).

    Raises
    ------
    ValueError
        If a value is not a finite real number (the message names the field).

    Examples
    --------
    >>> import pendulum
    >>> law = pendulum.FurutaUnified()
    >>> law.gain_names, law.plant.name, law.emitted
    (('k1', 'k2', 'k3', 'k4', 'c', 'phi_ref'), 'furuta', 'furuta_unified')
    >>> bool(pendulum.is_admissible(params=pendulum.plant("furuta").Params(), controller=law))
    True
    >>> law.with_gains([0.001, 0.1, 0.003, 0.01, 0.0, 0.5]).phi_ref
    0.5
    """

    name: ClassVar[str] = "furuta_unified"
    gain_names: ClassVar[tuple[str, ...]] = FURUTA_GAIN_NAMES
    emitted: ClassVar[str | None] = "furuta_unified"

    k1: float = 0.0009475
    k2: float = 0.1644
    k3: float = 0.00373
    k4: float = 0.03696
    c: float = 0.0001646
    phi_ref: float = 0.0

    def __post_init__(self) -> None:
        for field in fields(self):
            object.__setattr__(self, field.name, real_number("FurutaUnified", field.name, getattr(self, field.name)))

    @property
    def plant(self) -> Plant:
        """The Furuta plant, ``pendulum.plant("furuta")``."""
        return _plant_named("furuta")

    @property
    def x_ref(self) -> float:
        """The commanded value of the plant's track coordinate, the arm angle: :attr:`phi_ref`, rad."""
        return self.phi_ref

    def vector(self) -> np.ndarray:
        """The gains as the vector ``[k1, k2, k3, k4, c, phi_ref]`` the generated code takes."""
        return np.array([getattr(self, name) for name in FURUTA_GAIN_NAMES], dtype=float)

    def law(self) -> ca.Function:
        """The generated law, ``u_furuta_unified(state, gains, params) -> tau``."""
        return casadi_function("u_furuta_unified")

    def with_gains(self, gains) -> FurutaUnified:
        """A :class:`FurutaUnified` with the gain vector ``gains`` ordered as :data:`FURUTA_GAIN_NAMES`."""
        values = finite_array("gains", gains, f"of shape ({len(FURUTA_GAIN_NAMES)},)")
        if values.shape != (len(FURUTA_GAIN_NAMES),):
            raise InputError(
                f"gains must have shape ({len(FURUTA_GAIN_NAMES)},) ordered {list(FURUTA_GAIN_NAMES)}, "
                f"got {values.shape}"
            )
        return replace(self, **dict(zip(FURUTA_GAIN_NAMES, values.tolist(), strict=True)))
