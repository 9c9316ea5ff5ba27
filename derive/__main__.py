"""``python -m derive [--out DIR]``: regenerate generated/ from the symbolic model."""

import argparse
import os
import sys
import time
from pathlib import Path


def main() -> int:
    # SymPy's common-subexpression elimination iterates over sets; a fixed hash
    # seed makes the emitted files byte-identical from run to run.
    if os.environ.get("PYTHONHASHSEED") != "0":
        env = dict(os.environ, PYTHONHASHSEED="0")
        os.execve(sys.executable, [sys.executable, "-m", "derive", *sys.argv[1:]], env)
    parser = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    default_out = Path(__file__).resolve().parent.parent / "generated"
    parser.add_argument("--out", type=Path, default=default_out, help="output folder (default: generated/)")
    parser.add_argument(
        "--spec",
        type=Path,
        default=None,
        help="a plant specification file of your own (a module that defines SPEC, a derive.plants.PlantSpec): "
        "emit its module <name>.py into --out (default: the current folder), for pendulum.load_plant",
    )
    parser.add_argument(
        "--skip-proofs",
        action="store_true",
        help="emit without re-proving the identities (the staleness test, which only compares "
        "bytes; tests/test_derive_proofs.py proves them)",
    )
    args = parser.parse_args()
    if args.spec is not None:
        from derive.plants._emit import write_spec

        try:
            path = write_spec(args.spec, Path.cwd() if args.out == default_out else args.out)
        except (OSError, ValueError, TypeError, AttributeError, SyntaxError) as error:
            print(f"derive: --spec {args.spec}: {error}", file=sys.stderr)
            return 2
        print(f"wrote {path}")
        return 0
    from derive import emit, proofs

    start = time.perf_counter()
    failed = [] if args.skip_proofs else [name for name, holds in proofs.check_all().items() if not holds]
    if failed:
        print(f"derive: refusing to emit, these identities no longer hold: {'; '.join(failed)}", file=sys.stderr)
        return 1
    for path in emit.write_all(args.out):
        print(f"wrote {path}")
    print(f"derive: done in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
