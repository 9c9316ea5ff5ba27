"""``pendulum compare``: law (9) against the energy swing-up with an LQR catch, on the paper's two cases.

Each case is run twice, with law (9) at the paper's gains and with ``pendulum.EnergyLQR()`` at its
defaults (same plant, start and command), by the default method at its default tolerances (as
``pendulum simulate`` and the library); the metrics of each run (from the integrator's steps, not the
1 ms output grid) are printed side by side (``--json`` for scripts), and ``-o FILE`` overlays the runs
in one 4-panel figure.  ``--u-max`` clips both controllers' force.
"""

from __future__ import annotations

import argparse
import json
import math

from pendulum.commands._options import check_force_limit, figure_path
from pendulum.commands._runs import CONTROLLERS, check_t_final, run_case

#: The rows of the table: metric name, unit, format.
ROWS = (
    ("swing_up_time", "s", ".3f"),
    ("settling_time_x", "s", ".2f"),
    ("settling_time_theta", "s", ".2f"),
    ("oscillations", "", "d"),
    ("swing_reversals", "", "d"),
    ("peak_u", "N", ".1f"),
    ("peak_x", "m", ".3f"),
    ("final_error", "", ".2g"),
    ("energy_used", "J", ".1f"),
)

#: Output times per second (a 1 ms grid, as the paper-case tests and the README's numbers).
POINTS_PER_SECOND = 1000


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="law (9) vs energy swing-up + LQR catch on the paper's cases: metrics side by side, overlay figure",
        description="Run law (9) with the paper's gains and pendulum.EnergyLQR with its defaults on the paper's "
        "cases (the default method and tolerances, as everywhere) and print their metrics side by side. "
        "energy_used is the integral of |u xdot|. --u-max clips both controllers' force.",
    )
    parser.add_argument("--case", type=int, choices=(1, 2), help="only this case (default: both)")
    parser.add_argument("--t-final", type=float, default=30.0, help="end time, s (default: %(default)s, the cases')")
    parser.add_argument("-o", "--output", metavar="FILE", help="write the 4-panel overlay of all runs to FILE")
    parser.add_argument("--u-max", help="force limit, N, for both controllers (default, inf or none: no limit)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(run=run)


def compare(numbers: tuple[int, ...], t_final: float, u_max: float | None = None) -> dict:
    """Every (case, controller) run and its metrics: ``{case: {controller: (Trajectory, metrics dict)}}``."""
    from pendulum.simulation import energy_used

    n_points = math.ceil(POINTS_PER_SECOND * t_final) + 1
    out: dict = {}
    for number in numbers:
        out[number] = {}
        for key in CONTROLLERS:
            traj = run_case(number, key, t_final=t_final, n_points=n_points, u_max=u_max)
            metrics = traj.metrics().as_dict()
            metrics["energy_used"] = energy_used(traj.t, traj.states, traj.u)
            out[number][key] = (traj, metrics)
    return out


def _json_number(value):
    return None if isinstance(value, float) and math.isnan(value) else value


def run(args: argparse.Namespace) -> int:
    if args.output is not None:
        figure_path(args.output, "--output")  # before the simulations, not after them
    t_final = check_t_final(args.t_final)
    numbers = (args.case,) if args.case else (1, 2)
    args.u_max = check_force_limit(args.u_max)
    results = compare(numbers, t_final, args.u_max)
    if args.output:
        from pendulum.paper import comparison_figure

        runs = [
            (f"case {number}, {CONTROLLERS[key]}", traj)
            for number in numbers
            for key, (traj, _) in results[number].items()
        ]
        title = "law (9), paper's gains, vs energy-LQR, defaults" + (
            " (solid: case 1, dashed: case 2)" if len(numbers) == 2 else f" (case {numbers[0]})"
        )
        from pendulum._files import save_figure

        save_figure(comparison_figure(runs, title=title), args.output, dpi=120, option="--output")
    if args.json:
        from pendulum.simulation import DEFAULT_ATOL, DEFAULT_RTOL

        first = results[numbers[0]]
        report = {
            "t_final": t_final,
            "method": next(iter(first.values()))[0].method,
            "u_max": args.u_max,
            "rtol": DEFAULT_RTOL,
            "atol": DEFAULT_ATOL,
            "n_points": len(next(iter(first.values()))[0].t),
            "controllers": {traj.controller.name: _describe(traj.controller) for traj, _ in first.values()},
            "cases": {
                str(number): {
                    traj.controller.name: {name: _json_number(value) for name, value in metrics.items()}
                    for traj, metrics in results[number].values()
                }
                for number in numbers
            },
            "figure": args.output,
        }
        print(json.dumps(report, indent=2))
        return 0
    _print_table(results, numbers, t_final, args.u_max)
    if args.output:
        print(f"figure written to {args.output}")
    return 0


def _describe(controller) -> dict:
    """The controller's gains (x_ref is per case and left out)."""
    gains = dict(zip(controller.gain_names, map(float, controller.vector()), strict=True))
    gains.pop("x_ref", None)
    return {"gains": gains}


def _print_table(results: dict, numbers: tuple[int, ...], t_final: float, u_max: float | None = None) -> None:
    from pendulum.simulation import DEFAULT_ATOL, DEFAULT_RTOL

    labels = list(CONTROLLERS.values())
    first = next(iter(results[numbers[0]].values()))[0]
    basis = "steps and dense output" if first.metrics().basis == "steps" else "1 ms output grid"
    limit = "" if u_max is None else f", force limited to |u| <= {u_max:g} N"
    print(
        f"law (9) (paper's gains) vs energy-LQR (pendulum.EnergyLQR defaults); {first.method}, rtol = "
        f"{DEFAULT_RTOL:g}, atol = {DEFAULT_ATOL:g}, metrics from the {basis}, {t_final:g} s{limit}"
    )
    width = 12
    head = f"{'metric':<20} {'unit':<5}" + "".join(
        f"{f'case {n}: ' + label:>{width + 8}}" for n in numbers for label in labels
    )
    print(head)
    for name, unit, spec in ROWS:
        cells = []
        for number in numbers:
            for key in CONTROLLERS:
                value = results[number][key][1][name]
                cells.append("n/a" if isinstance(value, float) and math.isnan(value) else format(value, spec))
        print(f"{name:<20} {unit:<5}" + "".join(f"{cell:>{width + 8}}" for cell in cells))
    print("definitions: pendulum.simulation.compute_metrics; energy_used = integral of |u xdot| dt")
