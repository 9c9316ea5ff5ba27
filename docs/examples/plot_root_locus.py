"""
Root locus in one gain
======================

The eigenvalues of the upright linearisation as ``k2`` moves, the other gains at the paper's
values. :func:`pendulum.eigenvalues` takes a batch of gains (the first ``j`` of each row, the
rest from the controller), so the whole locus is one call; the crossing into the right
half-plane is the bound on ``k2`` of ``Delta3 > 0``.
"""

import matplotlib.pyplot as plt
import numpy as np

import pendulum
from pendulum.stability import rootlocus_figure

k2 = np.linspace(20, 300, 561)
ctrl = pendulum.Unified()
gains = np.column_stack([np.full_like(k2, ctrl.k1), k2, np.full_like(k2, ctrl.k3), np.full_like(k2, ctrl.k4)])
eig = pendulum.eigenvalues("up", gains=gains)  # (561, 4)
(edge,) = [lo for lo, hi in pendulum.admissible_intervals("k2")]

fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
points = ax.scatter(eig.real.ravel(), eig.imag.ravel(), c=np.repeat(k2, 4), s=4, cmap="viridis")
ax.axvline(0, color="k", lw=0.8)
ax.set(xlim=(-5, 1), xlabel="Re s (1/s)", ylabel="Im s (1/s)", title="upright eigenvalues, k2 from 20 to 300 N")
fig.colorbar(points, ax=ax, label="k2 (N)")
bx.plot(k2, eig.real.max(axis=1))
bx.axhline(0, color="k", lw=0.8)
bx.axvline(edge, color="C3", ls="--", label=f"Delta3 = 0 at k2 = {edge:.2f} N")
bx.axvline(ctrl.k2, color="C2", ls=":", label="paper: k2 = 140 N")
bx.set(xlabel="k2 (N)", ylabel="largest Re s (1/s)", title="slowest mode", ylim=(-0.6, 0.4))
bx.legend()

# %%
# The package's own figure of the same locus (``pendulum plot rootlocus --gain k2``):
locus = rootlocus_figure("k2", np.linspace(20, 300, 281))
