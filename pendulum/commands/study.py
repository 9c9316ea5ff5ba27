"""``pendulum study <study>|plot``: the studies of :mod:`pendulum.studies` from the command line.

One subcommand per entry of :data:`pendulum.studies.REGISTRY` (``basin``, ``basin-monte-carlo``,
``robustness``, ``robustness-monte-carlo``, ``limits``): the study's own options, added by its
entry, and the options every study shares, added here (horizon and controller, which make its
:class:`~pendulum.studies.RunSettings`; output; scale-out).  ``plot`` redraws a saved study.
Runs per second are printed (and given in ``--json``).  ``--workers N`` starts a local dask
cluster of N single-threaded worker processes; ``--dask-scheduler ADDRESS`` connects to a
running one.

``--plant NAME`` runs the study on another plant (``pendulum.plants()``; the default, ``cartpole``, is the
paper's), with ``--params name=value,...`` its own parameters (the cart-pole's too) and ``--controller``
one of that plant's: ``lqr`` (:class:`pendulum.LQR` at upright, the default), and for ``furuta`` also
``energy-lqr`` (``k_E = 3e4, R = 50``) and ``furuta-unified`` (:class:`pendulum.FurutaUnified`), as
``pendulum animate --plant`` (:func:`pendulum.commands._runs.plant_controller`).  The study's options then
name the plant's coordinates and parameters (``--plane phi0,phidot0``, ``--vary m_p,L_r``), and ``--u-max``
and ``--x-max`` limit its input and its track coordinate.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import time

from pendulum._files import save_figure
from pendulum.commands._options import check_dpi, figure_path, plant_params, with_compile_notes
from pendulum.commands._runs import CONTROLLERS, PLANT_CONTROLLERS, check_t_final
from pendulum.errors import InputError

#: Largest --workers of a local cluster.
MAX_WORKERS = 256

#: Default --dask-timeout, s: the connection to a scheduler, handshake included.
DASK_TIMEOUT = 10.0

# Run in each worker of a --workers cluster at its start: Ctrl-C (SIGINT to the terminal's process group) is
# the client's to handle; a worker that took it would print its KeyboardInterrupt traceback.
_WORKER_SETUP = "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)  # pendulum study --workers\n"


def register(subparsers) -> None:
    from pendulum.studies import REGISTRY

    parser = subparsers.add_parser(
        "study",
        help=f"studies at scale ({', '.join(study.command for study in REGISTRY.values())}); plot a saved study",
        description="Sweeps of the paper's claims as labelled xarray Datasets (see pendulum.studies).",
    )
    actions = parser.add_subparsers(dest="study", metavar="STUDY", parser_class=type(parser))
    actions.required = True
    for study in REGISTRY.values():
        command = actions.add_parser(
            study.command,
            help=study.summary.replace("%", "%%"),  # argparse %-formats a help text ("95 %")
            description=study.description or study.summary,
        )
        study.add_options(command)
        _common(command)
        command.set_defaults(run=run_study, study_entry=study)
    plot = actions.add_parser("plot", help="redraw a saved study (.nc or .zarr)", description="Redraw a study.")
    plot.add_argument("file", help="a study saved with --save")
    plot.add_argument("-o", "--output", metavar="FIGURE", required=True, help="figure file, e.g. basin.png")
    plot.add_argument("--dpi", type=int, default=120, help="resolution (default: %(default)s)")
    plot.set_defaults(run=run_plot)


def _common(parser) -> None:
    """The options every study takes: its RunSettings (horizon, plant, controller), output, scale-out."""
    parser.add_argument("--t-final", type=float, default=30.0, help="horizon, s (default: %(default)s)")
    parser.add_argument(
        "--plant", default="cartpole",
        help="a plant of pendulum.plants() (default cartpole; double_cartpole, furuta)",
    )  # fmt: skip
    parser.add_argument(
        "--params", default="",
        help="the plant's parameters, e.g. M=1,m=1.2 or (--plant furuta) m_p=0.03 (default: its defaults)",
    )  # fmt: skip
    parser.add_argument(
        "--controller",
        choices=(*CONTROLLERS, *(key for key in PLANT_CONTROLLERS if key not in CONTROLLERS)),
        default=None,
        help="the cart-pole: unified (law (9), the default) or energy-lqr; another --plant: lqr (its LQR at "
        "upright, the default), and for furuta energy-lqr or furuta-unified",
    )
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


@contextlib.contextmanager
def _executor(args):
    """None (local), or the executor of a dask client (a LocalCluster of --workers, or --dask-scheduler).

    Every wait is bounded: the connection by --dask-timeout, the study's chunks by
    the study's ``chunk_timeout`` and its watch of the scheduler and workers.
    dask's own log lines are silenced: failures come back as one line.  Ctrl-C shuts the cluster down.
    """
    if args.workers is not None and args.dask_scheduler is not None:
        raise InputError("give either --workers or --dask-scheduler, not both")
    if args.workers is None and args.dask_scheduler is None:
        yield None
        return
    timeout = args.dask_timeout
    if not (math.isfinite(timeout) and timeout > 0):
        raise InputError(f"--dask-timeout must be a positive number of seconds, got {timeout!r}")
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise InputError(f"--workers must be from 1 to {MAX_WORKERS}, got {args.workers}")
    try:
        import dask
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InputError("--workers and --dask-scheduler need dask: pip install 'pendulum-swingup[dask]'") from None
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
    """A Client of the scheduler at ``address``, after a handshake bounded by ``timeout``; InputError in one line.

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
        raise InputError(
            f"--dask-scheduler: no answer from {address} in {timeout:g} s "
            "(is a dask scheduler running there? give a longer --dask-timeout for a slow network)"
        ) from None
    except CommClosedError:
        raise InputError(not_dask) from None
    except OSError as error:
        while error.__cause__ is not None:  # distributed's "Timed out trying to connect" wraps the reason
            error = error.__cause__
        reason = getattr(error, "strerror", None) or str(error)
        raise InputError(f"--dask-scheduler: cannot connect to {address}: {reason}") from None
    except ValueError as error:  # a malformed address
        raise InputError(f"--dask-scheduler: {error}") from None
    except Exception:  # MemoryError included: garbage read as a message, not the dask protocol
        raise InputError(not_dask) from None
    try:
        return client_class(address, timeout=timeout)
    except (OSError, TimeoutError) as error:
        raise InputError(f"--dask-scheduler: cannot connect to {address}: {error}") from None


