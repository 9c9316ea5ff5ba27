"""
The least-time swing-up beside law (9), under a motor and a track limit
=======================================================================

A lab rig has a track of about +-0.5 m and a motor of about 20 N. Under these limits the paper's
plant can be swung up from hanging to upright at rest in about 1.05 s: the least time, found by
Radau collocation with ``casadi.Opti`` and IPOPT (:func:`pendulum.optimal.swing_up`). Law (9) at
the paper's gains, with its force clipped at the same 20 N, runs the cart off the track 0.32 s in;
without any limit it swings up with a peak force of 443 N, and its cart travels 2.1 m over 30 s
(:doc:`../findings`). The open-loop optimum alone is not a controller: :class:`pendulum.optimal.TrajectoryLQR`
tracks it with time-varying LQR, sampled at 200 Hz under the same limits, and then balances.
"""

import math

import matplotlib.pyplot as plt
import numpy as np

import pendulum
from pendulum.optimal import TrajectoryLQR, swing_up

U_MAX, X_MAX = 20.0, 0.5
best = swing_up(u_max=U_MAX, x_max=X_MAX)  # radau, 100 intervals, least time
check = best.verify()
print(
    f"least time {best.t_final:.4f} s ({best.report['status']}, {best.report['iterations']} iterations, "
    f"{best.report['solve_s']:.2f} s); CVODES replay deviates by {check['max_state_deviation']:.1e}"
)

start = [0.01, math.pi, 0.0, 0.0]  # the paper's case 1
limited = pendulum.simulate(start, 3.0, u_max=U_MAX, x_max=X_MAX, n_points=3001)
free = pendulum.simulate(start, 3.0, n_points=3001)
tracked = pendulum.simulate(
    best.states[0], 3.0, controller=TrajectoryLQR(best), sample_time=0.005, u_max=U_MAX, x_max=X_MAX, n_points=3001
)
runs = (("law (9), 20 N, +-0.5 m", limited), ("law (9), no limits", free), ("trajectory LQR, 200 Hz", tracked))
for label, run in runs:
    print(
        f"{label}: {run.status} at t = {run.t[-1]:.3f} s, peak |u| {np.abs(run.u).max():.0f} N, "
        f"peak |x| {np.abs(run.x).max():.2f} m"
    )

fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True, layout="constrained")
steps = np.append(best.inputs, best.inputs[-1])
optimal = {"x": best.states[:, 0], "theta": best.states[:, 1]}
for ax, name, unit in zip(axes[:2], ("x", "theta"), ("m", "rad"), strict=True):
    ax.plot(best.times, optimal[name], "o-", ms=2, label=f"least time, {best.t_final:.2f} s")
    ax.plot(limited.t, getattr(limited, name), label="law (9), clipped at 20 N (leaves the track)")
    ax.plot(free.t, getattr(free, name), "--", lw=1, label="law (9), no limits")
    ax.plot(tracked.t, getattr(tracked, name), ":", lw=2, label="trajectory LQR along it, 200 Hz")
    ax.set_ylabel(f"{name} ({unit})")
axes[0].axhline(X_MAX, color="k", lw=0.6)
axes[0].axhline(-X_MAX, color="k", lw=0.6)
axes[0].set_ylim(-2.5, 2.5)
axes[2].step(best.times, steps, where="post", label="least time")
axes[2].plot(limited.t, limited.u, label="law (9), clipped")
axes[2].plot(tracked.t, tracked.u, ":", lw=2, label="trajectory LQR")
axes[2].set_ylim(-3 * U_MAX, 3 * U_MAX)
axes[2].set_ylabel("u (N)")
axes[2].set_xlabel("t (s)")
axes[0].legend(fontsize=8, loc="lower right")
fig.suptitle(f"From hanging to upright under |u| <= {U_MAX:g} N and |x| <= {X_MAX:g} m")
