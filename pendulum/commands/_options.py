"""Parsing of the ``name=value,...`` options shared by subcommands."""

from __future__ import annotations

import math
from collections.abc import Iterable

from pendulum._validate import limit
from pendulum.errors import InputError


def parse_number(raw: str, what: str) -> float:
    """``raw`` as a finite float, else ValueError ``"<what> is not a number"`` (or ``"is not finite"``)."""
    try:
        value = float(raw)
    except ValueError:
        raise InputError(f"{what} is not a number") from None
    if not math.isfinite(value):
        raise InputError(f"{what} is not finite")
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
            raise InputError(f"{option}: expected name=value, got {piece!r}")
        if name not in allowed:
            raise InputError(f"{option}: unknown name {name!r}; expected one of {', '.join(allowed)}")
        if name in values:
            raise InputError(f"{option}: {name} given twice")
        values[name] = parse_number(raw, f"{option}: {name}={raw!r}")
    return values


def plant_params(name: str, text: str, option: str = "--params"):
    """The plant named by ``--plant`` and its parameters from ``--params name=value,...`` (defaults for the rest);
    an unknown plant or parameter is an error that lists the valid ones."""
    from pendulum.model import plant

    try:
        chosen = plant(name)
    except InputError as error:
        raise InputError(f"--plant: {error}") from None
    return chosen, chosen.Params(**parse_assignments(text, tuple(p.name for p in chosen.parameters), option))


#: Largest --dpi accepted: a 12 x 7 inch figure at 1200 dpi is about 120 megapixels.
MAX_DPI = 1200


def parse_vector(text: str, names: tuple[str, ...], option: str) -> list[float]:
    """``"0.01,3.14,0,0"`` as one finite number per name, else ValueError naming the option and the piece."""
    pieces = [p.strip() for p in text.split(",")]
    if len(pieces) != len(names) or not all(pieces):
        raise InputError(f"{option}: expected {len(names)} comma-separated numbers {','.join(names)}, got {text!r}")
    return [parse_number(piece, f"{option}: {name}={piece!r}") for name, piece in zip(names, pieces, strict=True)]


def figure_path(path: str, option: str) -> str:
    """Check, before any work is done, that a figure can be written to ``path``; return it.

    The name must be a file (not a directory), in an existing directory that accepts
    a new file (:func:`pendulum._files.check_writable`), with an extension matplotlib
    can write; else ValueError naming the option.
    """
    import os

    from matplotlib.backend_bases import FigureCanvasBase

    from pendulum._files import check_writable

    if not path or not path.strip():
        raise InputError(f"{option}: give a file name, e.g. figure.png")
    if os.path.isdir(path):
        example = os.path.join(path, "figure.png")
        raise InputError(f"{option}: {path!r} is a directory; give a file name, e.g. {example}")
    folder = os.path.dirname(path) or "."
    if not os.path.isdir(folder):
        raise InputError(f"{option}: the directory {folder!r} does not exist")
    extension = os.path.splitext(path)[1].lstrip(".").lower()
    formats = FigureCanvasBase.get_supported_filetypes()
    if extension not in formats:
        raise InputError(f"{option}: cannot write {path!r}: the extension must be one of {', '.join(sorted(formats))}")
    return check_writable(path, option)


def check_dpi(dpi: int, option: str = "--dpi") -> int:
    """``dpi`` if 10 <= dpi <= :data:`MAX_DPI`, else ValueError naming the option."""
    if not 10 <= dpi <= MAX_DPI:
        raise InputError(f"{option} must be from 10 to {MAX_DPI}, got {dpi}")
    return dpi


def check_force_limit(u_max: float | str | None, option: str = "--u-max") -> float | None:
    """``u_max`` as a positive finite force (N), or None for no limit, else ValueError naming the option.

    No limit is None, ``inf``, or the text ``"inf"``/``"none"`` (any case), as ``pendulum study --u-max``
    takes it; any other text must be a number.
    """
    if isinstance(u_max, str):
        text = u_max.strip().lower()
        if text in ("inf", "+inf", "none"):
            return None
        try:
            u_max = float(text)
        except ValueError:
            raise InputError(f"{option} must be a positive force in N, or inf/none (no limit), got {u_max!r}") from None
    if u_max == math.inf:
        return None
    return limit("", option, u_max, unit="N", allow_inf=False)


def check_track_limit(x_max: float | None, option: str = "--x-max") -> float | None:
    """``x_max`` if None or a positive finite track half-length (m), else ValueError naming the option."""
    return limit("", option, x_max, unit="m", allow_inf=False)


def with_compile_notes(run, args) -> int:
    """``run(args)`` with the compile notes on, or off under ``--quiet``; the setting is restored afterwards.

    ``--quiet`` silences a command's progress bar and the note that a new law is being compiled
    (:func:`pendulum.simulation.set_compile_notes`) for that command only, also when it is called in-process.
    """
    from pendulum.simulation import set_compile_notes

    before = set_compile_notes(not args.quiet)
    try:
        return run(args)
    finally:
        set_compile_notes(before)


def check_model_error(fraction: float, option: str = "--model-error") -> float:
    """``fraction`` if a finite number above -1 and at most 1 (0.2: the plant's m and l 20 % above the model's),
    else an InputError naming the option."""
    if not (math.isfinite(fraction) and -1 < fraction <= 1):
        raise InputError(
            f"{option} must be a fraction above -1 and at most 1 (0.2: the plant 20 % off the model; 0: none), "
            f"got {fraction!r}"
        )
    return fraction
