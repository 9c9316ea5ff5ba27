"""The ``pendulum`` command line.

Each subcommand lives in a module of :mod:`pendulum.commands` that provides
``register(subparsers)``; heavy imports happen inside the command, so
``pendulum --help`` and ``pendulum conditions`` start fast.  Errors are one
line on stderr: exit status 2 for usage errors and bad values, 1 for a failed
computation, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from pendulum.errors import PendulumError

COMMAND_MODULES = (
    "pendulum.commands.equilibria",
    "pendulum.commands.simulate",
    "pendulum.commands.conditions",
    "pendulum.commands.gains",
    "pendulum.commands.plot",
)


class UsageError(Exception):
    """A command line that cannot be carried out as written (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, with every available subcommand registered."""
    parser = _Parser(prog="pendulum", description="Inverted pendulum on a cart under the unified swing-up controller.")
    parser.add_argument("--version", action="version", version=_version())
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for module_name in COMMAND_MODULES:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as error:
            if error.name == module_name:
                continue  # subcommand not provided by this build
            raise
        module.register(subparsers)
    return parser


def _version() -> str:
    from pendulum import __version__

    return f"pendulum {__version__}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    try:
        args = build_parser().parse_args(argv)
        return int(args.run(args) or 0)
    except UsageError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except PendulumError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
