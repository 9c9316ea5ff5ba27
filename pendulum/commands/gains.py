"""``pendulum gains search``: sample a box of gains, keep the admissible ones, rank them."""

from __future__ import annotations

import argparse
import json
import math

from pendulum.commands._options import check_force_limit, check_track_limit, parse_assignments
from pendulum.errors import InputError
from pendulum.model import GAIN_NAMES, PARAM_NAMES


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "gains",
        help="search the gain box for admissible gains (up stable, down unstable)",
        description="Gain design tools for law (9).",
    )
    actions = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))
    actions.required = True
    search = actions.add_parser(
        "search",
        help="sample a gain box and keep the admissible gains",
        description="Draw gain sets uniformly from a box, keep those for which the upright equilibrium is "
        "locally asymptotically stable and the hanging one unstable (exact Routh-Hurwitz), and print them, "
        "optionally ranked by decay rate or by simulated swing-up performance.",
    )
    search.add_argument("--params", default="", help="plant, e.g. M=1,m=1,l=0.3 (default: the paper's)")
    search.add_argument(
        "--ranges",
        default="k1=0:20,k2=0:300,k3=0:20,k4=0:150",
        help="box, name=low:high,... (default: %(default)s); unnamed gains take --fix or the paper's",
    )
    search.add_argument("--fix", default="", help="values of gains not sampled, e.g. c=3,x_ref=0")
    search.add_argument("-n", "--samples", type=int, default=10_000, help="gain sets drawn (default: %(default)s)")
    search.add_argument("--seed", type=int, default=None, help="random seed, for a reproducible search")
    search.add_argument(
        "--rank-by",
        default=None,
        choices=("decay_rate", "swing_up_time", "peak_force", "settling_time"),
        help="order the admissible gains, best first (simulated criteria run the swing-up)",
    )
    search.add_argument(
        "--u-max",
        type=float,
        default=None,
        help="force limit of the simulated swing-up, N (needs a simulated --rank-by)",
    )
    search.add_argument(
        "--x-max",
        type=float,
        default=None,
        help="track half-length of the simulated swing-up, m (a run that leaves it fails)",
    )
    search.add_argument("--t-final", type=float, default=20.0, help="simulated horizon, s (default: %(default)s)")
    search.add_argument("--top", type=int, default=10, help="rows printed (default: %(default)s; 0: all)")
    search.add_argument("--json", action="store_true", help="print JSON instead of a table")
    search.set_defaults(run=run)


def parse_ranges(text: str) -> dict[str, tuple[float, float]]:
    """``"k1=0:20,k2=50:300"`` -> ``{"k1": (0.0, 20.0), "k2": (50.0, 300.0)}``; ValueError naming the piece."""
    ranges: dict[str, tuple[float, float]] = {}
    for piece in (p.strip() for p in text.split(",")):
        if not piece:
            continue
        name, sep, bounds = piece.partition("=")
        name = name.strip()
        low, colon, high = bounds.partition(":")
        if not sep or not colon or not name:
            raise InputError(f"--ranges: expected name=low:high, got {piece!r}")
        if name not in GAIN_NAMES:
            raise InputError(f"--ranges: unknown name {name!r}; expected one of {', '.join(GAIN_NAMES)}")
        if name in ranges:
            raise InputError(f"--ranges: {name} given twice")
        try:
            pair = (float(low), float(high))
        except ValueError:
            raise InputError(f"--ranges: {piece!r} needs two numbers low:high") from None
        if not all(math.isfinite(v) for v in pair) or pair[0] > pair[1]:
            raise InputError(f"--ranges: {piece!r} needs finite low <= high")
        ranges[name] = pair
    if not ranges:
        raise InputError("--ranges: name at least one gain, e.g. k2=0:300")
    return ranges


def run(args: argparse.Namespace) -> int:
    from pendulum import Params, Unified
    from pendulum.stability import search_gains

    params = Params(**parse_assignments(args.params, PARAM_NAMES, "--params"))
    ranges = parse_ranges(args.ranges)
    fixed = parse_assignments(args.fix, GAIN_NAMES, "--fix")
    if set(fixed) & set(ranges):
        raise InputError(f"--fix: {', '.join(sorted(set(fixed) & set(ranges)))} also in --ranges")
    if args.samples < 1:
        raise InputError(f"-n/--samples must be positive, got {args.samples}")
    if args.top < 0:
        raise InputError(f"--top must be >= 0, got {args.top}")
    u_max, x_max = check_force_limit(args.u_max), check_track_limit(args.x_max)
    if not (math.isfinite(args.t_final) and args.t_final > 0):
        raise InputError(f"--t-final must be a positive number of seconds, got {args.t_final}")
    given = [option for option, value in (("--u-max", u_max), ("--x-max", x_max)) if value is not None]
    if given and args.rank_by in (None, "decay_rate"):
        verb = "act" if len(given) > 1 else "acts"
        raise InputError(
            f"{' and '.join(given)} {verb} on the simulated swing-up: give --rank-by swing_up_time, peak_force or "
            "settling_time"
        )
    found = search_gains(
        ranges, params=params, controller=Unified(**fixed), n=args.samples, rank_by=args.rank_by, seed=args.seed,
        t_final=args.t_final, u_max=u_max, x_max=x_max,
    )  # fmt: skip
    rows = range(len(found)) if args.top == 0 else range(min(args.top, len(found)))
    if args.json:
        out = {
            "params": dict(zip(PARAM_NAMES, params.vector().tolist(), strict=True)),
            "ranges": {k: list(v) for k, v in found.ranges.items()},
            "n_sampled": found.n_sampled,
            "n_admissible": len(found),
            "rank_by": found.rank_by,
            "u_max": found.u_max,
            "x_max": found.x_max,
            "n_swing_up": None if found.swings_up is None else int(found.swings_up.sum()),
            "gains": [
                {
                    **dict(zip(GAIN_NAMES, found.gains[i].tolist(), strict=True)),
                    "decay_rate": float(found.decay_rate[i]),
                    **({"score": _finite(found.score[i])} if found.score is not None else {}),
                }
                for i in rows
            ],
        }
        print(json.dumps(out, indent=2))
        return 0
    print(f"plant: {', '.join(f'{k}={v:g}' for k, v in zip(PARAM_NAMES, params.vector(), strict=True))}")
    print("box: " + ", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in found.ranges.items()))
    print(
        f"admissible (up stable, down unstable): {len(found)} of {found.n_sampled} ({100 * found.fraction:.1f} %)"
        + (f"; ranked by {found.rank_by}, best first" if found.rank_by else "")
    )
    if found.swings_up is not None:
        limits = "".join(
            f" {text}" for text, value in ((f"with |u| <= {found.u_max} N", found.u_max),
                                           (f"on |x| <= {found.x_max} m", found.x_max)) if value is not None
        )  # fmt: skip
        print(f"swing up from x0 within {args.t_final:g} s{limits}: {int(found.swings_up.sum())} of {len(found)}")
    scored = found.score is not None and found.rank_by != "decay_rate"  # decay is always a column
    header = [*GAIN_NAMES, "decay 1/s"] + ([found.rank_by] if scored else [])
    print("  ".join(f"{h:>10}" for h in header))
    for i in rows:
        cells = [*found.gains[i], found.decay_rate[i]] + ([found.score[i]] if scored else [])
        print("  ".join(f"{c:>10.4g}" for c in cells))
    return 0


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None
