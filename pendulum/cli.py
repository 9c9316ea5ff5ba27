"""The ``pendulum`` command line.

Each subcommand lives in a module of :mod:`pendulum.commands` that provides
``register(subparsers)``; heavy imports happen inside the command, so
``pendulum --help`` and ``pendulum conditions`` start fast.  Errors are one
line on stderr, and the exit status says whose they are (:mod:`pendulum.errors`):

- 2: a usage error (argparse) or bad input (:class:`~pendulum.errors.InputError`);
- 1: a computation that could not be done on valid input
  (:class:`~pendulum.errors.PendulumError`, e.g. a failed integration), running out of
  memory, or an internal error: any other exception is a bug in pendulum, which the
  line says, and ``--traceback`` (anywhere on the line) shows its traceback;
- 130: interrupted (Ctrl-C); 0 when the output pipe closes early (``| head``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback
import warnings
from collections.abc import Sequence

from pendulum.errors import InputError, PendulumError

COMMAND_MODULES = (
    "pendulum.commands.equilibria",
    "pendulum.commands.simulate",
    "pendulum.commands.conditions",
    "pendulum.commands.gains",
    "pendulum.commands.plot",
    "pendulum.commands.compare",
    "pendulum.commands.animate",
    "pendulum.commands.study",
    "pendulum.commands.optimize",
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
    parser.add_argument(
        "--traceback", action="store_true", help="print the traceback of an error (may also come after the command)"
    )
    parser.add_argument("--debug", action="store_true", dest="traceback", help=argparse.SUPPRESS)  # the old name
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
    """Run the command line; return the exit status (see the module docstring)."""
    argv, show_traceback = _without_traceback_flag(sys.argv[1:] if argv is None else argv)
    warnings.showwarning = _show_warning
    try:
        args = build_parser().parse_args(argv)
        return int(args.run(args) or 0)
    except UsageError as error:
        print(f"error: {_one_line(error)}", file=sys.stderr)
        return 2
    except InputError as error:
        _print_traceback(show_traceback)
        print(f"error: {_one_line(error)}", file=sys.stderr)
        return 2
    except PendulumError as error:
        _print_traceback(show_traceback)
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
        _print_traceback(show_traceback)
        print(
            f"internal error (a bug in pendulum, please report it): {type(error).__name__}: {_one_line(error)}"
            + ("" if show_traceback else "; rerun with --traceback to see where it happened"),
            file=sys.stderr,
        )
        return 1


#: The options that ask for the traceback (``--debug``: its former name, still accepted).
TRACEBACK_FLAGS = ("--traceback", "--debug")


def _without_traceback_flag(argv: Sequence[str]) -> tuple[list[str], bool]:
    """``argv`` without :data:`TRACEBACK_FLAGS` (before any ``--``), and whether one was given.

    Taken out before parsing so that the flag works after the command too (``pendulum simulate
    ... --traceback``), where the message of an internal error tells the user to add it.
    """
    argv = list(argv)
    end = argv.index("--") if "--" in argv else len(argv)
    kept = [arg for arg in argv[:end] if arg not in TRACEBACK_FLAGS]
    return kept + argv[end:], len(kept) < end


def _print_traceback(show: bool) -> None:
    if show:
        traceback.print_exc()


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings as one line on stderr, like errors (no source line)."""
    print(f"warning: {message}", file=sys.stderr if file is None else file)


def _one_line(error: BaseException) -> str:
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return lines[-1] if len(lines) > 1 and lines[0].startswith(("Error in", ".../")) else " ".join(lines)


if __name__ == "__main__":
    sys.exit(main())
