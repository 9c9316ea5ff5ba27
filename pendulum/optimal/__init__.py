"""What is achievable under real limits: optimal swing-up by direct transcription (``casadi.Opti``, IPOPT).

:func:`swing_up` solves the least-time, least-force or least-effort manoeuvre of any plant between two
states at rest, under an input limit and a bound on one coordinate, by orthogonal collocation or multiple
shooting (:data:`TRANSCRIPTIONS`), and returns an :class:`OptimalTrajectory` whose :meth:`~OptimalTrajectory.verify`
re-integrates it with CVODES; :class:`TrajectoryLQR` tracks it with time-varying LQR and catches it with an LQR
at the upright; :class:`MPC` re-solves a warm-started optimal-control problem at every sample (nonlinear MPC);
:func:`best_law_gains` finds law (9)'s gains that swing up under the least force or on the shortest track.
"""

from pendulum.optimal._law_gains import LAW_OBJECTIVES, LawGains, best_law_gains
from pendulum.optimal._mpc import MPC, SOLVERS
from pendulum.optimal._swing_up import OBJECTIVES, OptimalTrajectory, swing_up
from pendulum.optimal._tracking import TrajectoryLQR
from pendulum.optimal._transcriptions import TRANSCRIPTIONS

__all__ = [
    "LAW_OBJECTIVES",
    "MPC",
    "OBJECTIVES",
    "SOLVERS",
    "TRANSCRIPTIONS",
    "LawGains",
    "OptimalTrajectory",
    "TrajectoryLQR",
    "best_law_gains",
    "swing_up",
]
