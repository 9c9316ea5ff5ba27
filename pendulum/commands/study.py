"""``pendulum study basin|robustness|limits|plot``: the studies of :mod:`pendulum.studies` from the command line.

Every study takes the same options (grid, horizon, controller, limits, output,
scale-out); ``plot`` redraws a saved study.  Runs per second are printed (and
given in ``--json``).  ``--workers N`` starts a local dask cluster of N
single-threaded worker processes; ``--dask-scheduler ADDRESS`` connects to a
running one.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import time

from pendulum._files import save_figure
from pendulum._validate import limit
from pendulum.commands._options import check_dpi, figure_path, with_compile_notes
from pendulum.commands._runs import CONTROLLERS, check_t_final

#: Largest --workers of a local cluster.
MAX_WORKERS = 256

#: Default --dask-timeout, s: the connection to a scheduler, handshake included.
DASK_TIMEOUT = 10.0

# Run in each worker of a --workers cluster at its start: Ctrl-C (SIGINT to the terminal's process group) is
# the client's to handle; a worker that took it would print its KeyboardInterrupt traceback.
_WORKER_SETUP = "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)  # pendulum study --workers\n"


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "study",
        help="studies at scale: basin of attraction, plant robustness, force/track limits; plot a saved study",
        description="Sweeps of the paper's claims as labelled xarray Datasets (see pendulum.studies).",
    )
    actions = parser.add_subparsers(dest="study", metavar="STUDY", parser_class=type(parser))
    actions.required = True
    basin = _common(
        actions.add_parser(
            "basin",
            help="success over a plane of initial states (default theta0 x thetadot0, 201x201, 30 s)",
            description="The basin of attraction of upright: a grid over two initial-state coordinates "
            "(the others zero), or --monte-carlo N samples of the 4-D box.",
        ),
        grid_help="grid points, NxM (default 201x201)",
    )
    basin.add_argument("--plane", default="theta0,thetadot0", help="two of x0,theta0,xdot0,thetadot0")
    basin.add_argument("--monte-carlo", type=int, metavar="N", help="sample N initial states of the 4-D box instead")
    basin.add_argument("--seed", type=int, default=0, help="seed of --monte-carlo (default: %(default)s)")
    robustness = _common(
        actions.add_parser(
            "robustness",
            help="gains fixed, plant varied: admissible (local conditions) vs simulated swing-up from hanging",
            description="The paper's gains on plants around the nominal one (default M, m, l +-50 %, 21^3), "
            "the swing-up from x0 = [0.01, pi, 0, 0]; both rates and where they disagree.",
        ),
        grid_help="points per varied parameter, N or NxMxK (default 21)",
    )
    robustness.add_argument("--spread", type=float, default=0.5, help="+- fraction of nominal (default: 0.5)")
    robustness.add_argument("--vary", default="M,m,l", help="varied parameters, of M,m,l,beta,J (default M,m,l)")
    robustness.add_argument("--monte-carlo", type=int, metavar="N", help="sample N plants of the box instead")
    robustness.add_argument("--seed", type=int, default=0, help="seed of --monte-carlo (default: %(default)s)")
    limits = _common(
        actions.add_parser(
            "limits",
            help="success from hanging and over a coarse basin against u_max and x_max",
            description="Force limits (--grid N values log-spaced from 10 to 500 N, or --u-max a,b,...) "
            "times track half-lengths (--x-max, default 0.5,1,2,inf); swing-up time and peak |x| from hanging.",
        ),
        grid_help="number of u_max values log-spaced over 10..500 N (default 15)",
        limits_lists=True,
    )
    limits.add_argument("--basin-grid", default="21x21", help="coarse basin grid, NxM (default: %(default)s)")
    plot = actions.add_parser("plot", help="redraw a saved study (.nc or .zarr)", description="Redraw a study.")
    plot.add_argument("file", help="a study saved with --save")
    plot.add_argument("-o", "--output", metavar="FIGURE", required=True, help="figure file, e.g. basin.png")
    plot.add_argument("--dpi", type=int, default=120, help="resolution (default: %(default)s)")
    plot.set_defaults(run=run_plot)


def _common(parser, *, grid_help: str, limits_lists: bool = False):
    parser.add_argument("--grid", help=grid_help)
    parser.add_argument("--t-final", type=float, default=30.0, help="horizon, s (default: %(default)s)")
    parser.add_argument("--controller", choices=tuple(CONTROLLERS), default="unified", help="(default: unified)")
    if limits_lists:
        parser.add_argument("--u-max", help="force limits, N, comma-separated (inf: none); overrides --grid")
        parser.add_argument("--x-max", default="0.5,1,2,inf", help="track half-lengths, m (default: %(default)s)")
    else:
        parser.add_argument("--u-max", help="force limit, N (default: none)")
        parser.add_argument("--x-max", help="track half-length |x| <= x_max, m (default: none)")
    parser.add_argument("--save", metavar="FILE", help="write the Dataset to FILE (.nc or .zarr)")
    parser.add_argument("--json", action="store_true", help="print a machine-readable summary on stdout")
    parser.add_argument("-o", "--output", metavar="FIGURE", help="write the study's figure to FIGURE")
    parser.add_argument("--dpi", type=int, default=120, help="figure resolution (default: %(default)s)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--workers", type=int, metavar="N", help="run on a local dask cluster of N workers")
    parser.add_argument("--dask-scheduler", metavar="ADDRESS", help="run on the dask cluster at ADDRESS")
    parser.add_argument(
        "--dask-timeout",
        type=float,
        default=DASK_TIMEOUT,
        metavar="SECONDS",
        help="most seconds to wait for --dask-scheduler to answer (default: %(default)s)",
    )
    parser.set_defaults(run=run_study)
    return parser


def parse_grid(text: str | None, dims: int, default: tuple[int, ...], option: str = "--grid") -> tuple[int, ...]:
    """``"NxM"`` (or ``"N"`` for every axis) as ``dims`` positive ints; ValueError naming the option."""
    if text is None:
        return default
    pieces = text.lower().split("x")
    try:
        sizes = tuple(int(p) for p in pieces)
    except ValueError:
        raise ValueError(f"{option}: expected {'x'.join(['N'] * dims)} with positive integers, got {text!r}") from None
    if len(sizes) == 1:
        sizes = sizes * dims
    if len(sizes) != dims:
        raise ValueError(f"{option}: expected {dims} sizes ({'x'.join(['N'] * dims)}), got {text!r}")
    if any(n < 1 for n in sizes):
        raise ValueError(f"{option}: grid sizes must be positive integers, got {text!r}")
    return sizes


def _limit(text: str | None, option: str, unit: str) -> float | None:
    """The number of a limit option, or None for no limit (not given, ``inf`` or ``none``)."""
    if text is None or text.strip().lower() in ("inf", "none"):
        return None
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{option} is not a number, got {text!r}") from None
    return limit("", option, value, unit=unit, allow_inf=False)  # no limit is spelled inf or none, not 1e999


def _limit_list(text: str, option: str, unit: str) -> list[float]:
    values = []
    for piece in (p.strip() for p in text.split(",")):
        if not piece:
            continue
        value = _limit(piece, option, unit)
        values.append(math.inf if value is None else value)
    if not values:
        raise ValueError(f"{option}: give at least one value")
    return values


def _check_runs(runs: int, option: str) -> None:
    """ValueError naming the option when a study of ``runs`` runs exceeds the studies' limit."""
    from pendulum.studies import MAX_STUDY_RUNS

    if runs > MAX_STUDY_RUNS:
        raise ValueError(
            f"{option}: {runs:,} runs is more than the limit of {MAX_STUDY_RUNS:,} per study; ask for fewer"
        )


