"""``pendulum simulate``: one run of the closed loop, its metrics, and the paper's 4-panel figure.

``pendulum simulate --case 1 --plot fig2.png`` reproduces Fig. 2 (``--case 2``:
Fig. 3); any run is possible with ``--x0``, ``--t-final``, the gain options
and ``--params``.  Options given explicitly override those of ``--case``.
``--plant NAME --controller lqr`` runs another plant (its state in ``--x0``, its
parameters in ``--params``) under the LQR at its upright equilibrium.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings

from pendulum.commands._options import (
    check_force_limit,
    check_track_limit,
    figure_path,
    parse_assignments,
    parse_vector,
)
from pendulum.errors import InputError
from pendulum.model import GAIN_NAMES, PARAM_NAMES

# Statuses of a run that could not be computed to its end (exit status 1); the others are outcomes of the law.
_FAILED = ("failed", "non-finite")

_UNITS = {
    "swing_up_time": "s",
    "oscillations": "",
    "swing_reversals": "",
    "overshoot": "m",
    "peak_deviation": "m",
    "settling_time_x": "s",
    "settling_time_theta": "s",
    "peak_u": "N",
    "peak_x": "m",
    "peak_xdot": "m/s",
    "peak_thetadot": "rad/s",
    "final_x_error": "m",
    "final_theta_error": "rad",
    "final_error": "",
    "turns": "",
}


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "simulate",
        help="simulate the closed loop; print metrics, draw the 4-panel figure",
        description="Simulate the cart-pole under the unified controller (law (9)) and print the metrics of the run. "
        "--case 1/2 are the paper's cases (Figs. 2 and 3); other options override the case's values.",
    )
    parser.add_argument("--case", type=int, choices=(1, 2), help="the paper's case 1 (x_ref = 0) or 2 (x_ref = 3 m)")
    parser.add_argument(
        "--plant", default="cartpole",
        help="a plant of pendulum.plants() (default cartpole; double_cartpole, furuta): --x0 and --params are then "
        "its state and parameters",
    )  # fmt: skip
    parser.add_argument(
        "--controller", choices=("unified", "lqr"), default=None,
        help="unified: the paper's law (9) (the cart-pole's default); lqr: the LQR at the plant's upright "
        "equilibrium, weights --q and --r (the default of another plant)",
    )  # fmt: skip
    parser.add_argument("--q", help="LQR state weights, the diagonal of Q, comma-separated (default: all 1)")
    parser.add_argument("--r", type=float, help="LQR input weight R (default 1)")
    parser.add_argument(
        "--x0",
        help="initial state x,theta,xdot,thetadot (m, rad, m/s, rad/s), default "
        "0.01,pi,0,0; write --x0=-1,... when the first value is negative",
    )
    parser.add_argument("--t-final", type=float, help="end time, s (default 30)")
    helps = {
        "k1": "cart position gain k1, N/m",
        "k2": "gain k2 on sin(theta), N",
        "k3": "cart velocity gain k3, N s/m",
        "k4": "angular velocity gain k4, N s/rad",
        "c": "coupled-dissipation coefficient c, N s^3/(m rad^2)",
        "x_ref": "commanded cart position x_ref, m",
    }
    for name in GAIN_NAMES:
        parser.add_argument(
            f"--{name.replace('_', '-')}",
            dest=name,
            type=float,
            help=f"{helps[name]} (default: the paper's / the case's)",
        )
    parser.add_argument("--params", default="", help="plant, e.g. M=1,m=1,l=0.3 (default: the paper's)")
    from pendulum.simulation import DEFAULT_ATOL, DEFAULT_DT, DEFAULT_MAX_STEPS, DEFAULT_RTOL, METHODS

    parser.add_argument(
        "--method",
        choices=tuple(METHODS),
        default=None,
        help="integrator (default: auto, DOP853 switching to BDF where stiff, if a C compiler is found; else "
        "cvodes; the same default as the library's)",
    )
    parser.add_argument("--rtol", type=float, help=f"relative tolerance (default {DEFAULT_RTOL:g}; not rk4)")
    parser.add_argument("--atol", type=float, help=f"absolute tolerance (default {DEFAULT_ATOL:g}; not rk4)")
    parser.add_argument(
        "--max-steps", type=int, help=f"step limit of an adaptive run (default {DEFAULT_MAX_STEPS}; not rk4)"
    )
    parser.add_argument("--dt", type=float, help=f"RK4 step, s (default {DEFAULT_DT:g}; rk4 only)")
    parser.add_argument(
        "--u-max", help="force limit, N: the law's force is clipped to [-u_max, u_max] (default, inf or none: no limit)"
    )
    parser.add_argument(
        "--x-max",
        type=float,
        help="track half-length, m: the run stops, with status off-track, where |x| first exceeds it",
    )
    parser.add_argument("--n-points", type=int, help="output times (default: 200 per second, plus one)")
    parser.add_argument("--plot", metavar="FILE", help="write the 4-panel figure (x, theta, xdot, thetadot) to FILE")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    controller_name = args.controller or ("unified" if args.plant == "cartpole" else "lqr")
    if controller_name == "unified" and args.plant != "cartpole":
        raise InputError(f"--controller unified is the cart-pole's law (9); for --plant {args.plant} use lqr")
    if controller_name != "unified" or args.plant != "cartpole":
        return _run_plant(args)
    if args.q is not None or args.r is not None:
        raise InputError("--q and --r are the LQR's weights: give --controller lqr")

    from pendulum.model import STATE_NAMES, Params
    from pendulum.paper import paper_case
    from pendulum.simulation import (
        DEFAULT_ATOL,
        DEFAULT_RTOL,
        MAX_OUTPUT_VALUES,
        AccuracyWarning,
        check_output_size,
        simulate,
        tolerance_problems,
    )

    case = paper_case(args.case or 1)
    if args.plot is not None:
        figure_path(args.plot, "--plot")  # before the simulation, not after it
    x0 = parse_vector(args.x0, STATE_NAMES, "--x0") if args.x0 is not None else list(case.x0)
    t_final = args.t_final if args.t_final is not None else case.t_final
    overrides = {name: getattr(args, name) for name in GAIN_NAMES if getattr(args, name) is not None}
    controller = replace(case.controller, **overrides)
    params = Params(**parse_assignments(args.params, PARAM_NAMES, "--params")) if args.params else case.params
    if not (isinstance(t_final, float) and math.isfinite(t_final) and t_final > 0):
        raise InputError(f"--t-final must be a positive number of seconds, got {t_final!r}")
    if args.n_points is not None:
        n_points = args.n_points
    elif 200 * t_final + 1 <= MAX_OUTPUT_VALUES // 4:
        n_points = max(2, math.ceil(200 * t_final) + 1)
    else:
        raise InputError(
            f"--t-final {t_final:g} s at the default 200 output times per second is more than "
            f"{MAX_OUTPUT_VALUES // 4:.3g} output times; give --n-points"
        )
    if isinstance(n_points, bool) or n_points < 2:
        raise InputError(f"--n-points must be an integer >= 2, got {n_points}")
    check_output_size(1, n_points, what="--n-points")
    args.u_max = check_force_limit(args.u_max)
    check_track_limit(args.x_max)
    if args.method not in ("rk4", "rk4-numpy"):
        if args.dt is not None:
            raise InputError(
                "--dt applies to --method rk4 only (the adaptive methods choose their own steps; set --rtol/--atol)"
            )
        options = {
            "rtol": DEFAULT_RTOL if args.rtol is None else args.rtol,
            "atol": DEFAULT_ATOL if args.atol is None else args.atol,
            "max_steps": args.max_steps,
        }
    else:
        given = [name for name in ("rtol", "atol", "max_steps") if getattr(args, name) is not None]
        if given:
            option = "--" + given[0].replace("_", "-")
            raise InputError(f"{option} applies to the adaptive methods only (rk4 takes fixed steps; set --dt)")
        options = {"dt": args.dt}
    # The library's tolerance warnings, as this command's options name them (the same formula, its prefix "--")
    renamed = {}
    if "rtol" in options:
        tolerances = (options["rtol"], options["atol"])
        renamed = dict(zip(tolerance_problems(*tolerances), tolerance_problems(*tolerances, option="--"), strict=True))
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", AccuracyWarning)
            traj = simulate(
                x0,
                t_final,
                params=params,
                controller=controller,
                method=args.method,
                n_points=n_points,
                u_max=args.u_max,
                x_max=args.x_max,
                **options,
            )
    finally:
        for warning in caught:
            warnings.warn(renamed.get(str(warning.message), str(warning.message)), warning.category, stacklevel=1)
    off_track = traj.status == "off-track"
    message = traj.describe(option="--")  # the remedies named as this command's options
    metrics = traj.metrics()
    if args.plot:
        from pendulum.paper import response_figure

        title = (f"Case {args.case} (Fig. {case.figure}): " if args.case else "") + (
            f"x0 = [{', '.join(f'{v:g}' for v in x0)}], k = ({controller.k1:g}, {controller.k2:g}, "
            f"{controller.k3:g}, {controller.k4:g}), c = {controller.c:g}, x_ref = {controller.x_ref:g} m"
        )
        from pendulum._files import save_figure

        save_figure(response_figure(traj, title=title), args.plot, dpi=120, option="--plot")
    final = traj.states[-1]
    if args.json:
        report = {
            "case": args.case,
            "x0": x0,
            "t_final": t_final,
            "method": traj.method,
            "u_max": traj.u_max,
            "x_max": traj.x_max,
            "status": traj.status,
            "message": message,
            "t_off_track": float(traj.t[-1]) if off_track else None,
            "params": params.__dict__,
            "gains": controller.__dict__,
            "final_state": dict(zip(("x", "theta", "xdot", "thetadot"), map(float, final), strict=True)),
            "metrics": {
                k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in metrics.as_dict().items()
            },
            "plot": args.plot,
        }
        print(json.dumps(report, indent=2))
        return 0 if traj.status not in _FAILED else 1
    heading = f"case {args.case} of the paper (Fig. {case.figure})" if args.case else "simulation"
    print(f"{heading}: x0 = {x0}, t_final = {t_final:g} s, {traj.method}")
    print(f"plant: {params}")
    print(f"gains: {controller}")
    print(f"status: {message}")
    print(
        f"final state: x = {final[0]:.6g} m, theta = {final[1]:.6g} rad, xdot = {final[2]:.3g} m/s, "
        f"thetadot = {final[3]:.3g} rad/s"
    )
    basis = "the integrator's steps and dense output" if metrics.basis == "steps" else "the output grid"
    print(f"metrics (from {basis}; definitions: pendulum.simulation.compute_metrics):")
    for name, value in metrics.as_dict().items():
        text = (
            "n/a"
            if isinstance(value, float) and math.isnan(value)
            else (f"{value:.4g}" if isinstance(value, float) else str(value))
        )
        print(f"  {name:<20} {text:>12} {_UNITS[name]}")
    if args.plot:
        print(f"figure written to {args.plot}")
    if traj.status in _FAILED:  # the run could not be computed to its end: say so where errors go, exit 1
        print(f"error: {message}", file=sys.stderr)
        return 1
    return 0


def _check_run_options(args: argparse.Namespace) -> dict:
    """The integrator options of the run (the adaptive tolerances, or RK4's step), as the command names them."""
    from pendulum.simulation import DEFAULT_ATOL, DEFAULT_RTOL

    if args.method not in ("rk4", "rk4-numpy"):
        if args.dt is not None:
            raise InputError(
                "--dt applies to --method rk4 only (the adaptive methods choose their own steps; set --rtol/--atol)"
            )
        return {
            "rtol": DEFAULT_RTOL if args.rtol is None else args.rtol,
            "atol": DEFAULT_ATOL if args.atol is None else args.atol,
            "max_steps": args.max_steps,
        }
    given = [name for name in ("rtol", "atol", "max_steps") if getattr(args, name) is not None]
    if given:
        option = "--" + given[0].replace("_", "-")
        raise InputError(f"{option} applies to the adaptive methods only (rk4 takes fixed steps; set --dt)")
    return {"dt": args.dt}


def _run_plant(args: argparse.Namespace) -> int:
    """A run of any plant under its LQR at the upright equilibrium (``--controller lqr``)."""
    from pendulum.commands._options import plant_params
    from pendulum.model import LQR
    from pendulum.simulation import check_output_size, simulate

    chosen, params = plant_params(args.plant, args.params)
    if args.case is not None:
        raise InputError("--case is one of the paper's cart-pole runs under law (9); it takes no --plant or lqr")
    given = [name for name in GAIN_NAMES if getattr(args, name) is not None and name != "x_ref"]
    if given:
        raise InputError(f"--{given[0]} is a gain of law (9); the LQR's gains follow from --q and --r")
    if args.plot is not None:
        figure_path(args.plot, "--plot")
    names = chosen.state_names
    if args.x0 is None:
        raise InputError(f"--x0: give the {chosen.name} plant's initial state {','.join(names)}")
    x0 = parse_vector(args.x0, names, "--x0")
    weights = None if args.q is None else parse_vector(args.q, names, "--q")
    t_final = 10.0 if args.t_final is None else args.t_final
    if not (math.isfinite(t_final) and t_final > 0):
        raise InputError(f"--t-final must be a positive number of seconds, got {t_final!r}")
    n_points = args.n_points if args.n_points is not None else max(2, math.ceil(200 * t_final) + 1)
    if isinstance(n_points, bool) or n_points < 2:
        raise InputError(f"--n-points must be an integer >= 2, got {n_points}")
    check_output_size(1, n_points, what="--n-points")
    controller = LQR(params=params, Q=weights, R=args.r, x_ref=0.0 if args.x_ref is None else args.x_ref)
    traj = simulate(
        x0, t_final, params=params, controller=controller, method=args.method, n_points=n_points,
        u_max=check_force_limit(args.u_max), x_max=check_track_limit(args.x_max), **_check_run_options(args),
    )  # fmt: skip
    message, metrics, final = traj.describe(option="--"), traj.metrics(), traj.states[-1]
    if args.plot:
        from pendulum._figure import state_figure
        from pendulum._files import save_figure

        title = f"{chosen.name} under LQR at {controller.equilibrium!r}: {traj.status}"
        figure = state_figure(traj.t, traj.states, chosen, traj.u, title=title)
        save_figure(figure, args.plot, dpi=110, option="--plot")
    if args.json:
        report = {
            "plant": chosen.name, "controller": "lqr", "x0": x0, "t_final": t_final, "method": traj.method,
            "u_max": traj.u_max, "x_max": traj.x_max, "status": traj.status, "message": message,
            "params": {p.name: getattr(params, p.name) for p in chosen.parameters},
            "K": controller.K.ravel().tolist(), "closed_loop_eigenvalues":
                [[float(e.real), float(e.imag)] for e in controller.closed_loop_eigenvalues],
            "final_state": dict(zip(names, map(float, final), strict=True)),
            "metrics": {
                k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in metrics.as_dict().items()
            },
            "plot": args.plot,
        }  # fmt: skip
        print(json.dumps(report, indent=2))
        return 0 if traj.status not in _FAILED else 1
    print(f"{chosen.name} ({chosen.summary}): x0 = {x0}, t_final = {t_final:g} s, {traj.method}")
    print("parameters: " + ", ".join(f"{p.name} = {getattr(params, p.name):g} {p.unit}" for p in chosen.parameters))
    print(f"controller: {controller!r}")
    print(f"status: {message}")
    print("final state: " + ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, final, strict=True)))
    print(f"peak |{chosen.input_name}| = {metrics.peak_u:.4g} {chosen.input_unit}")
    if args.plot:
        print(f"figure written to {args.plot}")
    if traj.status in _FAILED:
        print(f"error: {message}", file=sys.stderr)
        return 1
    return 0
