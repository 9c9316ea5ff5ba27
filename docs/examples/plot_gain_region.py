"""
The admissible gain region
==========================

Which gains make the upright equilibrium stable and the hanging one unstable? The answer is exact
(Routh-Hurwitz on the emitted characteristic polynomials, see :doc:`/stability`), and
:func:`pendulum.stability.region_figure` draws it over a plane of two gains, the others held at
the paper's values.
"""

import numpy as np

import pendulum
from pendulum.stability import region_figure

# %%
# The ``(k2, k4)`` plane, with ``k1 = 2, k3 = 6`` as in the paper. The boundary on the left is
# the bound on ``k2`` of ``Delta3 > 0``; the paper's design (140, 60) lies well inside.
k2_k4 = region_figure("k2", "k4", x_range=(0, 300), y_range=(0, 150), resolution=121)

# %%
# The ``(k1, k3)`` plane, with ``k2 = 140, k4 = 60``.
k1_k3 = region_figure("k1", "k3", x_range=(0, 20), y_range=(0, 150), resolution=121)

# %%
# How far each gain may move alone, from :func:`pendulum.admissible_intervals`:
for gain in ("k1", "k2", "k3", "k4"):
    intervals = pendulum.admissible_intervals(gain)
    print(gain, ", ".join(f"({lo:.4g}, {hi:.4g})" for lo, hi in intervals))

# %%
# The same verdict for a batch of random gain sets (one call, no loop):
gains = np.random.default_rng(0).uniform([0, 0, 0, 0], [20, 300, 20, 150], size=(100_000, 4))
print(f"admissible: {pendulum.is_admissible(gains).mean():.1%} of the box")