def _count(value: int | None, option: str) -> int | None:
    if value is not None and value < 1:
        raise ValueError(f"{option} must be a positive number of samples, got {value}")
    return value


@contextlib.contextmanager
def _executor(args):
    """None (local), or the executor of a dask client (a LocalCluster of --workers, or --dask-scheduler).

    Every wait is bounded: the connection by --dask-timeout, the study's chunks by
    :func:`pendulum.studies.basin`'s ``chunk_timeout`` and its watch of the scheduler and workers.
    dask's own log lines are silenced: failures come back as one line.  Ctrl-C shuts the cluster down.
    """
    if args.workers is not None and args.dask_scheduler is not None:
        raise ValueError("give either --workers or --dask-scheduler, not both")
    if args.workers is None and args.dask_scheduler is None:
        yield None
        return
    timeout = args.dask_timeout
    if not (math.isfinite(timeout) and timeout > 0):
        raise ValueError(f"--dask-timeout must be a positive number of seconds, got {timeout!r}")
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise ValueError(f"--workers must be from 1 to {MAX_WORKERS}, got {args.workers}")
    try:
        import dask
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("--workers and --dask-scheduler need dask: pip install 'pendulum-swingup[dask]'") from None
    import logging

    # distributed and tornado log tracebacks of a lost scheduler on stderr (distributed.client, tornado.application)
    loggers = [
        logger
        for name, logger in logging.root.manager.loggerDict.items()
        if isinstance(logger, logging.Logger) and name.split(".")[0] in ("distributed", "tornado")
    ]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL + 1)
    where = "the local dask cluster was shut down" if args.workers is not None else "the study's chunks were cancelled"
    try:
        with dask.config.set({"distributed.comm.timeouts.connect": timeout}):
            if args.workers is not None:
                with _sigint_ignored():  # the worker processes inherit it, from their first import on
                    # dashboard_address ":0": a free port (None still binds the scheduler's HTTP server to
                    # 8787, and warns on stderr when another cluster has it)
                    cluster = LocalCluster(
                        n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                        silence_logs=logging.CRITICAL, preload=[_WORKER_SETUP],
                    )  # fmt: skip
                with cluster, Client(cluster) as client:
                    yield client.get_executor()
            else:
                with _connect(Client, args.dask_scheduler, timeout) as client:
                    yield client.get_executor()
    except KeyboardInterrupt:
        print(f"interrupted; {where}", file=sys.stderr)
        raise
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the local cluster starts (~2 s): an ignored signal stays ignored across exec.

    A worker that took a Ctrl-C while importing printed its traceback, and a cluster interrupted half-built
    failed again at exit; a Ctrl-C in this window is dropped (the next one stops the study).  Restarted
    workers ignore it through :data:`_WORKER_SETUP`.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _connect(client_class, address: str, timeout: float):
    """A Client of the scheduler at ``address``, after a handshake bounded by ``timeout``; ValueError in one line.

    ``Client(address, timeout=...)`` bounds the TCP connection only: a server that accepts and never
    answers held it for as long as the server lived (99 s measured), and one that answers HTTP made
    distributed read "HTTP/1.1" as the length of a frame and fail to allocate 3 EiB (a MemoryError).
    """
    import asyncio

    from distributed.comm import connect
    from distributed.comm.core import CommClosedError

    async def handshake():
        comm = await connect(address, timeout=timeout)
        await comm.close()

    not_dask = (
        f"--dask-scheduler: {address} did not answer as a dask scheduler "
        "(is it the dashboard's HTTP port? the scheduler's is usually 8786)"
    )
    try:
        asyncio.run(asyncio.wait_for(handshake(), timeout + 0.5))  # connect's own timeout first, where it applies
    except asyncio.TimeoutError:
        raise ValueError(
            f"--dask-scheduler: no answer from {address} in {timeout:g} s "
            "(is a dask scheduler running there? give a longer --dask-timeout for a slow network)"
        ) from None
    except CommClosedError:
        raise ValueError(not_dask) from None
    except OSError as error:
        while error.__cause__ is not None:  # distributed's "Timed out trying to connect" wraps the reason
            error = error.__cause__
        reason = getattr(error, "strerror", None) or str(error)
        raise ValueError(f"--dask-scheduler: cannot connect to {address}: {reason}") from None
    except ValueError as error:  # a malformed address
        raise ValueError(f"--dask-scheduler: {error}") from None
    except Exception:  # MemoryError included: garbage read as a message, not the dask protocol
        raise ValueError(not_dask) from None
    try:
        return client_class(address, timeout=timeout)
    except (OSError, TimeoutError) as error:
        raise ValueError(f"--dask-scheduler: cannot connect to {address}: {error}") from None


