"""
Basin of attraction
===================

From which initial angles and angular velocities does law (9) swing up and settle?
:func:`pendulum.studies.basin` runs a grid of starts through :func:`pendulum.simulate_batch`
(adaptive DOPRI5 in compiled C) and labels each run; :func:`pendulum.studies.basin_figure`
draws it. The grid here is coarse (41 x 41, 10 s) so that it runs in seconds; the thin bands
of runaways near the hanging position are what the 10,000-angle sweep of :doc:`/findings` counts.
"""

from pendulum import studies

basin = studies.basin((41, 41), t_final=10.0, progress=False)
print(basin)
fig = studies.basin_figure(basin)
