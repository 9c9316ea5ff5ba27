"""
Law (9) against energy swing-up with an LQR catch
=================================================

The standard alternative to law (9) pumps the pendulum's energy to that of upright through a
collocated partial-feedback-linearising force, then hands over to an LQR inside a level set of
its Riccati solution (:class:`pendulum.EnergyLQR`). Both run here on the paper's case 1, as
``pendulum compare`` does.
"""

import pendulum
from pendulum.paper import comparison_figure
from pendulum.simulation import energy_used

case = pendulum.paper_case(1)
controllers = {"law (9)": case.controller, "energy-LQR": pendulum.EnergyLQR(params=case.params)}
runs = []
for label, controller in controllers.items():
    traj = pendulum.simulate(
        case.x0,
        20.0,
        params=case.params,
        controller=controller,
        method="cvodes",
        rtol=1e-10,
        atol=1e-10,
        n_points=20001,
    )
    m = traj.metrics()
    print(
        f"{label:>10}: swing-up {m.swing_up_time:.3f} s, settling x {m.settling_time_x:.2f} s, "
        f"peak force {m.peak_u:.1f} N, energy {energy_used(traj.t, traj.states, traj.u):.1f} J"
    )
    runs.append((label, traj))

fig = comparison_figure(runs, title="Case 1: law (9) and the energy-LQR")
