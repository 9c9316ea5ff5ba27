"""Command-line options of the studies: the parsers a study's registry entry uses, each error naming its option.

A study adds its own options to its ``pendulum study <name>`` subcommand and turns them into
its keyword arguments (see :class:`pendulum.studies.Study`); the options every study shares
(horizon, controller, output, scale-out) are the command's (:mod:`pendulum.commands.study`).
Everything here raises :class:`~pendulum.errors.InputError` with a one-line message that starts
with the option, so that the command line reports it as a usage error (exit status 2).
"""

from __future__ import annotations

import argparse
import math

from pendulum._validate import limit
from pendulum.errors import InputError
from pendulum.studies._runs import MAX_STUDY_RUNS, RunSettings

__all__ = [
    "add_limit_options",
    "check_runs_option",
    "check_samples",
    "parse_grid",
    "parse_limit",
    "parse_limit_list",
    "parse_names",
    "with_limit_options",
]


def parse_grid(text: str | None, dims: int, default: tuple[int, ...], option: str = "--grid") -> tuple[int, ...]:
    """``"NxM"`` (or ``"N"`` for every axis) as ``dims`` positive ints (``default`` for None), else InputError.

    Examples
    --------
    >>> parse_grid("3x4", 2, (201, 201)), parse_grid("5", 3, (21, 21, 21)), parse_grid(None, 2, (201, 201))
    ((3, 4), (5, 5, 5), (201, 201))
    """
    if text is None:
        return default
    pieces = text.lower().split("x")
    try:
        sizes = tuple(int(p) for p in pieces)
    except ValueError:
        raise InputError(f"{option}: expected {'x'.join(['N'] * dims)} with positive integers, got {text!r}") from None
    if len(sizes) == 1:
        sizes = sizes * dims
    if len(sizes) != dims:
        raise InputError(f"{option}: expected {dims} sizes ({'x'.join(['N'] * dims)}), got {text!r}")
    if any(n < 1 for n in sizes):
        raise InputError(f"{option}: grid sizes must be positive integers, got {text!r}")
    return sizes


def parse_limit(text: str | None, option: str, unit: str) -> float | None:
    """The number of a limit option, or None for no limit (not given, ``inf`` or ``none``).

    Examples
    --------
    >>> parse_limit("50", "--u-max", "N"), parse_limit("inf", "--u-max", "N")
    (50.0, None)
    """
    if text is None or text.strip().lower() in ("inf", "none"):
        return None
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{option} is not a number, got {text!r}") from None
    return limit("", option, value, unit=unit, allow_inf=False)  # no limit is spelled inf or none, not 1e999


def parse_limit_list(text: str, option: str, unit: str) -> list[float]:
    """``"10,50,inf"`` as distinct limits (inf: none), InputError naming ``option``.

    Examples
    --------
    >>> parse_limit_list("10, 50,inf", "--u-max", "N")
    [10.0, 50.0, inf]
    """
    values = []
    for piece in (p.strip() for p in text.split(",")):
        if not piece:
            continue
        value = parse_limit(piece, option, unit)
        values.append(math.inf if value is None else value)
    if not values:
        raise InputError(f"{option}: give at least one value")
    if len(set(values)) != len(values):
        raise InputError(f"{option}: a value is given twice in {values!r}")
    return values


def parse_names(text: str) -> tuple[str, ...]:
    """``"M, m,l"`` as ``("M", "m", "l")`` (empty pieces dropped); the study checks the names."""
    return tuple(piece.strip() for piece in text.split(",") if piece.strip())


def check_runs_option(runs: int, option: str) -> None:
    """InputError naming ``option`` when a study of ``runs`` runs exceeds :data:`~pendulum.studies.MAX_STUDY_RUNS`."""
    if runs > MAX_STUDY_RUNS:
        raise InputError(
            f"{option}: {runs:,} runs is more than the limit of {MAX_STUDY_RUNS:,} per study; ask for fewer"
        )


def check_samples(value: int, option: str) -> int:
    """A positive number of Monte-Carlo samples, within the study limit, else InputError naming ``option``."""
    if value < 1:
        raise InputError(f"{option} must be a positive number of samples, got {value}")
    check_runs_option(value, option)
    return value


def add_limit_options(parser: argparse.ArgumentParser) -> None:
    """``--u-max`` and ``--x-max``: one force limit and one track half-length for every run of the study."""
    parser.add_argument("--u-max", help="force limit, N (default: none)")
    parser.add_argument("--x-max", help="track half-length |x| <= x_max, m (default: none)")


def with_limit_options(args: argparse.Namespace, settings: RunSettings) -> RunSettings:
    """``settings`` with the limits of :func:`add_limit_options` (checked, naming the option)."""
    return settings.replace(
        u_max=parse_limit(args.u_max, "--u-max", "N"), x_max=parse_limit(args.x_max, "--x-max", "m")
    )
