"""``pendulum compare``: controllers side by side, on the paper's cases, under limits, or on another plant.

Three comparisons, each printed as a table (``--json`` for scripts):

- the paper's two cases (the default): law (9) at the paper's gains against ``pendulum.EnergyLQR()`` at its
  defaults (same plant, start and command), by the default method at its default tolerances (as
  ``pendulum simulate`` and the library); the metrics of each run (from the integrator's steps, not the 1 ms
  output grid) side by side, and ``-o FILE`` overlays the runs in one 4-panel figure.  ``--u-max`` clips both
  controllers' force.
- under limits (``--u-max U --x-max X``, issue 20 item 5): from case 1's start, four controllers on a force
  limit and a track: law (9), the energy-LQR, trajectory LQR along the least-time swing-up planned within a
  margin of the limits, and NMPC; the last two sampled (a zero-order hold, at the rates of
  :data:`pendulum.commands._runs.SAMPLE_TIMES`).  Each is designed on the nominal model and also run on a plant
  whose m, and then whose l, is ``--model-error`` (default 0.2) above it.  A run that leaves the track is a
  row with status "off-track", not an error.
- another plant (``--plant NAME``, issue 19 item 6): its controllers (the Furuta pendulum's two swing-ups
  from 0.01 rad off hanging; another plant's LQR from a 0.1 rad tilt) under its own ``--params``.
"""

from __future__ import annotations

import argparse
import json
import math

from pendulum.commands._options import (
    check_force_limit,
    check_model_error,
    check_track_limit,
    figure_path,
    parse_assignments,
    plant_params,
)
from pendulum.commands._runs import (
    CONTROLLERS,
    LIMIT_CONTROLLERS,
    PLAN_INTERVALS,
    PLAN_MARGIN,
    PLANT_CONTROLLERS,
    SAMPLE_TIMES,
    TRACKER_Q,
    TRACKER_R,
    check_t_final,
    default_start,
    limit_controller,
    model_errors,
    plant_controller,
    plant_keys,
    run_case,
    track_unit,
)
from pendulum.errors import InputError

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

#: The default horizon, s: the paper's cases run 30 s; a swing-up under limits takes ~1 s and its catch a few.
T_FINAL = {"cases": 30.0, "limits": 10.0, "plant": 10.0}

#: The default model error under limits: the plant's m, and then its l, 20 % above the model's.
MODEL_ERROR = 0.2


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="controllers side by side: the paper's cases, under --u-max/--x-max limits (with model error), or "
        "another --plant",
        description="Run law (9) with the paper's gains and pendulum.EnergyLQR with its defaults on the paper's "
        "cases (the default method and tolerances, as everywhere) and print their metrics side by side. "
        "energy_used is the integral of |u xdot|. --u-max alone clips both controllers' force. "
        "--u-max with --x-max compares four controllers from case 1's start under those limits: law (9), the "
        "energy-LQR, trajectory LQR (sampled at 500 Hz) and NMPC (sampled at 50 Hz), each designed on the nominal "
        "model and run on it and on plants --model-error off it. --plant NAME compares another plant's controllers.",
    )
    parser.add_argument(
        "--plant", default="cartpole",
        help="a plant of pendulum.plants() (default cartpole; furuta: its energy-LQR and unified law from 0.01 rad "
        "off hanging; double_cartpole: its LQR from a 0.1 rad tilt)",
    )  # fmt: skip
    parser.add_argument(
        "--params", default="",
        help="the plant's parameters, e.g. m=1.2,l=0.36 (default: the paper's; with --plant, its own); "
        "the controllers are designed for them",
    )  # fmt: skip
    parser.add_argument(
        "--case", type=int, choices=(1, 2), help="only this case of the cart-pole's (default: both; under limits: 1)"
    )
    parser.add_argument(
        "--t-final", type=float, default=None,
        help=f"end time, s (default: {T_FINAL['cases']:g}, the cases'; {T_FINAL['limits']:g} under --x-max and "
        "with another --plant)",
    )  # fmt: skip
    parser.add_argument(
        "-o", "--output", metavar="FILE", help="write the 4-panel overlay of the cart-pole's runs to FILE"
    )
    parser.add_argument(
        "--u-max",
        help="force limit, N (a torque in N m for furuta), for every controller (default, inf or none: no limit)",
    )
    parser.add_argument(
        "--x-max", type=float,
        help="track half-length, m (the arm's angle, rad, for furuta): a run stops, status off-track, where it "
        "leaves; on the cart-pole, with --u-max, the comparison under limits",
    )  # fmt: skip
    parser.add_argument(
        "--model-error", type=float, metavar="FRACTION",
        help=f"under limits: also run each controller, designed on the model, on plants with m and then l times "
        f"1 + FRACTION (J = m l^2 / 3 follows; default {MODEL_ERROR:g}; 0: the model alone)",
    )  # fmt: skip
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(run=run)


