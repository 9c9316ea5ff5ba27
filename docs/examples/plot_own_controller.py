"""
Your own controller in CasADi
=============================

Any law ``(state[4], gains[k], params[6]) -> u`` written as a :class:`casadi.Function` goes
through every simulator and analysis when wrapped in :class:`pendulum.CasadiController`. Here: a
linear state feedback about upright, ``u = -K (x - [x_ref, 0, 0, 0])``, with ``K`` placed on the
emitted open-loop linearisation.
"""

import casadi as ca
import control
import matplotlib.pyplot as plt
import numpy as np

import pendulum

# %%
# The law, with its gains as an input: ``[K (4), x_ref]``.
state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 5), ca.SX.sym("params", 6)
u = -ca.dot(gains[:4], state - ca.vertcat(gains[4], 0, 0, 0))
law = ca.Function("linear_feedback", [state, gains, params], [u])

A, B = pendulum.open_loop_linearization("up")
K = control.place(A, B, [-2.0, -3.0, -4.0, -5.0]).ravel()
mine = pendulum.CasadiController(law, [*K, 0.5], gain_names=("Kx", "Kth", "Kxd", "Kthd", "x_ref"))
print("K =", np.round(K, 2))
print("upright eigenvalues:", np.round(pendulum.eigenvalues([0.5, 0, 0, 0], controller=mine), 3))

# %%
# A single run from a 0.3 rad tilt, and a batch of tilts in compiled C, with the same object.
traj = pendulum.simulate([0.0, 0.3, 0.0, 0.0], 6.0, controller=mine, n_points=601)
tilts = np.linspace(-0.6, 0.6, 13)
x0s = np.column_stack([np.zeros_like(tilts), tilts, np.zeros_like(tilts), np.zeros_like(tilts)])
batch = pendulum.simulate_batch(x0s, 6.0, controller=mine, n_points=601)
print(batch.counts())

fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
for states in batch.states:
    ax.plot(batch.t, states[:, 1], color="0.7", lw=0.8)
ax.plot(traj.t, traj.states[:, 1], color="C0", label="theta0 = 0.3 rad")
ax.set(xlabel="time (s)", ylabel="theta (rad)", title="angle, tilts from -0.6 to 0.6 rad")
ax.legend()
for states in batch.states:
    bx.plot(batch.t, states[:, 0], color="0.7", lw=0.8)
bx.plot(traj.t, traj.states[:, 0], color="C0")
bx.axhline(0.5, color="C3", ls="--", label="x_ref = 0.5 m")
bx.set(xlabel="time (s)", ylabel="x (m)", title="cart position")
bx.legend()
