"""
Basin of attraction
===================

From which initial angles and angular velocities does law (9) swing up and settle?
:func:`pendulum.studies.basin` runs a grid of starts through :func:`pendulum.simulate_batch`
(an adaptive method in compiled C) and labels each run; :func:`pendulum.studies.basin_figure`
draws it. The grid here is coarse (41 x 41) over the studies' 30 s horizon, so that it runs in a
few seconds; at this resolution the runaways show only as a few isolated cells, where the
201 x 201 grid of :doc:`/findings` draws them as thin broken curves along the edges of the two
lobes of slower swing-ups (right panel).

The horizon matters. Over 10 s the same grid shows about half of its starts "unsettled"
(``basin((41, 41), settings=RunSettings(t_final=10.0))``): nearly all of those have already swung up (the pendulum
stays above horizontal), and in most only the cart is still outside the
:class:`pendulum.Tolerance`; they converge by 30 s. "Unsettled" means still moving at the
horizon, not failed (:ref:`finding-studies` has the counts and the definitions).
"""

from pendulum import studies

settings = studies.RunSettings(t_final=30.0)  # the studies' default horizon, written out
basin = studies.basin((41, 41), settings=settings, progress=False)
print(basin)
print(basin.status.to_series().value_counts())
fig = studies.basin_figure(basin)