def _build(args):
    """The study function and its keyword arguments, all values checked (before any run)."""
    import numpy as np

    from pendulum import studies
    from pendulum.commands._runs import case_controller

    t_final = check_t_final(args.t_final)
    common = {"t_final": t_final, "controller": case_controller(1, args.controller), "progress": not args.quiet}
    if args.study == "limits":
        u_max = (
            _limit_list(args.u_max, "--u-max", "N")
            if args.u_max is not None
            else np.geomspace(10.0, 500.0, parse_grid(args.grid, 1, (15,))[0]).tolist()
        )
        shape = parse_grid(args.basin_grid, 2, (21, 21), "--basin-grid")
        x_max = _limit_list(args.x_max, "--x-max", "m")
        _check_runs(math.prod(shape), "--basin-grid")
        _check_runs(len(u_max) * len(x_max) * (math.prod(shape) + 1), "--u-max x --x-max x --basin-grid")
        for values, option in ((u_max, "--u-max"), (x_max, "--x-max")):
            if len(set(values)) != len(values):
                raise ValueError(f"{option}: a value is given twice in {values!r}")
        return studies.limits, {"u_max": u_max, "x_max": x_max, "shape": shape, **common}
    common["u_max"] = _limit(args.u_max, "--u-max", "N")
    common["x_max"] = _limit(args.x_max, "--x-max", "m")
    n = _count(args.monte_carlo, "--monte-carlo")
    if n is not None:
        _check_runs(n, "--monte-carlo")
    if args.seed < 0:
        raise ValueError(f"--seed must be a non-negative integer, got {args.seed}")
    if args.study == "basin":
        plane = tuple(p.strip() for p in args.plane.split(","))
        if n is not None:
            if args.grid is not None:
                raise ValueError("give either --grid or --monte-carlo, not both")
            return studies.basin_monte_carlo, {"n": n, "seed": args.seed, **common}
        studies.check_plane(plane, "--plane")
        shape = parse_grid(args.grid, 2, (201, 201))
        _check_runs(math.prod(shape), "--grid")
        return studies.basin, {"shape": shape, "plane": plane, **common}
    vary = studies.check_vary(tuple(v.strip() for v in args.vary.split(",") if v.strip()), "--vary")
    studies.check_spread(args.spread, "--spread")
    if n is not None:
        if args.grid is not None:
            raise ValueError("give either --grid or --monte-carlo, not both")
        return studies.robustness_monte_carlo, {
            "n": n,
            "seed": args.seed,
            "spread": args.spread,
            "vary": vary,
            **common,
        }
    shape = parse_grid(args.grid, len(vary), (21,) * len(vary))
    _check_runs(math.prod(shape), "--grid")
    return studies.robustness, {"shape": shape, "spread": args.spread, "vary": vary, **common}


