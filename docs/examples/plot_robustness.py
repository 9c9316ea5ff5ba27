"""
Robustness to the plant
=======================

The gains fixed at the paper's, the plant varied: :func:`pendulum.studies.robustness` sweeps the
cart mass ``M``, pendulum mass ``m`` and length ``l`` by +-50 % around the paper's plant and
compares the local verdict (:func:`pendulum.is_admissible`) with the simulated swing-up from the
paper's start. A 7 x 7 x 7 grid here, over the studies' 30 s horizon: over 10 s about half of
these plants are still "unsettled" although every one of those has swung up, and the figure would
paint them as failures. The few plants that do fail sit at the shortest and the longest ``l``, as
the two clusters of the 21 x 21 x 21 study of :ref:`finding-studies` do.
"""

from pendulum import studies

robust = studies.robustness(7, settings=studies.RunSettings(t_final=30.0), progress=False)
print(robust)
fig = studies.robustness_figure(robust)
