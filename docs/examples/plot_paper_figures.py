"""
The paper's Figures 2 and 3
===========================

Section IV of the paper simulates law (9) with its gains ``k1=2, k2=140, k3=6, k4=60, c=3`` from
the hanging position, ``x0 = [0.01, pi, 0, 0]``: case 1 with the command ``x_ref = 0`` (Fig. 2),
case 2 with ``x_ref = 3`` m (Fig. 3). :func:`pendulum.paper_case` holds both cases and
:func:`pendulum.paper.response_figure` draws the paper's four panels.
"""

import pendulum
from pendulum.paper import response_figure

# %%
# Case 1: swing-up and return to the start. The simulation is the default method, "auto" (DOP853,
# then BDF once the run is stiff), in compiled C at ``rtol = atol = 1e-10``, kept on a 1 ms grid.
case = pendulum.paper_case(1)
traj = pendulum.simulate(
    case.x0, case.t_final, params=case.params, controller=case.controller, rtol=1e-10, atol=1e-10, n_points=30001
)
metrics = traj.metrics()
print(f"swing-up at {metrics.swing_up_time:.2f} s, peak force {metrics.peak_u:.0f} N, turns {metrics.turns}")
fig2 = response_figure(traj, title="Case 1 (the paper's Fig. 2): x_ref = 0")

# %%
# Case 2: the same start, with the cart commanded to 3 m.
case = pendulum.paper_case(2)
traj = pendulum.simulate(
    case.x0, case.t_final, params=case.params, controller=case.controller, rtol=1e-10, atol=1e-10, n_points=30001
)
print(f"final cart position {traj.states[-1, 0]:.4f} m (command {case.controller.x_ref:g} m)")
fig3 = response_figure(traj, title="Case 2 (the paper's Fig. 3): x_ref = 3 m")