def compare(numbers: tuple[int, ...], t_final: float, u_max: float | None = None, params=None) -> dict:
    """Every (case, controller) run and its metrics: ``{case: {controller: (Trajectory, metrics dict)}}``.

    ``params`` is the plant (default: the cases'), that the energy-LQR is designed for."""
    from pendulum.simulation import energy_used

    n_points = math.ceil(POINTS_PER_SECOND * t_final) + 1
    out: dict = {}
    for number in numbers:
        out[number] = {}
        for key in CONTROLLERS:
            traj = run_case(number, key, t_final=t_final, n_points=n_points, u_max=u_max, params=params)
            metrics = traj.metrics().as_dict()
            metrics["energy_used"] = energy_used(traj.t, traj.states, traj.u)
            out[number][key] = (traj, metrics)
    return out


def compare_under_limits(
    *, u_max: float, x_max: float, model_error: float = MODEL_ERROR, t_final: float = T_FINAL["limits"], given=None
) -> dict:
    """The cart-pole's controllers of :data:`~pendulum.commands._runs.LIMIT_CONTROLLERS` from case 1's start under
    ``|u| <= u_max`` (N) on a track ``|x| <= x_max`` (m), each designed on the nominal model, on every plant of
    :func:`~pendulum.commands._runs.model_errors`.

    Parameters
    ----------
    u_max, x_max : float
        The limits (positive, finite): the simulation's, and the ones the trajectory LQR's plan and the NMPC
        respect.
    model_error : float
        The plants' m and l are ``1 + model_error`` times the model's (0: the model alone).
    t_final : float
        The horizon of every run, s.
    given : dict of str to float, optional
        The model's parameters that differ from the paper's (``--params``).

    Returns
    -------
    dict
        ``{"x0": case 1's start, "plants": {label: Params}, "controllers": {name: controller or None},
        "plan_error": message or None, "runs": {label: {name: (Trajectory or None, metrics dict)}}}``; a controller
        that could not be built (a plan IPOPT did not find) is None, its runs None with status "failed".
    """
    from pendulum.paper import paper_case
    from pendulum.simulation import simulate

    given = {} if given is None else dict(given)
    plants = model_errors(given, model_error)
    nominal = plants["nominal"]
    x0 = paper_case(1).x0
    n_points = math.ceil(POINTS_PER_SECOND * t_final) + 1
    controllers, plan_error = {}, None
    for name in LIMIT_CONTROLLERS:
        try:
            controllers[name] = limit_controller(name, params=nominal, u_max=u_max, x_max=x_max, x0=x0)
        except InputError as error:  # only the plan can fail (IPOPT found no swing-up within the margins)
            controllers[name], plan_error = None, str(error)
    runs: dict = {}
    for label, params in plants.items():
        runs[label] = {}
        for name, controller in controllers.items():
            if controller is None:
                runs[label][name] = (None, _failed(f"no plan to track: {plan_error}"))
                continue
            if name == "mpc" and label != "nominal":  # a fresh one: it keeps its plan and log from run to run
                controller = limit_controller(name, params=nominal, u_max=u_max, x_max=x_max, x0=x0)
            traj = simulate(
                x0, t_final, params=params, controller=controller, n_points=n_points, u_max=u_max, x_max=x_max,
                sample_time=SAMPLE_TIMES.get(name),
            )  # fmt: skip
            runs[label][name] = (traj, _limit_metrics(traj))
    return {"x0": list(x0), "plants": plants, "controllers": controllers, "plan_error": plan_error, "runs": runs}


