"""``pendulum optimize swingup``: the optimal swing-up under an input and a track limit (casadi.Opti, IPOPT).

``pendulum optimize swingup --u-max 20 --x-max 0.5 --objective time`` solves the least-time manoeuvre of the
paper's plant from hanging to upright at rest, prints the optimum, IPOPT's report and a CVODES check of the
transcription; ``--plot FILE`` draws it, ``--json`` prints it as JSON; ``--plant`` picks another plant.

``pendulum optimize gains --objective force --x-max 0.5`` finds the gains of law (9) that swing the paper's
cart-pole up from hanging with the least force on a +-0.5 m track (``--objective track --u-max 20``: on the
shortest track under 20 N), admissible at upright, by :func:`pendulum.optimal.best_law_gains`; it prints the
gains, the optimum, IPOPT's report of each start and the verifying simulation.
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

    gains = problems.add_parser(
        "gains",
        help="the gains of law (9) that swing up with the least force, or on the shortest track",
        description="The gains k1, k2, k3, k4, c of law (9) (x_ref = 0), admissible at upright, whose unclipped "
        "closed loop swings the cart-pole up from hanging with the least peak |u| on the track --x-max "
        "(--objective force) or the least peak |x| under --u-max (--objective track); several starts, the best "
        "kept, verified by a 30 s simulation.",
    )
    gains.add_argument("--objective", default="force", help="force or track (default: force)")
    gains.add_argument("--u-max", default=None, help="force limit, N (needed by track; a cap for force)")
    gains.add_argument("--x-max", default=None, help="track half-length, m (needed by force; a cap for track)")
    gains.add_argument(
        "--params", default="", help="the cart-pole's parameters, e.g. m=0.5,l=0.4 (default: the paper's)"
    )
    gains.add_argument(
        "--n-random", type=int, default=4, help="random admissible starts after the paper's gains (default 4)"
    )
    gains.add_argument("--seed", type=int, default=0, help="seed of the random starts (default 0)")
    gains.add_argument("--intervals", type=int, default=200, help="intervals of the swing-up phase (default 200)")
    gains.add_argument("--settle-intervals", type=int, default=60, help="intervals of the settling phase (default 60)")
    gains.add_argument("--transcription", default="radau", help="radau, legendre or multiple-shooting (default: radau)")
    gains.add_argument("--json", action="store_true", help="print JSON instead of text")
    gains.set_defaults(run=run_gains)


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


def run_gains(args: argparse.Namespace) -> int:
    from pendulum.commands._options import check_force_limit, plant_params
    from pendulum.errors import InputError
    from pendulum.optimal import LAW_OBJECTIVES, TRANSCRIPTIONS, best_law_gains

    # every option is checked here, so that an error names it as typed (not best_law_gains's argument)
    if args.objective not in LAW_OBJECTIVES:
        raise InputError(f"--objective must be one of {', '.join(LAW_OBJECTIVES)}, got {args.objective!r}")
    if args.transcription not in TRANSCRIPTIONS:
        raise InputError(f"--transcription must be one of {', '.join(TRANSCRIPTIONS)}, got {args.transcription!r}")
    u_max = check_force_limit(args.u_max, "--u-max")
    x_max = None if args.x_max is None else _track(args.x_max)
    if args.objective == "force" and x_max is None:
        raise InputError("--x-max: --objective force needs the track half-length, m (e.g. --x-max 0.5)")
    if args.objective == "track" and u_max is None:
        raise InputError("--u-max: --objective track needs the force limit, N (e.g. --u-max 20)")
    for option, value, low in (("--intervals", args.intervals, 2), ("--settle-intervals", args.settle_intervals, 1),
                               ("--n-random", args.n_random, 0), ("--seed", args.seed, 0)):  # fmt: skip
        if value < low:
            raise InputError(f"{option} must be an integer >= {low}, got {value}")
    _, params = plant_params("cartpole", args.params)
    best = best_law_gains(
        params=params, objective=args.objective, u_max=u_max, x_max=x_max, n_random=args.n_random, seed=args.seed,
        intervals=args.intervals, settle_intervals=args.settle_intervals, transcription=args.transcription,
    )  # fmt: skip
    report = {
        "objective": best.objective, "value": best.value, "gains": best.gains, "u_max": best.u_max,
        "x_max": best.x_max, "t_swing": best.t_swing, "t_final": best.t_final,
        "ipopt": {k: v for k, v in best.report.items() if k != "starts"}, "starts": best.report["starts"],
        "verification": best.verification,
    }  # fmt: skip
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    check = best.verification
    what = (f"least force on |x| <= {best.x_max:g} m: {best.value:.6g} N" if best.objective == "force"
            else f"least track under |u| <= {best.u_max:g} N: |x| <= {best.value:.6g} m")  # fmt: skip
    print(f"law (9) from hanging to upright, {what}")
    print("  gains " + ", ".join(f"{name} = {value:.6g}" for name, value in best.gains.items()) + ", x_ref = 0")
    print(f"  upright reached by T = {best.t_final:.4g} s (swing-up phase {best.t_swing:.4g} s); IPOPT "
          f"{best.report['status']} in {best.report['iterations']} iterations, {best.report['solve_s']:.2f} s, "
          f"constraint violation {best.report['max_violation']:.2g}, from start {best.report['start']}")  # fmt: skip
    for start in best.report["starts"]:
        print(f"  start {start['name']}: {start['status']}, optimum {start['value']:.6g}, verified {start['verified']}")
    print(f"  verification ({check['t_final']:g} s simulation): {check['status']}, peak |u| {check['peak_u']:.5g} N, "
          f"peak |x| {check['peak_x']:.5g} m, {'ok' if check['ok'] else 'NOT within the limits'}")  # fmt: skip
    return 0


def _track(raw: str) -> float | None:
    """``--x-max`` as a positive track half-length in m, or None for inf/none (no track)."""
    from pendulum._validate import limit
    from pendulum.errors import InputError

    text = raw.strip().lower()
    if text in ("inf", "+inf", "none"):
        return None
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"--x-max must be a positive track half-length in m, or inf/none, got {raw!r}") from None
    return limit("", "--x-max", value, unit="m", allow_inf=False)


def _save(best, path: str) -> None:
    from pendulum._figure import state_figure
    from pendulum._files import save_figure

    title = f"least {best.objective}: {best.value:.4g} ({best.transcription}, {best.inputs.size} intervals)"
    fig = state_figure(best.times, best.states, best.plant, best.inputs, input_times=best.times[:-1], title=title)
    save_figure(fig, path, dpi=110, option="--plot")
