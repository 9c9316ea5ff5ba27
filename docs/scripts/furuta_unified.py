"""The Furuta analogue of law (9) from hanging: a gain search, a basin and torque limits.

Every number of the section "The unified law on a Furuta pendulum" of docs/findings.rst is printed by

    .venv/bin/python docs/scripts/furuta_unified.py

(about five minutes on two cores).  The law is :class:`pendulum.FurutaUnified`,
``tau = k1 (phi - phi_ref) - k2 sin(theta) + (k3 - c thetadot^2) phidot - k4 thetadot``, on the QUBE-Servo 2
defaults of ``pendulum.plant("furuta").Params()``, with ``phi_ref = 0``.  Definitions:

- admissible: the Routh-Hurwitz conditions of the upright equilibrium hold (:func:`pendulum.is_admissible`;
  the hanging one is then unstable, since a4 there has the sign of -k1);
- the search: SEED, N_DRAWS gain sets drawn log-uniformly from the box LOW..HIGH, the admissible ones kept;
  each is simulated from HANGING for T_FINAL s (:func:`pendulum.simulate_batch`, its default method, tolerances
  and :class:`pendulum.Tolerance`, with MAX_STEPS steps allowed);
- statuses (:data:`pendulum.STATUSES`): converged when at T_FINAL ``|phi - phi_ref| <= 0.5`` rad,
  ``|wrap(theta)| <= 0.05`` rad, ``|phidot| <= 0.5`` rad/s and ``|thetadot| <= 0.5`` rad/s; diverged (stopped as a
  runaway) as soon as ``|phi - phi_ref|`` passes 100 rad or ``|phidot|`` 100 rad/s; unsettled otherwise;
- the best gains: of the converged sets, the one that converges from the most starts of the coarse grid
  (COARSE x COARSE starts, theta0 in [-pi, pi], thetadot0 in [-THETADOT_MAX, THETADOT_MAX], arm at rest at 0);
  its basin is then the GRID x GRID grid over the same box;
- torque limits: the same runs with ``|tau|`` clipped to each of TORQUE_LIMITS (``u_max``).
"""

from __future__ import annotations

import math
import time

import numpy as np

import pendulum

SEED = 19
N_DRAWS = 20_000
NAMES = ("k1", "k2", "k3", "k4", "c")
LOW = np.array([1e-5, 1e-2, 1e-3, 1e-4, 1e-7])  # N m/rad, N m, N m s/rad, N m s/rad, N m s^3/rad^3
HIGH = np.array([1.0, 10.0, 1.0, 1.0, 1e-1])
T_FINAL = 20.0
HANGING = (0.0, math.pi - 0.01, 0.0, 0.0)
MAX_STEPS = 2_000_000
TORQUE_LIMITS = (0.05, 0.1, 0.2)  # N m; 0.05 N m is the QUBE-Servo 2 stall torque at 10 V, k_t 10 V / R_m
COARSE, GRID, THETADOT_MAX = 21, 101, 20.0

PLANT = pendulum.plant("furuta")
PARAMS = PLANT.Params()
LAW = pendulum.FurutaUnified()


def draw() -> np.ndarray:
    """The admissible gain rows [k1, k2, k3, k4, c, phi_ref = 0] of the N_DRAWS log-uniform draws."""
    rng = np.random.default_rng(SEED)
    rows = np.zeros((N_DRAWS, 6))
    rows[:, :5] = 10 ** rng.uniform(np.log10(LOW), np.log10(HIGH), (N_DRAWS, 5))
    return rows[pendulum.is_admissible(rows, params=PARAMS, controller=LAW)]


def run(x0, gains: np.ndarray, **options) -> pendulum.BatchResult:
    """``simulate_batch`` over T_FINAL s on the defaults, MAX_STEPS steps allowed unless ``options`` say otherwise."""
    options.setdefault("max_steps", MAX_STEPS)
    return pendulum.simulate_batch(x0, T_FINAL, params=PARAMS, controller=LAW, gains=gains, **options)


def starts(n: int) -> np.ndarray:
    theta0, thetadot0 = np.meshgrid(np.linspace(-math.pi, math.pi, n), np.linspace(-THETADOT_MAX, THETADOT_MAX, n))
    x0 = np.zeros((n * n, 4))
    x0[:, 1], x0[:, 3] = theta0.ravel(), thetadot0.ravel()
    return x0


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    p, half = k / n, z * math.sqrt(k * (n - k) / n + z * z / 4) / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    return centre - half / (1 + z * z / n), centre + half / (1 + z * z / n)