def _limit_metrics(traj) -> dict:
    """What a comparison under limits reports of one run: its status and where it ended, swing-up time, peak
    force, travel, energy; for a sampled controller its rate and compute time, for the NMPC its failed solves."""
    import numpy as np

    from pendulum.simulation import energy_used

    metrics = traj.metrics()
    out = {
        "status": traj.status,
        "message": traj.message,
        "t_end": float(traj.t[-1]),
        "swing_up_time": metrics.swing_up_time,
        "peak_u": metrics.peak_u,
        "peak_x": metrics.peak_x,
        "energy_used": energy_used(traj.t, traj.states, traj.u),
    }
    if traj.info.get("sample_time") is not None:
        compute = np.asarray(traj.info["controller_s"], dtype=float)
        later = compute[1:] if compute.size > 1 else compute  # the first sample also plans (NMPC: ~2 s)
        out.update(
            sample_time=float(traj.info["sample_time"]),
            samples=int(traj.info["samples"]),
            compute_first_s=float(compute[0]),
            compute_median_s=float(np.median(later)),
            compute_max_s=float(later.max()),
        )
    failures = getattr(traj.controller, "failures", None)
    if failures is not None:
        out["solver_failures"] = int(failures)
    return out


def _failed(message: str) -> dict:
    """The row of a controller that could not be built: status "failed", no metrics."""
    nan = math.nan
    return {"status": "failed", "message": message, "t_end": 0.0, "swing_up_time": nan, "peak_u": nan,
            "peak_x": nan, "energy_used": nan}  # fmt: skip


def compare_plant(chosen, params, *, t_final: float, u_max: float | None = None, x_max: float | None = None) -> dict:
    """The runs of ``pendulum compare --plant``: each controller of :func:`~pendulum.commands._runs.plant_keys`,
    designed for ``params``, from the plant's default start: ``{"x0": ..., "runs": {key: (Trajectory, metrics)}}``."""
    from pendulum.simulation import energy_used, simulate

    keys = plant_keys(chosen)
    x0 = default_start(chosen, keys[0])  # the plant's controllers all swing up, or all balance
    n_points = math.ceil(POINTS_PER_SECOND * t_final) + 1
    runs = {}
    for key in keys:
        controller = plant_controller(chosen, params, key)
        traj = simulate(x0, t_final, params=params, controller=controller, n_points=n_points, u_max=u_max, x_max=x_max)
        metrics = {"status": traj.status, "message": traj.message, "t_end": float(traj.t[-1])}
        metrics.update(traj.metrics().as_dict())
        metrics["energy_used"] = energy_used(traj.t, traj.states, traj.u, roles=chosen.roles)
        runs[key] = (traj, metrics)
    return {"x0": x0, "runs": runs}


def _json_number(value):
    return None if isinstance(value, float) and math.isnan(value) else value


