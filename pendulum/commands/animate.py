"""``pendulum animate``: a GIF of a run: the plant (the cart on its track with the pole), the time and the input.

``pendulum animate --case 1 [--controller unified|energy-lqr] -o swingup.gif``;
``--compare`` draws law (9) and the energy-LQR in two rows.  ``--x0``, ``--params``,
``--gains``, ``--u-max`` and ``--x-max`` change the case as in ``pendulum simulate``; a bar
shows the frames being written (``--quiet``: none).  Frames are taken
every ``1/fps`` s (30 per second by default) from a run on a finer grid;
``--still T`` writes the single frame at time T instead (any figure format).

``--plant NAME`` animates another plant (``pendulum.plants()``; the default, ``cartpole``, is the paper's
cases above): ``--controller lqr`` (its default) balances it with :class:`pendulum.LQR` at its upright
equilibrium; the Furuta pendulum also swings up, ``--controller energy-lqr`` (:class:`pendulum.EnergyLQR`
with ``k_E = 3e4, R = 50``, the gains that swing the QUBE-Servo 2 up in docs/model.rst) or
``furuta-unified`` (:class:`pendulum.FurutaUnified`, its analogue of law (9)).  ``--x0`` is then the plant's
state (``plant.state_names``; default: every pendulum angle 0.1 rad from upright for lqr, 0.01 rad from
hanging for a swing-up), ``--params`` its own parameters, ``--u-max`` limits its input and ``--x-max``
its track coordinate (the cart, m; the Furuta arm, rad).  ``--case``, ``--gains`` and ``--compare`` are
the cart-pole's and an error with another plant.  The double cart-pole is drawn as the cart-pole (the
cart, two links, the track's ends under ``--x-max``); the Furuta pendulum as its arm seen from above
beside its pendulum seen along the arm; a plant without a drawing (one of your own, loaded with
:func:`pendulum.load_plant`) as its coordinates and input traced against time
(``pendulum/paper/_scenes.py``: one scene function and one entry of ``SCENES`` add a drawing).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys

from pendulum._files import check_writable, save_figure
from pendulum.commands._options import (
    check_dpi,
    check_force_limit,
    check_track_limit,
    figure_path,
    parse_assignments,
    parse_vector,
    plant_params,
    with_compile_notes,
)
from pendulum.commands._runs import (
    CONTROLLERS,
    PLANT_CONTROLLERS,
    SWING_UPS,
    case_controller,
    check_t_final,
    default_start,
    plant_controller,
)
from pendulum.errors import InputError

#: Output times per second of the run the frames are taken from (10 per frame at 30 fps).
POINTS_PER_SECOND = 300


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "animate",
        help="GIF of a run: the plant (cart, pole, track), time and input (streamed, frame by frame)",
        description="Simulate one of the paper's cases and write an animation of it as a GIF, frame by frame "
        "(memory does not grow with the frames). --compare draws law (9) and the energy-LQR in two rows. "
        "--plant NAME animates another plant under its --controller.",
    )
    parser.add_argument(
        "--case", type=int, choices=(1, 2), help="the cart-pole's case from the paper (default: 1)"
    )  # default None: given with another --plant, it is an error
    parser.add_argument(
        "--plant", default="cartpole",
        help="a plant of pendulum.plants() (default cartpole; double_cartpole, furuta): --x0 and --params are then "
        "its state and parameters",
    )  # fmt: skip
    parser.add_argument(
        "--controller",
        choices=(*CONTROLLERS, *(key for key in PLANT_CONTROLLERS if key not in CONTROLLERS)),
        default=None,
        help="the cart-pole: law (9) with the paper's gains, or pendulum.EnergyLQR with its defaults (default: "
        "unified); another --plant: lqr, its LQR at upright (default), and for furuta energy-lqr (k_E=3e4, R=50) "
        "or furuta-unified (pendulum.FurutaUnified), which swing it up",
    )
    parser.add_argument("--compare", action="store_true", help="both controllers, one row each (the cart-pole's)")
    parser.add_argument(
        "--x0",
        help="initial state x,theta,xdot,thetadot (default: the case's); with --plant, its state (default: a 0.1 rad "
        "tilt for lqr, 0.01 rad off hanging for a swing-up); write --x0=-1,... for a negative x",
    )
    parser.add_argument(
        "--params", default="", help="plant, e.g. M=1,m=1.2,l=0.3 (default: the paper's); with --plant, its own"
    )
    parser.add_argument("--gains", default="", help="law (9)'s gains, e.g. k1=2,k2=140,c=3 (default: the case's)")
    parser.add_argument(
        "--u-max", help="force limit, N (a torque in N m for furuta): the input is clipped to [-u_max, u_max] "
        "(default: none)",
    )  # fmt: skip
    parser.add_argument(
        "--x-max", type=float,
        help="track half-length, m (the arm's angle, rad, for furuta): the run stops where |x| first exceeds it",
    )  # fmt: skip
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--t-final", type=float, default=10.0, help="length of the animation, s (default: 10)")
    parser.add_argument("--fps", type=float, default=30.0, help="frames per second, 1 to 60 (default: 30)")
    parser.add_argument("--dpi", type=int, default=80, help="resolution (default: %(default)s)")
    parser.add_argument("--still", type=float, metavar="T", help="write only the frame at time T s (e.g. to a PNG)")
    parser.add_argument("-o", "--output", required=True, metavar="FILE", help="a .gif, or an .mp4 with ffmpeg")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    return with_compile_notes(_run, args)  # --quiet: no progress bar, and no note when a law is compiled


def _run(args: argparse.Namespace) -> int:
    if args.still is None:
        _gif_path(args.output)
    else:
        figure_path(args.output, "--output")
    check_dpi(args.dpi)
    t_final = check_t_final(args.t_final)
    if not (math.isfinite(args.fps) and 1 <= args.fps <= 60):
        raise InputError(f"--fps must be from 1 to 60 frames per second, got {args.fps!r}")
    if args.still is not None and not (math.isfinite(args.still) and 0 <= args.still <= t_final):
        raise InputError(f"--still must be a time from 0 to --t-final ({t_final:g} s), got {args.still!r}")
    if args.plant != "cartpole":
        return _write(args, _plant_runs(args, t_final))
    if args.controller is None:
        args.controller = "unified"
    elif args.controller not in CONTROLLERS:  # another plant's controller: as argparse says it, and where it goes
        where = "--plant furuta" if args.controller in SWING_UPS["furuta"] else "another --plant"
        raise InputError(
            f"argument --controller: invalid choice: {args.controller!r} for the cart-pole (choose from "
            f"{', '.join(map(repr, CONTROLLERS))}); {args.controller} animates {where}"
        )
    if args.case is None:
        args.case = 1
    if args.compare and args.controller != "unified":
        raise InputError("--compare draws both controllers; leave out --controller")
    keys = tuple(CONTROLLERS) if args.compare else (args.controller,)
    return _write(args, _runs(args, keys, t_final))


def _write(args: argparse.Namespace, runs: list) -> int:
    """Write the still frame (``--still``) or the animation of ``runs`` to ``--output``; say what was written."""
    if args.still is not None:
        from pendulum.paper import cart_pole_frame

        save_figure(cart_pole_frame(runs, args.still, dpi=args.dpi), args.output, dpi=args.dpi, option="--output")
        print(f"wrote {args.output} (the frame at t = {args.still:g} s)")
        return 0
    from pendulum.paper import save_animation

    existed = os.path.exists(args.output)
    try:
        frames = save_animation(runs, args.output, fps=args.fps, dpi=args.dpi, progress=not args.quiet)
    except OSError as error:
        raise InputError(f"--output: cannot write {args.output!r}: {error.strerror or error}") from None
    except InputError as error:
        if str(error).startswith("dpi "):  # the frame-size cap, in the option's own name
            raise InputError(str(error).replace("dpi ", "--dpi ")) from None
        raise
    except KeyboardInterrupt:
        print(f"interrupted; {args.output} {'left as it was' if existed else 'not written'}", file=sys.stderr)
        raise
    print(f"wrote {args.output} ({len(frames)} frames at {args.fps:g} per second)")
    return 0


def _plant_runs(args: argparse.Namespace, t_final: float) -> list:
    """The one (label, Trajectory) of ``--plant`` under ``--controller`` from ``--x0``, on the grid of the
    cart-pole's runs; the cart-pole's own options are errors that name the remedy."""
    from pendulum.simulation import simulate

    chosen, params = plant_params(args.plant, args.params)
    name = chosen.name
    if args.case is not None:
        raise InputError(
            f"--case is one of the paper's cart-pole runs; for --plant {name} give its start as --x0 (leave out --case)"
        )
    if args.gains:
        raise InputError(
            f"--gains sets law (9)'s gains on the cart-pole; --plant {name} runs its --controller with its own "
            "gains (leave out --gains)"
        )
    if args.compare:
        raise InputError(
            f"--compare draws law (9) and the energy-LQR on the cart-pole; animate --plant {name} under one "
            "--controller at a time (leave out --compare)"
        )
    key = "lqr" if args.controller is None else args.controller
    controller = plant_controller(chosen, params, key)
    names = chosen.state_names
    x0 = parse_vector(args.x0, names, "--x0") if args.x0 is not None else default_start(chosen, key)
    n_points = math.ceil(POINTS_PER_SECOND * t_final) + 1
    traj = simulate(
        x0, t_final, params=params, controller=controller, n_points=n_points,
        u_max=check_force_limit(args.u_max), x_max=check_track_limit(args.x_max),
    )  # fmt: skip
    end = float(traj.t[-1])
    if traj.status == "off-track":
        print(f"the run left the track at t = {end:.3g} s: the animation ends there", file=sys.stderr)
    elif end < t_final * (1 - 1e-12):
        print(f"the run stopped at t = {end:.3g} s ({traj.status}): the animation ends there", file=sys.stderr)
    if args.still is not None and args.still > end:
        raise InputError(f"--still: the run stopped at t = {end:.3g} s ({traj.status}); give a time up to it")
    return [(f"{name}: {PLANT_CONTROLLERS[key]}", traj)]


def _runs(args: argparse.Namespace, keys: tuple[str, ...], t_final: float) -> list:
    """The (label, Trajectory) of each controller: the case, with what --x0, --params, --gains, --u-max and
    --x-max change, simulated as ``pendulum compare`` does (CVODES at 1e-10)."""
    from dataclasses import replace

    from pendulum.model import GAIN_NAMES, PARAM_NAMES, STATE_NAMES, EnergyLQR, Params
    from pendulum.paper import paper_case
    from pendulum.simulation import simulate

    case = paper_case(args.case)
    x0 = parse_vector(args.x0, STATE_NAMES, "--x0") if args.x0 is not None else list(case.x0)
    params = Params(**parse_assignments(args.params, PARAM_NAMES, "--params")) if args.params else case.params
    gains = parse_assignments(args.gains, GAIN_NAMES, "--gains")
    if gains and "energy-lqr" in keys:
        raise InputError("--gains sets law (9)'s gains; the energy-LQR takes none (leave out --gains or --compare)")
    u_max, x_max = check_force_limit(args.u_max), check_track_limit(args.x_max)
    n_points = math.ceil(POINTS_PER_SECOND * t_final) + 1
    runs = []
    for key in keys:
        controller = case_controller(args.case, key)
        if key == "unified":
            controller = replace(controller, **gains)
        elif args.params:  # the energy-LQR is designed for the plant it swings up
            controller = EnergyLQR(params=params, x_ref=controller.x_ref)
        traj = simulate(
            x0, t_final, params=params, controller=controller, n_points=n_points, u_max=u_max, x_max=x_max,
        )  # fmt: skip
        runs.append((f"case {args.case}: {CONTROLLERS[key]}", traj))
    ends = {traj.t.size for _, traj in runs}
    if len(ends) > 1:  # a run left the track before the others: the rows no longer share their frames
        first = min(runs, key=lambda run: run[1].t.size)
        raise InputError(
            f"--x-max: the {first[0]} run left the track at t = {first[1].t[-1]:.3g} s, before the other; "
            "animate the controllers one at a time (leave out --compare)"
        )
    if runs[0][1].status == "off-track":
        print(f"the run left the track at t = {runs[0][1].t[-1]:.3g} s: the animation ends there", file=sys.stderr)
    return runs


def _gif_path(path: str) -> str:
    """Check, before the simulation, that a GIF can be written to ``path``."""
    if not path or not path.strip():
        raise InputError("--output: give a file name, e.g. swingup.gif")
    if os.path.isdir(path):
        raise InputError(
            f"--output: {path!r} is a directory; give a file name, e.g. {os.path.join(path, 'swingup.gif')}"
        )
    folder = os.path.dirname(path) or "."
    if not os.path.isdir(folder):
        raise InputError(f"--output: the directory {folder!r} does not exist")
    extension = os.path.splitext(path)[1].lower()
    if extension not in (".gif", ".mp4"):
        raise InputError(f"--output: the animation is a .gif or an .mp4 (or --still T for one frame), got {path!r}")
    if extension == ".mp4" and shutil.which("ffmpeg") is None:
        raise InputError(
            "--output: an .mp4 needs ffmpeg, which is not installed (Debian: apt-get install ffmpeg); give a .gif name"
        )
    return check_writable(path, "--output")
