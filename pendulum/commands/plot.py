"""``pendulum plot region|rootlocus``: figures of the admissible gain region, saved to a file."""

from __future__ import annotations

import argparse
import math

from pendulum.commands._options import MAX_DPI, check_dpi, figure_path, parse_assignments
from pendulum.errors import InputError
from pendulum.model import GAIN_NAMES, PARAM_NAMES

_GAINS = GAIN_NAMES[:4]
MAX_POINTS = 100_000  # values of the gain on a root locus (4 eigenvalues each)


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "plot",
        help="figures of the admissible gain region (PNG, PDF, SVG)",
        description="Draw a figure and save it; the format follows the file name.",
    )
    kinds = parser.add_subparsers(dest="kind", metavar="FIGURE", parser_class=type(parser))
    kinds.required = True
    region = kinds.add_parser(
        "region",
        help="2-D slice of gain space: exact boundaries over the eigenvalue verdict",
        description="Shade the gains of a 2-D slice for which the eigenvalues give a stable upright and an "
        "unstable hanging equilibrium, draw the zero set of each Routh-Hurwitz condition, mark the paper's gains.",
    )
    region.add_argument("--x", default="k2", choices=_GAINS, help="gain on the horizontal axis (default: k2)")
    region.add_argument("--y", default="k4", choices=_GAINS, help="gain on the vertical axis (default: k4)")
    region.add_argument("--xlim", default=None, help="horizontal range low:high")
    region.add_argument("--ylim", default=None, help="vertical range low:high")
    region.add_argument("--resolution", type=int, default=241, help="grid points per axis (default: %(default)s)")
    _common(region, "region.png")
    region.set_defaults(run=run_region)
    locus = kinds.add_parser(
        "rootlocus",
        help="root locus of the upright equilibrium as one gain varies",
        description="Eigenvalues of the upright linearisation as one gain varies, and their "
        "largest real part with the admissible intervals shaded.",
    )
    locus.add_argument("--gain", default="k2", choices=_GAINS, help="the gain that varies (default: k2)")
    locus.add_argument("--range", default=None, dest="span", help="its range low:high")
    locus.add_argument("--points", type=int, default=600, help="values of the gain (default: %(default)s)")
    _common(locus, "rootlocus.png")
    locus.set_defaults(run=run_rootlocus)


def _common(parser: argparse.ArgumentParser, default_output: str) -> None:
    parser.add_argument("--fix", default="", help="the other gains, e.g. k1=2,k3=6 (default: the paper's)")
    parser.add_argument("--params", default="", help="plant, e.g. M=1,m=1,l=0.3 (default: the paper's)")
    parser.add_argument("-o", "--output", default=default_output, help="file to write (default: %(default)s)")
    parser.add_argument("--dpi", type=int, default=150, help=f"resolution, 10 to {MAX_DPI} (default: %(default)s)")


def _span(text: str | None, option: str) -> tuple[float, float] | None:
    if text is None:
        return None
    low, colon, high = text.partition(":")
    try:
        pair = (float(low), float(high))
    except ValueError:
        pair = None
    if not colon or pair is None or not all(math.isfinite(v) for v in pair) or pair[0] >= pair[1]:
        raise InputError(f"{option}: expected low:high with finite low < high, got {text!r}")
    return pair


def _inputs(args: argparse.Namespace, axes: tuple[str, ...]):
    from pendulum import Params, Unified

    _check_output(args)
    fixed = parse_assignments(args.fix, GAIN_NAMES, "--fix")
    if set(fixed) & set(axes):
        raise InputError(f"--fix: {', '.join(sorted(set(fixed) & set(axes)))} is on an axis; fix only the other gains")
    return (
        Params(**parse_assignments(args.params, PARAM_NAMES, "--params")),
        Unified(**fixed),
    )


def _check_output(args: argparse.Namespace) -> None:
    """The output file and resolution, checked before the figure is computed."""
    figure_path(args.output, "-o/--output")
    check_dpi(args.dpi)


def _save(fig, path: str, dpi: int) -> int:
    from pendulum._files import save_figure

    save_figure(fig, path, dpi=dpi, option="-o/--output")  # atomic: an old file stays whole until replaced
    print(f"wrote {path}")
    return 0


def run_region(args: argparse.Namespace) -> int:
    from pendulum.stability import region_figure

    if args.x == args.y:
        raise InputError(f"--x and --y must be different gains, got {args.x} twice")
    params, controller = _inputs(args, (args.x, args.y))
    fig = region_figure(
        args.x,
        args.y,
        params=params,
        controller=controller,
        x_range=_span(args.xlim, "--xlim"),
        y_range=_span(args.ylim, "--ylim"),
        resolution=args.resolution,
    )
    return _save(fig, args.output, args.dpi)


def run_rootlocus(args: argparse.Namespace) -> int:
    import numpy as np

    from pendulum.stability import rootlocus_figure

    params, controller = _inputs(args, (args.gain,))
    if not 2 <= args.points <= MAX_POINTS:
        raise InputError(f"--points must be from 2 to {MAX_POINTS}, got {args.points}")
    span = _span(args.span, "--range")
    values = None if span is None else np.linspace(*span, args.points)
    fig = rootlocus_figure(args.gain, values, params=params, controller=controller)
    return _save(fig, args.output, args.dpi)
