"""The ``pendulum`` command line.

Each subcommand lives in a module of :mod:`pendulum.commands` that provides
``register(subparsers)``; heavy imports happen inside the command, so
``pendulum --help`` and ``pendulum conditions`` start fast.  Errors are one
line on stderr: exit status 2 for usage errors and bad values (including a
wrong type), 1 for a failed computation, 3 for an internal error (a bug),
which says so in one line and shows its traceback only under ``--debug``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback
import warnings
from collections.abc import Sequence

from pendulum.errors import PendulumError

COMMAND_MODULES = (
    "pendulum.commands.equilibria",
    "pendulum.commands.simulate",
    "pendulum.commands.conditions",
    "pendulum.commands.gains",
    "pendulum.commands.plot",
    "pendulum.commands.compare",
    "pendulum.commands.animate",
    "pendulum.commands.study",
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
    parser.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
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
    argv = list(sys.argv[1:] if argv is None else argv)
    warnings.showwarning = _show_warning
    try:
        args = build_parser().parse_args(argv)
        return int(args.run(args) or 0)
    except (UsageError, ValueError, TypeError) as error:
        print(f"error: {_one_line(error)}", file=sys.stderr)
        return 2
    except PendulumError as error:
        print(f"error: {_one_line(error)}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        return 130
    except MemoryError:
        print(
            "error: out of memory; ask for a smaller computation (fewer runs, output times or grid points)",
            file=sys.stderr,
        )
        return 1
    except Exception as error:  # a bug: say so in one line, the traceback only on request
        if "--debug" in argv:
            traceback.print_exc()
        print(
            f"internal error (a bug in pendulum, please report it): {type(error).__name__}: {_one_line(error)}"
            + ("" if "--debug" in argv else "; rerun with --debug for the traceback"),
            file=sys.stderr,
        )
        return 3


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings as one line on stderr, like errors (no source line)."""
    print(f"warning: {message}", file=sys.stderr if file is None else file)


def _one_line(error: BaseException) -> str:
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return lines[-1] if len(lines) > 1 and lines[0].startswith(("Error in", ".../")) else " ".join(lines)


if __name__ == "__main__":
    sys.exit(main())
