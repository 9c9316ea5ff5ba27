"""
A plant of your own: a cart-pole tied to a wall by a spring
===========================================================

A plant is a specification: its coordinates, its parameters with their units, defaults and rules,
its kinetic and potential energy, its dissipation, where the input acts and its equilibria. This one
ships nowhere else: the paper's cart-pole with a spring of stiffness ``k`` between the cart and a
wall. ``python -m derive --spec spring_cartpole.py --out DIR`` derives its Euler-Lagrange
equations with SymPy and emits its CasADi module, :func:`pendulum.load_plant` loads it, and from
there it runs through everything the built-in plants do: the equilibria and their eigenvalues, an
LQR, a simulation and a study. (``tests/test_plants.py`` checks its dynamics against the
cart-pole's under the force ``u - k x``, a closed form, and its LQR run against SciPy.)
"""

import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import pendulum
from pendulum import studies

SPEC = '''"""A cart-pole tied to a wall by a spring of stiffness k."""

import sympy as sp

from derive.plants import Parameter, PlantSpec, planar_speed2

x, theta, xdot, thetadot = sp.symbols("x theta xdot thetadot", real=True)
M, m, l, g, k = sp.symbols("M m l g k", positive=True)
beta, J = sp.symbols("beta J", nonnegative=True)
F = sp.Symbol("F", real=True)
q, v = (x, theta), (xdot, thetadot)

SPEC = PlantSpec(
    name="spring_cartpole",
    summary="a cart-pole tied to a wall by a spring",
    coordinates=q,
    velocities=v,
    angles=(theta,),
    parameters=(
        Parameter(M, "kg", 1.0, "positive", "cart mass"),
        Parameter(m, "kg", 0.5, "positive", "pendulum mass"),
        Parameter(l, "m", 0.3, "positive", "pivot to the centre of mass"),
        Parameter(g, "m/s^2", 9.81, "positive", "gravity"),
        Parameter(beta, "N s/m", 0.1, "nonnegative", "cart friction"),
        Parameter(J, "kg m^2", 0.015, "nonnegative", "pendulum inertia about its centre of mass"),
        Parameter(k, "N/m", 20.0, "positive", "spring stiffness"),
    ),
    kinetic=M * xdot**2 / 2 + m * planar_speed2((x + l * sp.sin(theta), l * sp.cos(theta)), q, v) / 2
    + J * thetadot**2 / 2,
    potential=m * g * l * (sp.cos(theta) - 1) + k * x**2 / 2,
    dissipation=beta * xdot**2 / 2,
    input=F,
    input_unit="N",
    input_meaning="the force on the cart",
    input_force=(F, 0),
    equilibria={"up": (0, 0), "down": (0, sp.pi)},
)
'''

# derive/ is the repository's derivation tool: run it from the checkout (it pins the SymPy of generated/)
root = next(p for p in (Path.cwd(), *Path.cwd().parents) if (p / "derive" / "__main__.py").is_file())
work = Path(tempfile.mkdtemp())
(work / "spring_cartpole.py").write_text(SPEC)
subprocess.run(
    [sys.executable, "-m", "derive", "--spec", str(work / "spring_cartpole.py"), "--out", str(work / "emitted")],
    cwd=root, check=True,
)  # fmt: skip
spring = pendulum.load_plant(work / "emitted" / "spring_cartpole.py")
params = spring.Params(k=35.0)
for name in spring.equilibria:
    print(name, np.round(spring.open_loop_eigenvalues(name, params), 3))

lqr = pendulum.LQR(params=params, Q=[1, 10, 1, 1], R=0.1)
run = pendulum.simulate([0.1, 0.4, 0.0, 0.0], 5.0, params=params, controller=lqr)
print(run.status, "K =", np.round(lqr.K, 2))

basin = studies.basin(
    (41, 41), settings=studies.RunSettings(params=params, controller=lqr, t_final=10.0), progress=False
)
print(f"LQR basin over theta0 x thetadot0: {float(basin.success.mean()):.1%} of {basin.success.size} starts")

fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
left.plot(run.t, run.x, label="x (m)")
left.plot(run.t, run.theta, label="theta (rad)")
left.plot(run.t, run.u / 10, label="F / 10 (N)")
left.set_xlabel("t (s)")
left.legend()
left.set_title("LQR on the spring cart-pole, from a 0.4 rad tilt", loc="left", fontsize=10)
basin.success.astype(float).plot(ax=right, x="theta0", y="thetadot0", add_colorbar=False, cmap="Greens")
right.set_title("its basin (green: converges within 10 s)", loc="left", fontsize=10)
