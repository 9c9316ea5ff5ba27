"""
Robustness to the plant
=======================

The gains fixed at the paper's, the plant varied: :func:`pendulum.studies.robustness` sweeps the
cart mass ``M``, pendulum mass ``m`` and length ``l`` by +-50 % around the paper's plant and
compares the local verdict (:func:`pendulum.is_admissible`) with the simulated swing-up from the
paper's start. A 7 x 7 x 7 grid over 10 s here.
"""

from pendulum import studies

robust = studies.robustness(7, t_final=10.0, progress=False)
print(robust)
fig = studies.robustness_figure(robust)