def upright(final: np.ndarray) -> np.ndarray:
    return np.abs(pendulum.wrap_angle(final[:, 1])) <= 0.05


def main() -> None:
    start = time.perf_counter()
    gains = draw()
    print(f"search: {N_DRAWS} draws (seed {SEED}), {len(gains)} admissible; from {list(HANGING)} over {T_FINAL:g} s")
    search = run(HANGING, gains)
    print(f"  statuses: {search.counts()}")
    unsettled = search.status == "unsettled"
    print(f"  unsettled and upright at {T_FINAL:g} s: {int(np.sum(unsettled & upright(search.final)))}")
    converged = gains[search.converged]
    print(f"  converged gain sets: {len(converged)} ({100 * len(converged) / len(gains):.2f} % of the admissible)")
    for k, name in enumerate(NAMES):
        print(f"    {name}: {converged[:, k].min():.3g} .. {converged[:, k].max():.3g}")
    swings = run(HANGING, converged, n_points=20001)
    metrics = swings.metrics(basis="grid")
    for name in ("peak_u", "peak_xdot", "peak_x", "swing_up_time"):
        values = metrics[name]
        print(f"    {name}: {np.nanmin(values):.3g} .. {np.nanmax(values):.3g} (median {np.nanmedian(values):.3g})")

    without_c = gains.copy()
    without_c[:, 4] = 0.0
    print(f"  the same admissible sets with c = 0: {run(HANGING, without_c).counts()}")
    runaways = gains[search.status == "diverged"]
    free = run(HANGING, runaways, tolerance=pendulum.Tolerance(runaway=math.inf), max_steps=100_000)
    print(f"  the {len(runaways)} runaways with no runaway bound (100,000 steps): {free.counts()}")
    if free.converged.any():
        fast = run(HANGING, runaways[free.converged], n_points=20001, tolerance=pendulum.Tolerance(runaway=math.inf))
        peak = fast.metrics(basis="grid")["peak_xdot"]
        print(f"    their peak |phidot|: {np.min(peak):.3g} .. {np.max(peak):.3g} rad/s")
    for limit in TORQUE_LIMITS:
        print(f"  with |tau| <= {limit:g} N m: {run(HANGING, gains, u_max=limit).counts()}")

    coarse = starts(COARSE)
    fractions = np.array([run(coarse, row).converged.mean() for row in converged])
    best = converged[int(np.argmax(fractions))]
    order = np.argsort(fractions)[::-1]
    print(f"coarse basins ({COARSE} x {COARSE}): converged fractions, best first: {np.round(fractions[order], 3)}")
    print("best gains: " + ", ".join(f"{name}={value:.4g}" for name, value in zip(NAMES, best, strict=False)))
    hanging = run(HANGING, best, n_points=20001)
    m = hanging.metrics(basis="grid")
    print(f"  from hanging: {hanging.status[0]}, swing-up at {m['swing_up_time'][0]:.3g} s, peak |tau| "
          f"{m['peak_u'][0]:.3g} N m, peak |phi| {m['peak_x'][0]:.3g} rad, "
          f"peak |phidot| {m['peak_xdot'][0]:.3g} rad/s")  # fmt: skip
    for limit in TORQUE_LIMITS:
        print(f"  with |tau| <= {limit:g} N m: {run(HANGING, best, u_max=limit).status[0]}")
    grid = starts(GRID)
    basin = run(grid, best)
    counts = basin.counts()
    k = counts["converged"]
    lo, hi = wilson(k, len(grid))
    print(f"basin ({GRID} x {GRID}, theta0 in [-pi, pi], thetadot0 in [-{THETADOT_MAX:g}, {THETADOT_MAX:g}] rad/s): "
          f"{counts}; converged {100 * k / len(grid):.2f} % (95 % Wilson {100 * lo:.2f}-{100 * hi:.2f} %)")  # fmt: skip
    near = np.abs(pendulum.wrap_angle(grid[:, 1] - math.pi)) <= math.pi / 4
    slow = np.abs(grid[:, 3]) <= 5.0
    inside = near & slow
    print(f"  starts within pi/4 of hanging and |thetadot0| <= 5 rad/s: {int(basin.converged[inside].sum())} of "
          f"{int(inside.sum())} converge")  # fmt: skip
    limited = run(grid, best, u_max=TORQUE_LIMITS[-1]).counts()
    print(f"  the same grid with |tau| <= {TORQUE_LIMITS[-1]:g} N m: {limited}")
    print(f"done in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
