"""The plant's symbols, named as in the paper, and the argument orders of the plant Functions.

The orders defined here are the contract between ``derive/``, ``generated/``
and ``pendulum/``: every generated Function takes ``state``, ``u`` and
``params`` in these orders (emitted into ``generated/functions.py`` as
``STATE_NAMES``, ``INPUT_NAMES`` and ``PARAM_NAMES``).  Each controller names
its own gains (``derive/controllers/``).
"""

import sympy as sp

t = sp.Symbol("t", real=True)

# Plant parameters (Section II).  J and beta may be zero (point mass, no friction).
M, m, l, g = sp.symbols("M m l g", positive=True)
beta, J = sp.symbols("beta J", nonnegative=True)

# State [x1, x2, x3, x4] = [x, theta, xdot, thetadot] of eq. (4); theta = 0 is upright.
x, theta, xdot, thetadot = sp.symbols("x theta xdot thetadot", real=True)
F = sp.Symbol("F", real=True)  # the force on the cart, u in eq. (4)

# Laplace variable of the characteristic polynomials.
s = sp.Symbol("s")

STATE = (x, theta, xdot, thetadot)
INPUT = (F,)
PARAMS = (M, m, l, g, beta, J)

# The paper's plant assumptions for eq. (4) and eq. (11).
J_ROD = m * l**2 / 3  # uniform rod about its centre, as in [1]
PAPER_PLANT = {beta: 0, J: J_ROD}
