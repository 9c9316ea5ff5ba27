"""The numbers every peer uses: the paper's plant and gains, case 1 and its output grid.

Only numbers live here.  Each peer writes its own right-hand side of
eqs. (1)-(2) with law (9) in its own idiom, and none imports :mod:`pendulum`,
so that a benchmark compares independent implementations.
"""

from __future__ import annotations

import math

__all__ = ["CASE1", "GAINS", "N_POINTS", "PLANT", "T_FINAL"]

#: Plant ``M, m, l, g, beta, J`` (kg, kg, m, m/s^2, N s/m, kg m^2), J = m l^2 / 3.
PLANT = {"M": 1.0, "m": 1.0, "l": 0.3, "g": 9.81, "beta": 1e-4, "J": 1.0 * 0.3**2 / 3}
#: The paper's gains of law (9) ``k1, k2, k3, k4, c, x_ref``.
GAINS = {"k1": 2.0, "k2": 140.0, "k3": 6.0, "k4": 60.0, "c": 3.0, "x_ref": 0.0}
#: Case 1: from hanging down with the cart 1 cm off, ``[x, theta, xdot, thetadot]``.
CASE1 = (0.01, math.pi, 0.0, 0.0)
#: Case 1 horizon, s, and number of evenly spaced output times (including 0 and T_FINAL).
T_FINAL = 20.0
N_POINTS = 2001
