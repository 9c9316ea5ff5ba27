"""``pendulum animate``: a GIF of a paper case, the cart on its track with the pole, the time and the force.

``pendulum animate --case 1 [--controller unified|energy-lqr] -o swingup.gif``;
``--compare`` draws law (9) and the energy-LQR in two rows.  ``--x0``, ``--params``,
``--gains``, ``--u-max`` and ``--x-max`` change the case as in ``pendulum simulate``; a bar
shows the frames being written (``--quiet``: none).  Frames are taken
every ``1/fps`` s (30 per second by default) from a run on a finer grid;
``--still T`` writes the single frame at time T instead (any figure format).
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
    with_compile_notes,
)
from pendulum.commands._runs import CONTROLLERS, case_controller, check_t_final
from pendulum.errors import InputError

#: Output times per second of the run the frames are taken from (10 per frame at 30 fps).
POINTS_PER_SECOND = 300


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "animate",
        help="GIF of a paper case: cart, pole, track, time and force (streamed, frame by frame)",
        description="Simulate one of the paper's cases and write an animation of it as a GIF, frame by frame "
        "(memory does not grow with the frames). --compare draws law (9) and the energy-LQR in two rows.",
    )
    parser.add_argument("--case", type=int, choices=(1, 2), default=1, help="the paper's case (default: 1)")
    parser.add_argument(
        "--controller",
        choices=tuple(CONTROLLERS),
        default="unified",
        help="law (9) with the paper's gains, or pendulum.EnergyLQR with its defaults (default: unified)",
    )
    parser.add_argument("--compare", action="store_true", help="both controllers, one row each")
    parser.add_argument(
        "--x0", help="initial state x,theta,xdot,thetadot (default: the case's); write --x0=-1,... for a negative x"
    )
    parser.add_argument("--params", default="", help="plant, e.g. M=1,m=1.2,l=0.3 (default: the paper's)")
    parser.add_argument("--gains", default="", help="law (9)'s gains, e.g. k1=2,k2=140,c=3 (default: the case's)")
    parser.add_argument("--u-max", help="force limit, N: the force is clipped to [-u_max, u_max] (default: none)")
    parser.add_argument("--x-max", type=float, help="track half-length, m: the run stops where |x| first exceeds it")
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
    if args.compare and args.controller != "unified":
        raise InputError("--compare draws both controllers; leave out --controller")
    keys = tuple(CONTROLLERS) if args.compare else (args.controller,)
    runs = _runs(args, keys, t_final)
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
