"""Parsing of the ``name=value,...`` options shared by subcommands."""

from __future__ import annotations

import math
from collections.abc import Iterable


def parse_number(raw: str, what: str) -> float:
    """``raw`` as a finite float, else ValueError ``"<what> is not a number"`` (or ``"is not finite"``)."""
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"{what} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{what} is not finite")
    return value


def parse_assignments(text: str, allowed: Iterable[str], option: str) -> dict[str, float]:
    """Parse ``"k1=2,k2=140"`` into ``{"k1": 2.0, "k2": 140.0}``.

    Raises ValueError with a one-line message naming the option and the bad
    piece: an unknown name, a missing ``=``, a repeated name, or a value that
    is not a finite number.
    """
    allowed = tuple(allowed)
    values: dict[str, float] = {}
    for piece in text.split(","):
        piece = piece.strip()
        if not piece:
            continue
        name, sep, raw = piece.partition("=")
        name, raw = name.strip(), raw.strip()
        if not sep or not name or not raw:
            raise ValueError(f"{option}: expected name=value, got {piece!r}")
        if name not in allowed:
            raise ValueError(f"{option}: unknown name {name!r}; expected one of {', '.join(allowed)}")
        if name in values:
            raise ValueError(f"{option}: {name} given twice")
        values[name] = parse_number(raw, f"{option}: {name}={raw!r}")
    return values
