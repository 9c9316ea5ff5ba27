"""``pendulum optimize swingup``: the optimal swing-up under an input and a track limit (casadi.Opti, IPOPT).

``pendulum optimize swingup --u-max 20 --x-max 0.5 --objective time`` solves the least-time manoeuvre of the
paper's plant from hanging to upright at rest, prints the optimum, IPOPT's report and a CVODES check of the
transcription; ``--plot FILE`` draws it, ``--json`` prints it as JSON; ``--plant`` picks another plant.
"""

from __future__ import annotations

import argparse
import json


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "optimize",
        help="optimal control under real limits (optimal swing-up by direct transcription)",
        description="Optimal control by direct transcription with casadi.Opti and IPOPT.",
    )
    problems = parser.add_subparsers(dest="problem", metavar="PROBLEM", required=True)
    swing = problems.add_parser(
        "swingup",
        help="the least-time, least-force or least-effort swing-up from hanging to upright at rest",
        description="From the plant's hanging equilibrium to its upright one, at rest, under |u| <= --u-max and "
        "|coordinate| <= --x-max; prints the optimum, IPOPT's status and a CVODES re-integration of the input.",
    )
    swing.add_argument("--plant", default="cartpole", help="a plant of pendulum.plants() (default: cartpole)")
    swing.add_argument("--params", default="", help="the plant's parameters, e.g. m=0.5,l=0.4 (default: its defaults)")
    swing.add_argument("--u-max", type=float, default=20.0, help="input limit, N or N m (default 20)")
    swing.add_argument(
        "--x-max", type=float, default=None, help="bound on the first coordinate, m or rad (default: none)"
    )
    swing.add_argument("--objective", default="time", help="time, force or effort (default: time)")
    swing.add_argument("--t-final", type=float, default=None, help="fixed horizon, s (needed by force and effort)")
    swing.add_argument("--intervals", type=int, default=100, help="number of intervals (default 100)")
    swing.add_argument("--transcription", default="radau", help="radau, legendre or multiple-shooting (default: radau)")
    swing.add_argument("--plot", metavar="FILE", help="draw the optimal states and input to FILE")
    swing.add_argument("--json", action="store_true", help="print JSON instead of text")
    swing.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from pendulum.commands._options import figure_path, plant_params
    from pendulum.optimal import swing_up

    chosen, params = plant_params(args.plant, args.params)
    if args.plot:
        figure_path(args.plot, "--plot")  # before the solve, not after it
    best = swing_up(
        params=params, objective=args.objective, u_max=args.u_max, x_max=args.x_max, t_final=args.t_final,
        intervals=args.intervals, transcription=args.transcription,
    )  # fmt: skip
    check = best.verify()
    report = {
        "plant": chosen.name, "objective": best.objective, "transcription": best.transcription,
        "intervals": int(best.inputs.size), "u_max": best.u_max, "x_max": best.x_max, "value": best.value,
        "t_final": best.t_final, "peak_u": float(abs(best.inputs).max()), "ipopt": best.report, "verify": check,
    }  # fmt: skip
    if args.plot:
        _save(best, args.plot)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    unit = {"time": "s", "force": chosen.input_unit, "effort": f"({chosen.input_unit})^2 s"}[best.objective]
    print(f"{chosen.name}: least {best.objective} from hanging to upright at rest, |{chosen.input_name}| <= "
          f"{best.u_max:g} {chosen.input_unit}" + ("" if best.x_max is None else f", |{chosen.state_names[0]}| <= "
          f"{best.x_max:g}"))  # fmt: skip
    print(f"  optimum {best.value:.6g} {unit}; horizon {best.t_final:.6g} s; peak |u| {report['peak_u']:.4g}")
    print(f"  {best.transcription}, {best.inputs.size} intervals; IPOPT {best.report['status']} in "
          f"{best.report['iterations']} iterations, {best.report['solve_s']:.2f} s")  # fmt: skip
    print(f"  CVODES re-integration: state deviation {check['max_state_deviation']:.2g}, input violation "
          f"{check['max_input_violation']:.2g}, track violation {check['max_track_violation']:.2g}")  # fmt: skip
    return 0


def _save(best, path: str) -> None:
    from pendulum._figure import state_figure
    from pendulum._files import save_figure

    title = f"least {best.objective}: {best.value:.4g} ({best.transcription}, {best.inputs.size} intervals)"
    fig = state_figure(best.times, best.states, best.plant, best.inputs, input_times=best.times[:-1], title=title)
    save_figure(fig, path, dpi=110, option="--plot")