def run_study(args: argparse.Namespace) -> int:
    return with_compile_notes(_run_study, args)  # --quiet: no progress bar, and no note when a law is compiled


def _run_study(args: argparse.Namespace) -> int:
    from pendulum.studies import check_study_path, plot_study

    if args.output is not None:
        figure_path(args.output, "--output")
        check_dpi(args.dpi)
    if args.save is not None:
        check_study_path(args.save, option="--save")
    function, kwargs = _build(args)
    with _executor(args) as executor:
        start = time.perf_counter()
        dataset = function(**kwargs, executor=executor)
        elapsed = time.perf_counter() - start
    runs = int(dataset.status.size + (dataset.hanging_status.size if "hanging_status" in dataset else 0))
    if args.save:
        _save(dataset, args.save)
    if args.output:
        save_figure(plot_study(dataset), args.output, dpi=args.dpi, option="--output")
    summary = _summary(dataset, runs, elapsed)
    summary.update({"saved": args.save, "figure": args.output})
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    _print_summary(summary)
    return 0


_SUMMARY_KEYS = (
    "study", "controller", "grid", "t_final", "u_max", "x_max", "success_rate", "success_ci_low", "success_ci_high",
    "runaway_fraction", "counts", "admissible_rate", "admissible_but_fails", "succeeds_not_admissible",
    "hanging_success_rate",
)  # fmt: skip


def _summary(dataset, runs: int, elapsed: float) -> dict:
    import numpy as np

    out = {}
    for key in _SUMMARY_KEYS:
        if key in dataset.attrs:
            value = dataset.attrs[key]
            if isinstance(value, str) and value[:1] in "[{":
                value = json.loads(value)
            elif isinstance(value, np.ndarray):
                value = value.tolist()
            elif isinstance(value, (np.integer, np.floating)):
                value = value.item()
            out[key] = value
    for key in ("u_max", "x_max"):
        value = out.get(key)
        if isinstance(value, float) and math.isinf(value):
            out[key] = None
        elif isinstance(value, list):
            out[key] = [None if math.isinf(v) else v for v in value]
    if dataset.attrs["study"] == "limits":
        out["basin_success_rate"] = dataset.basin_success_rate.values.tolist()
        out["hanging_success"] = dataset.hanging_success.values.tolist()
        out["hanging_swing_up_time"] = [
            [None if math.isnan(v) else v for v in row] for row in dataset.hanging_swing_up_time.values.tolist()
        ]
    out.update({"runs": runs, "elapsed_s": elapsed, "runs_per_second": runs / elapsed if elapsed > 0 else None})
    return out


def _print_summary(summary: dict) -> None:
    for key, value in summary.items():
        if value is None or key in ("runs", "elapsed_s", "runs_per_second"):
            continue
        if isinstance(value, float):
            value = f"{value:.4g}"
        print(f"{key:<24} {value}")
    print(f"{summary['runs']} runs in {summary['elapsed_s']:.2f} s: {summary['runs_per_second']:.0f} runs/s")


def run_plot(args: argparse.Namespace) -> int:
    from pendulum.studies import load, plot_study

    figure_path(args.output, "--output")
    check_dpi(args.dpi)
    dataset = load(args.file)
    save_figure(plot_study(dataset), args.output, dpi=args.dpi, option="--output")
    print(f"figure written to {args.output}", file=sys.stdout)
    return 0


def _save(dataset, path: str) -> None:
    """``--save``: the study written whole, or the old file left as it was (one line on failure or Ctrl-C)."""
    import os

    from pendulum.studies import save

    existed = os.path.exists(path)
    try:
        save(dataset, path)
    except ValueError as error:
        raise ValueError(f"--save: {error}") from None
    except KeyboardInterrupt:
        print(f"interrupted; {path} {'left as it was' if existed else 'not written'}", file=sys.stderr)
        raise