def _build(args):
    """The study's registry entry and its keyword arguments, all values checked (before any run)."""
    from pendulum.studies import RunSettings

    study = args.study_entry
    t_final = check_t_final(args.t_final)
    params, controller = _plant_controller(args)
    settings = RunSettings(t_final=t_final, params=params, controller=controller)
    arguments = dict(study.arguments(args, settings))
    arguments.setdefault("settings", settings)
    return study, arguments


def _plant_controller(args):
    """The plant's params (``--plant``, ``--params``) and the controller of ``--controller`` designed for them.

    The cart-pole's are law (9) with the paper's gains (case 1) or its energy-LQR; another plant's
    :func:`pendulum.commands._runs.plant_controller`.  A controller of another plant is an error naming the
    choices.
    """
    from pendulum.commands._runs import case_controller, plant_controller

    chosen, params = plant_params(args.plant, args.params)
    if chosen.name != "cartpole":
        return params, plant_controller(chosen, params, "lqr" if args.controller is None else args.controller)
    key = "unified" if args.controller is None else args.controller
    if key not in CONTROLLERS:
        raise InputError(
            f"--controller {key} is not a controller of the cartpole plant; choose {' or '.join(CONTROLLERS)} "
            f"({key} is for another --plant)"
        )
    return params, case_controller(1, key, params)


def run_study(args: argparse.Namespace) -> int:
    return with_compile_notes(_run_study, args)  # --quiet: no progress bar, and no note when a law is compiled


def _run_study(args: argparse.Namespace) -> int:
    from pendulum.studies import check_study_path, plot_study

    if args.output is not None:
        figure_path(args.output, "--output")
        check_dpi(args.dpi)
    if args.save is not None:
        check_study_path(args.save, option="--save")
    study, kwargs = _build(args)
    with _executor(args) as executor:
        start = time.perf_counter()
        dataset = study.function(**kwargs, executor=executor, progress=not args.quiet)
        elapsed = time.perf_counter() - start
    # every run has one status: "status" over the study's grid, and others such as limits' "hanging_status"
    runs = sum(int(dataset[name].size) for name in dataset.data_vars if name == "status" or name.endswith("_status"))
    if args.save:
        _save(dataset, args.save)
    if args.output:
        save_figure(plot_study(dataset), args.output, dpi=args.dpi, option="--output")
    summary = _summary(dataset, runs, elapsed, study.report)
    summary.update({"saved": args.save, "figure": args.output})
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    _print_summary(summary)
    return 0


_SUMMARY_KEYS = (
    "study", "plant_name", "controller", "grid", "t_final", "u_max", "x_max", "success_rate", "success_ci_low",
    "success_ci_high", "runaway_fraction", "counts", "admissible_rate", "admissible_but_fails",
    "succeeds_not_admissible",
    "hanging_success_rate",
)  # fmt: skip


def _summary(dataset, runs: int, elapsed: float, report=None) -> dict:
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
    if report is not None:  # what the study's registry entry adds
        out.update(report(dataset))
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
        raise InputError(f"--save: {error}") from None
    except KeyboardInterrupt:
        print(f"interrupted; {path} {'left as it was' if existed else 'not written'}", file=sys.stderr)
        raise
