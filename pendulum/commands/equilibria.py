"""``pendulum equilibria``: eigenvalues of the closed loop at the up and down equilibria, or, with ``--plant``,
the open-loop eigenvalues of a plant at every equilibrium."""

from __future__ import annotations

import argparse
import json

from pendulum.commands._options import parse_assignments
from pendulum.model import GAIN_NAMES, PARAM_NAMES, Params, Unified


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "equilibria",
        help="eigenvalues of the linearised closed loop at the up and down equilibria",
        description="Linearise the closed loop of law (9) at theta = 0 (up) and theta = pi (down) "
        "and report the eigenvalues and whether each equilibrium is locally asymptotically stable.",
    )
    parser.add_argument(
        "--plant",
        default=None,
        help="a plant of pendulum.plants() (cartpole, double_cartpole, furuta): print its open-loop eigenvalues "
        "at every equilibrium instead (--params then takes that plant's parameters)",
    )
    parser.add_argument("--params", default="", help="plant, e.g. M=1,m=1,l=0.3 (default: the paper's)")
    parser.add_argument("--gains", default="", help="gains, e.g. k1=2,k2=140,k3=6,k4=60 (default: the paper's)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from pendulum.stability import linearize

    if args.plant is not None:
        return _open_loop(args)

    params = Params(**parse_assignments(args.params, PARAM_NAMES, "--params"))
    controller = Unified(**parse_assignments(args.gains, GAIN_NAMES, "--gains"))
    report = {}
    for which in ("up", "down"):
        A = linearize(which, params=params, controller=controller)
        eig = np.linalg.eigvals(A)
        eig = eig[np.lexsort((eig.imag, eig.real))]
        report[which] = {
            "eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
            "max_real_part": float(eig.real.max()),
            "stable": bool(eig.real.max() < 0),
        }
    if args.json:
        print(json.dumps({"params": params.__dict__, "gains": controller.__dict__, "equilibria": report}, indent=2))
        return 0
    print(f"plant: {params}")
    print(f"gains: {controller}")
    for which, rep in report.items():
        verdict = "locally asymptotically stable" if rep["stable"] else "unstable (eigenvalue with Re >= 0)"
        print(f"\n{which} equilibrium ({'theta = 0' if which == 'up' else 'theta = pi'}): {verdict}")
        for re, im in rep["eigenvalues"]:
            print(f"  {re:+12.6f} {im:+12.6f}j")
    return 0


def _open_loop(args: argparse.Namespace) -> int:
    """The open-loop eigenvalues of ``--plant`` at each of its equilibria (u = 0)."""
    from pendulum.commands._options import plant_params

    chosen, params = plant_params(args.plant, args.params)
    names = tuple(p.name for p in chosen.parameters)
    report = {}
    for which, point in chosen.equilibria.items():
        eig = chosen.open_loop_eigenvalues(which, params)
        report[which] = {
            "state": point.tolist(),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
            "max_real_part": float(eig.real.max()),
            "stable": bool(eig.real.max() < 0),
        }
    if args.json:
        values = {name: getattr(params, name) for name in names}
        print(json.dumps({"plant": chosen.name, "params": values, "open_loop": report}, indent=2))
        return 0
    print(f"plant {chosen.name}: {chosen.summary}")
    print("parameters: " + ", ".join(f"{p.name} = {getattr(params, p.name):g} {p.unit}" for p in chosen.parameters))
    print(f"open loop ({chosen.input_name} = 0), state [{', '.join(chosen.state_names)}]")
    for which, rep in report.items():
        at = ", ".join(f"{n} = {v:g}" for n, v in zip(chosen.state_names, rep["state"], strict=True) if v != 0)
        verdict = "stable" if rep["stable"] else "not asymptotically stable (an eigenvalue with Re >= 0)"
        print(f"\n{which} equilibrium ({at or 'all zero'}): {verdict}")
        for re, im in rep["eigenvalues"]:
            print(f"  {re:+12.6f} {im:+12.6f}j")
    return 0
