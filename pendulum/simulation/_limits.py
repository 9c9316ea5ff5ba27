"""Documented limits on the sizes a user can ask for, checked before anything is allocated."""

from __future__ import annotations

import math

__all__ = ["MAX_OUTPUT_VALUES", "MAX_RK4_STEPS", "MAX_RUNS", "check_output_size", "check_steps"]

#: Most numbers a result may hold (runs x output times x 4 states): 2 GB of float64.
MAX_OUTPUT_VALUES = 250_000_000

#: Most fixed RK4 steps of one run (about a quarter of an hour of compiled stepping).
MAX_RK4_STEPS = 1_000_000_000

#: Most runs of one batch.
MAX_RUNS = 100_000_000


def check_output_size(runs: int, n_points: int, what: str = "n_points") -> None:
    """ValueError naming ``what`` if ``runs * n_points * 4`` numbers exceed :data:`MAX_OUTPUT_VALUES`."""
    values = runs * n_points * 4
    if values > MAX_OUTPUT_VALUES:
        raise ValueError(
            f"{what}: {runs} run(s) x {n_points} output times x 4 states is {values:.3g} numbers, "
            f"more than the limit of {MAX_OUTPUT_VALUES:.3g} (2 GB); ask for fewer output times"
        )
    if runs > MAX_RUNS:
        raise ValueError(f"{runs} runs is more than the limit of {MAX_RUNS:.3g} per batch; split the batch")


def check_steps(t_final: float, dt: float) -> int:
    """The number of RK4 steps of a run; ValueError naming ``t_final``/``dt`` above :data:`MAX_RK4_STEPS`."""
    steps = t_final / dt
    if not math.isfinite(steps) or steps > MAX_RK4_STEPS:
        raise ValueError(
            f"t_final / dt = {steps:.3g} RK4 steps, more than the limit of {MAX_RK4_STEPS:.3g}; "
            "use a larger dt or a shorter t_final"
        )
    return max(1, math.ceil(steps))