def run(args: argparse.Namespace) -> int:
    if args.output is not None:
        figure_path(args.output, "--output")  # before the simulations, not after them
    chosen, params = plant_params(args.plant, args.params)
    if chosen.name != "cartpole":
        return _run_plant(args, chosen, params)
    if args.x_max is not None:
        return _run_limits(args)
    if args.model_error is not None:
        raise InputError(
            "--model-error is for the comparison under limits: give --u-max and --x-max too (e.g. --u-max 20 "
            "--x-max 0.5), or leave out --model-error"
        )
    t_final = check_t_final(T_FINAL["cases"] if args.t_final is None else args.t_final)
    numbers = (args.case,) if args.case else (1, 2)
    args.u_max = check_force_limit(args.u_max)
    plant = params if args.params else None
    results = compare(numbers, t_final, args.u_max, params=plant)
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
        from dataclasses import asdict

        from pendulum.simulation import DEFAULT_ATOL, DEFAULT_RTOL

        first = results[numbers[0]]
        report = {
            "t_final": t_final,
            "method": next(iter(first.values()))[0].method,
            "u_max": args.u_max,
            "rtol": DEFAULT_RTOL,
            "atol": DEFAULT_ATOL,
            "n_points": len(next(iter(first.values()))[0].t),
            "params": asdict(next(iter(first.values()))[0].params),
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


def _run_limits(args: argparse.Namespace) -> int:
    """``pendulum compare --u-max U --x-max X``: the four controllers under the limits, with a model error."""
    from dataclasses import asdict

    from pendulum.model import PARAM_NAMES

    x_max = check_track_limit(args.x_max)
    u_max = check_force_limit(args.u_max)
    if u_max is None:
        raise InputError(
            "--x-max: the comparison under limits needs a finite force limit too: give --u-max (e.g. --u-max 20)"
        )
    if args.case == 2:
        raise InputError(
            "--case 2 (x_ref = 3 m) is not compared under limits: --x-max runs case 1's swing-up to x = 0 "
            "(leave out --case)"
        )
    model_error = check_model_error(MODEL_ERROR if args.model_error is None else args.model_error)
    t_final = check_t_final(T_FINAL["limits"] if args.t_final is None else args.t_final)
    given = parse_assignments(args.params, PARAM_NAMES, "--params")
    start = 0.01  # case 1's x0[0]
    if not x_max > start:
        raise InputError(f"--x-max {x_max:g} m: case 1 starts at x = {start:g} m; give a longer track")
    results = compare_under_limits(u_max=u_max, x_max=x_max, model_error=model_error, t_final=t_final, given=given)
    if args.output:
        from pendulum._files import save_figure
        from pendulum.paper import comparison_figure

        nominal = results["runs"]["nominal"]
        runs = [(LIMIT_CONTROLLERS[name], traj) for name, (traj, _) in nominal.items() if traj is not None]
        title = f"under |u| <= {u_max:g} N, |x| <= {x_max:g} m, the nominal plant"
        save_figure(comparison_figure(runs, title=title), args.output, dpi=120, option="--output")
    if args.json:
        report = {
            "plant": "cartpole",
            "t_final": t_final,
            "u_max": u_max,
            "x_max": x_max,
            "model_error": model_error,
            "x0": results["x0"],
            "n_points": math.ceil(POINTS_PER_SECOND * t_final) + 1,
            "controllers": {
                name: _describe_limited(name, controller, results["plan_error"])
                for name, controller in results["controllers"].items()
            },
            "plants": {label: {"params": asdict(params)} for label, params in results["plants"].items()},
            "runs": {
                label: {
                    name: {key: _json_number(value) for key, value in metrics.items()}
                    for name, (_, metrics) in by_name.items()
                }
                for label, by_name in results["runs"].items()
            },
            "figure": args.output,
        }
        print(json.dumps(report, indent=2))
        return 0
    _print_limits(results, u_max=u_max, x_max=x_max, t_final=t_final, model_error=model_error, given=given)
    if args.output:
        print(f"figure written to {args.output}")
    return 0


def _run_plant(args: argparse.Namespace, chosen, params) -> int:
    """``pendulum compare --plant NAME``: that plant's controllers side by side."""
    from dataclasses import asdict

    name = chosen.name
    if args.case is not None:
        raise InputError(
            f"--case is one of the paper's cart-pole runs; compare --plant {name} runs from its own start "
            "(leave out --case)"
        )
    if args.model_error is not None:
        raise InputError(f"--model-error is the cart-pole's comparison under limits; leave it out with --plant {name}")
    if args.output is not None:
        raise InputError(
            f"--output draws the cart-pole's 4 panels; leave it out with --plant {name} (pendulum animate --plant "
            f"{name} draws its runs)"
        )
    t_final = check_t_final(T_FINAL["plant"] if args.t_final is None else args.t_final)
    u_max, x_max = check_force_limit(args.u_max), check_track_limit(args.x_max)
    results = compare_plant(chosen, params, t_final=t_final, u_max=u_max, x_max=x_max)
    runs = results["runs"]
    if args.json:
        from pendulum.simulation import DEFAULT_ATOL, DEFAULT_RTOL

        first = next(iter(runs.values()))[0]
        report = {
            "plant": name,
            "params": asdict(params),
            "x0": results["x0"],
            "t_final": t_final,
            "u_max": u_max,
            "x_max": x_max,
            "method": first.method,
            "rtol": DEFAULT_RTOL,
            "atol": DEFAULT_ATOL,
            "n_points": len(first.t),
            "controllers": {
                traj.controller.name: {"label": PLANT_CONTROLLERS[key], **_describe(traj.controller)}
                for key, (traj, _) in runs.items()
            },
            "runs": {
                traj.controller.name: {key: _json_number(value) for key, value in metrics.items()}
                for traj, metrics in runs.values()
            },
        }
        print(json.dumps(report, indent=2))
        return 0
    _print_plant(chosen, results, t_final=t_final, u_max=u_max, x_max=x_max)
    return 0


def _describe(controller) -> dict:
    """The controller's gains (x_ref is per case and left out)."""
    gains = dict(zip(controller.gain_names, map(float, controller.vector()), strict=True))
    gains.pop("x_ref", None)
    return {"gains": gains}


def _describe_limited(name: str, controller, plan_error: str | None) -> dict:
    """How a controller under limits is made: its gains, or its plan and weights, or its horizon; its rate."""
    sample_time = SAMPLE_TIMES.get(name)
    out = {"label": LIMIT_CONTROLLERS[name], "sampled": sample_time is not None, "sample_time": sample_time}
    if name in ("unified", "energy_lqr"):
        out.update(_describe(controller))
    elif name == "trajectory_lqr":
        plan = {"u_max_fraction": PLAN_MARGIN["u_max"], "x_max_fraction": PLAN_MARGIN["x_max"],
                "objective": "time", "intervals": PLAN_INTERVALS}  # fmt: skip
        if controller is None:
            plan["error"] = plan_error
        else:
            plan.update(u_max=controller.trajectory.u_max, x_max=controller.trajectory.x_max,
                        t_final=float(controller.t_final))  # fmt: skip
        out.update(plan=plan, Q=list(TRACKER_Q), R=TRACKER_R)
    else:
        out.update(horizon=controller.horizon, intervals=controller.intervals, solver=controller.solver,
                   Q=[float(q) for q in controller.Q.diagonal()], R=float(controller.R))  # fmt: skip
    return out


def _cell(value, spec: str) -> str:
    return "n/a" if isinstance(value, float) and math.isnan(value) else format(value, spec)


def _print_table(results: dict, numbers: tuple[int, ...], t_final: float, u_max: float | None = None) -> None:
    from pendulum.model import Params
    from pendulum.simulation import DEFAULT_ATOL, DEFAULT_RTOL

    labels = list(CONTROLLERS.values())
    first = next(iter(results[numbers[0]].values()))[0]
    basis = "steps and dense output" if first.metrics().basis == "steps" else "1 ms output grid"
    limit = "" if u_max is None else f", force limited to |u| <= {u_max:g} N"
    plant = "" if first.params == Params() else f", plant {first.params}"
    print(
        f"law (9) (paper's gains) vs energy-LQR (pendulum.EnergyLQR defaults); {first.method}, rtol = "
        f"{DEFAULT_RTOL:g}, atol = {DEFAULT_ATOL:g}, metrics from the {basis}, {t_final:g} s{limit}{plant}"
    )
    width = 12
    head = f"{'metric':<20} {'unit':<5}" + "".join(
        f"{f'case {n}: ' + label:>{width + 8}}" for n in numbers for label in labels
    )
    print(head)
    for name, unit, spec in ROWS:
        cells = [_cell(results[number][key][1][name], spec) for number in numbers for key in CONTROLLERS]
        print(f"{name:<20} {unit:<5}" + "".join(f"{cell:>{width + 8}}" for cell in cells))
    print("definitions: pendulum.simulation.compute_metrics; energy_used = integral of |u xdot| dt")


def _ms(seconds: float) -> str:
    """A compute time in ms, with two significant digits and no exponent."""
    ms = 1e3 * seconds
    return f"{ms:.2g}" if ms < 100 else f"{ms:.0f}"


def _status(metrics: dict) -> str:
    """The status of a run as a table shows it: where it stopped, if it stopped early."""
    status = metrics["status"]
    if status in ("off-track", "diverged", "non-finite"):
        return f"{status} at {metrics['t_end']:.2f} s"
    return "failed (no plan)" if status == "failed" else status


def _print_limits(results: dict, *, u_max: float, x_max: float, t_final: float, model_error: float, given) -> None:
    """The table of :func:`compare_under_limits`: one row per plant and controller."""
    nominal = results["plants"]["nominal"]
    x0 = ", ".join(f"{v:.4g}" for v in results["x0"])
    changed = ", ".join(f"{name} = {value:g}" for name, value in given.items())
    model = f"the cart-pole with {changed}" if given else "the paper's cart-pole"
    print(
        f"under limits: |u| <= {u_max:g} N, |x| <= {x_max:g} m; from case 1's start [{x0}] to upright at x = 0, "
        f"{t_final:g} s"
    )
    errors = [label for label in results["plants"] if label != "nominal"]
    follows = "" if "J" in given else " (J = m l^2 / 3 follows)"
    print(
        f"every controller designed on the nominal model ({model}: M = {nominal.M:g} kg, m = {nominal.m:g} kg, "
        f"l = {nominal.l:g} m, J = {nominal.J:g} kg m^2); "
        + (f"the plant also {' and '.join(errors)}{follows}" if errors else "no model error (--model-error 0)")
    )
    rates = ", ".join(f"{LIMIT_CONTROLLERS[name]} at {1 / dt:g} Hz" for name, dt in SAMPLE_TIMES.items())
    continuous = ", ".join(LIMIT_CONTROLLERS[name] for name in LIMIT_CONTROLLERS if name not in SAMPLE_TIMES)
    print(f"continuous feedback: {continuous}; sampled (zero-order hold): {rates}")
    tracker, mpc = results["controllers"]["trajectory_lqr"], results["controllers"]["mpc"]
    plan = (
        f"least-time plan at {PLAN_MARGIN['u_max']:g} u_max and {PLAN_MARGIN['x_max']:g} x_max "
        f"({tracker.t_final:.3f} s, {PLAN_INTERVALS} intervals)" if tracker is not None
        else "no plan found within the margins (below)"
    )  # fmt: skip
    print(
        f"law (9): the paper's gains; energy-LQR: its defaults; trajectory LQR: {plan}, Q = diag"
        f"({', '.join(f'{q:g}' for q in TRACKER_Q)}), R = {TRACKER_R:g}; NMPC: horizon {mpc.horizon:g} s, "
        f"{mpc.intervals} intervals, {mpc.solver}"
    )
    columns = (("plant", 10, "<"), ("controller", 15, "<"), ("status", 21, "<"), ("swing-up s", 10, ">"),
               ("peak |u| N", 10, ">"), ("travel m", 9, ">"), ("energy J", 9, ">"), ("ms/sample", 13, ">"))  # fmt: skip
    print(" ".join(f"{title:{align}{width}}" for title, width, align in columns))
    for label, by_name in results["runs"].items():
        for name, (_, metrics) in by_name.items():
            compute = (
                f"{_ms(metrics['compute_median_s'])}/{_ms(metrics['compute_max_s'])}"
                if "compute_median_s" in metrics
                else "-"
            )
            cells = (label, LIMIT_CONTROLLERS[name], _status(metrics), _cell(metrics["swing_up_time"], ".3f"),
                     _cell(metrics["peak_u"], ".1f"), _cell(metrics["peak_x"], ".3f"),
                     _cell(metrics["energy_used"], ".1f"), compute)  # fmt: skip
            print(" ".join(f"{cell:{align}{width}}" for cell, (_, width, align) in zip(cells, columns, strict=True)))
    failed = [
        f"{LIMIT_CONTROLLERS[name]} ({label}): {metrics['solver_failures']}"
        for label, by_name in results["runs"].items()
        for name, (_, metrics) in by_name.items()
        if metrics.get("solver_failures")
    ]
    if tracker is None:
        print(f"trajectory LQR: {results['plan_error']}")
    if failed:
        print(f"NMPC solves that failed (the shifted previous plan applied): {', '.join(failed)}")
    slow = sorted(
        {
            LIMIT_CONTROLLERS[name]
            for by_name in results["runs"].values()
            for name, (_, metrics) in by_name.items()
            if metrics.get("compute_median_s", 0.0) > metrics.get("sample_time", math.inf)
        }
    )
    if slow:  # the simulated loop applies each input at its sample time: compute time is no delay in it
        print(
            f"note: {' and '.join(slow)} took longer than its sample period per sample (median) on this machine; "
            "the simulation applies each input at its sample time, without that delay"
        )
    print(
        "swing-up s: when the pendulum last entered the upper half-plane for good; travel: peak |x|; energy: "
        "integral of |u xdot| dt; ms/sample: a sampled controller's median/largest compute time per sample after "
        "the first (which also plans); metrics of continuous runs from the integrator's steps, of sampled runs "
        "from the 1 ms output grid"
    )


def _print_plant(chosen, results: dict, *, t_final: float, u_max: float | None, x_max: float | None) -> None:
    """The table of :func:`compare_plant`: one column per controller."""
    from pendulum.simulation import DEFAULT_ATOL, DEFAULT_RTOL

    runs = results["runs"]
    first = next(iter(runs.values()))[0]
    unit_u, unit_x = chosen.input_unit, track_unit(chosen)
    x0 = ", ".join(f"{name} = {value:.4g}" for name, value in zip(chosen.state_names, results["x0"], strict=True))
    limits = "".join(
        (
            "" if u_max is None else f", |{chosen.input_name}| <= {u_max:g} {unit_u}",
            "" if x_max is None else f", |{chosen.track}| <= {x_max:g} {unit_x}",
        )
    )
    print(
        f"{chosen.name}: {' vs '.join(PLANT_CONTROLLERS[key] for key in runs)} from {x0}; {first.method}, rtol = "
        f"{DEFAULT_RTOL:g}, atol = {DEFAULT_ATOL:g}, {t_final:g} s{limits}"
    )
    print(f"plant {first.params}")
    units = {"peak_u": unit_u, "peak_x": unit_x}
    width = 24
    print(f"{'metric':<20} {'unit':<5}" + "".join(f"{PLANT_CONTROLLERS[key]:>{width}}" for key in runs))
    print(f"{'status':<20} {'':<5}" + "".join(f"{_status(metrics):>{width}}" for _, metrics in runs.values()))
    for name, unit, spec in ROWS:
        unit = units.get(name, unit)
        spec = ".3g" if name in ("peak_u", "energy_used") else spec  # the Furuta's torques and work are small
        cells = [_cell(metrics[name], spec) for _, metrics in runs.values()]
        print(f"{name:<20} {unit:<5}" + "".join(f"{cell:>{width}}" for cell in cells))
    print(
        f"definitions: pendulum.simulation.compute_metrics, x the track coordinate {chosen.track}; energy_used = "
        f"integral of |{chosen.input_name} d{chosen.track}/dt| dt"
    )
