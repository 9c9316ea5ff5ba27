"""
Force limits
============

Law (9) at the paper's gains asks for up to 443 N during the swing-up. What if the actuator
saturates? :func:`pendulum.studies.limits` reruns the swing-up from the paper's start, and a
coarse basin, for each force limit ``u_max`` (the force clipped inside the closed loop) and track
half-length; :func:`pendulum.studies.limits_figure` draws the swing-up time, the cart's travel
and the share of starts that still succeed. The runs last the studies' 30 s: over 10 s the
swing-up from hanging under 100 N and 50 N is still "unsettled", not yet failed.

The dashed lines are the optimal reference: on each track, the least peak force with which an
open-loop input found by IPOPT (:func:`pendulum.optimal.swing_up`, objective ``"force"``) swings
the pendulum up from the same start within 5 s. The gap between it and the markers is what law (9)
gives away.
"""

import numpy as np

from pendulum import studies

limited = studies.limits(
    u_max=[np.inf, 200.0, 100.0, 50.0],
    x_max=[np.inf, 2.0],
    shape=(11, 11),
    settings=studies.RunSettings(t_final=30.0),  # limits sets u_max and x_max itself: none here
    progress=False,
)
print(limited)
fig = studies.limits_figure(limited)
