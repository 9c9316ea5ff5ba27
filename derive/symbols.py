"""The symbols of the model, named as in the paper, and the argument orders.

The orders defined here are the contract between ``derive/``, ``generated/``
and ``pendulum/``: every generated CasADi Function takes its vectors in these
orders, and the runtime builds its vectors in the same orders.
"""

import sympy as sp

t = sp.Symbol("t", real=True)

# Plant parameters (Section II).  J and beta may be zero (point mass, no friction).
M, m, l, g = sp.symbols("M m l g", positive=True)
beta, J = sp.symbols("beta J", nonnegative=True)

# Controller gains of law (9) and the cart position command of Section IV.
k1, k2, k3, k4, c, x_ref = sp.symbols("k1 k2 k3 k4 c x_ref", real=True)

# State [x1, x2, x3, x4] = [x, theta, xdot, thetadot] of eq. (4); theta = 0 is upright.
x, theta, xdot, thetadot = sp.symbols("x theta xdot thetadot", real=True)
F = sp.Symbol("F", real=True)  # the force on the cart, u in eq. (4)

# Laplace variable of the characteristic polynomials.
s = sp.Symbol("s")

STATE = (x, theta, xdot, thetadot)
PARAMS = (M, m, l, g, beta, J)
GAINS = (k1, k2, k3, k4, c, x_ref)

# The paper's assumptions for eq. (4) and eq. (11).
J_ROD = m * l**2 / 3  # uniform rod about its centre, as in [1]
PAPER_ASSUMPTIONS = {beta: 0, c: 0, J: J_ROD}
