"""Stability analysis: linearisation, Descartes' rule, Routh-Hurwitz, admissible gains, gain search, regions.

The closed forms come from what derive/ emitted for a controller (law (9));
linearisation and eigenvalues at a state work for any controller.
"""

from pendulum.stability._admissible import admissible_intervals, is_admissible
from pendulum.stability._descartes import DescartesResult, descartes
from pendulum.stability._gains import DEFAULT_RANGES, MAX_SAMPLES, RANK_BY, GainSearch, search_gains
from pendulum.stability._hurwitz import (
    HurwitzResult,
    hurwitz,
    hurwitz_determinants,
    quartic_determinants,
    stable_columns,
)
from pendulum.stability._linearization import EQUILIBRIA, charpoly, eigenvalues, linearize
from pendulum.stability._regions import GAIN_UNITS, MAX_RESOLUTION, region_figure, rootlocus_figure, slice_grid

__all__ = [
    "DEFAULT_RANGES",
    "EQUILIBRIA",
    "GAIN_UNITS",
    "MAX_RESOLUTION",
    "MAX_SAMPLES",
    "RANK_BY",
    "DescartesResult",
    "GainSearch",
    "HurwitzResult",
    "admissible_intervals",
    "charpoly",
    "descartes",
    "eigenvalues",
    "hurwitz",
    "hurwitz_determinants",
    "is_admissible",
    "linearize",
    "quartic_determinants",
    "region_figure",
    "rootlocus_figure",
    "search_gains",
    "slice_grid",
    "stable_columns",
]
