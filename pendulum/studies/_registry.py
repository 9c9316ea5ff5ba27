"""The registry of studies: one entry per study, from which its command, its figure, its file check and its docs follow.

A study is one module and one :class:`Study` entry.  The module holds the study function (its
own arguments, then ``settings=`` and the execution keywords), its figure, its command-line
options and the variables its Dataset holds.  The entry names them, and then:

- ``pendulum study <command>`` is built from it (:mod:`pendulum.commands.study`): the study's
  options, plus the ones every study shares;
- :func:`plot_study` draws a Dataset with the figure of its ``attrs["study"]``;
- :func:`pendulum.studies.load` checks a saved Dataset for the study's variables;
- :data:`pendulum.studies.STUDIES` lists the built-in names, and ``tests/test_study_registry.py``
  checks that the docs page of each entry describes it.
"""

from __future__ import annotations

import argparse
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from pendulum.errors import InputError, InputTypeError
from pendulum.studies import _basin, _figures, _limits, _optimal, _robustness
from pendulum.studies._runs import RunSettings

if TYPE_CHECKING:  # matplotlib and xarray are imported when a study runs or a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["REGISTRY", "Study", "plot_study", "register_study", "study_variables"]

#: The keywords every study function takes besides its own arguments (the command line passes them).
STUDY_KEYWORDS = ("settings", "executor", "chunk_timeout", "progress")

#: Subcommands of ``pendulum study`` that are not studies.
RESERVED_COMMANDS = ("plot",)


@dataclass(frozen=True, kw_only=True)
class Study:
    """One study: its name, function, figure, command-line options and docs, as the package finds them.

    Parameters
    ----------
    name : str
        The study's name, as its Datasets' ``attrs["study"]`` (a lowercase
        identifier); the command is ``pendulum study <name>`` with ``-`` for ``_``.
    function : callable
        The study: ``function(<its own arguments>, *, settings=RunSettings(),
        executor=None, chunk_timeout=None, progress=True) -> xarray.Dataset``,
        with ``attrs["study"] == name``.
    figure : callable
        ``figure(dataset) -> matplotlib.figure.Figure``, what :func:`plot_study` draws.
    summary : str
        One line: the command's help, and what the study answers.
    add_options : callable
        ``add_options(parser)`` adds the study's own options to its
        ``argparse`` subcommand (the shared ones are added by the command).
    arguments : callable
        ``arguments(args, settings) -> dict``: the study's keyword arguments
        from the parsed options, checked (:class:`~pendulum.errors.InputError`
        naming the option); ``settings`` is built from the shared options, and
        the dict may hold a ``"settings"`` derived from it (a limit, say).
    variables : callable, optional
        ``variables(attrs) -> {name: dims}``: the variables every Dataset of the
        study holds, which :func:`~pendulum.studies.load` requires of a saved one
        (default: none required).
    report : callable, optional
        ``report(dataset) -> dict``: what ``--json`` adds to the summary beyond the
        attrs every study has (default: nothing).
    description : str
        The command's description (default: ``summary``).
    docs : str
        The docs page that describes the study (``docs/<docs>.rst``), naming its
        function and its command.

    Raises
    ------
    InputError
        For a name that is no lowercase identifier or is reserved (``plot``), an
        empty or multi-line summary, or a function without the keywords
        ``settings``, ``executor``, ``chunk_timeout`` and ``progress``; an
        :class:`~pendulum.errors.InputTypeError` for a field that is not callable.

    Examples
    --------
    >>> from pendulum.studies import REGISTRY
    >>> basin = REGISTRY["basin_monte_carlo"]
    >>> basin.command, basin.function.__name__, basin.figure.__name__
    ('basin-monte-carlo', 'basin_monte_carlo', 'basin_figure')
    """

    name: str
    function: Callable[..., Any]
    figure: Callable[[Any], Figure]
    summary: str
    add_options: Callable[[argparse.ArgumentParser], None]
    arguments: Callable[[argparse.Namespace, RunSettings], dict]
    variables: Callable[[Mapping], dict[str, tuple[str, ...]]] | None = None
    report: Callable[[Any], dict] | None = None
    description: str = ""
    docs: str = "studies"

    def __post_init__(self) -> None:
        name = self.name
        if not isinstance(name, str) or not name.isidentifier() or name != name.lower() or name.startswith("_"):
            raise InputError(f"Study.name must be a lowercase identifier such as 'basin', got {name!r}")
        if self.command in RESERVED_COMMANDS:
            raise InputError(f"Study.name {name!r} is taken by the command 'pendulum study {self.command}'")
        for field in ("function", "figure", "add_options", "arguments"):
            if not callable(getattr(self, field)):
                raise InputTypeError(f"Study {name!r}: {field} must be callable, got {getattr(self, field)!r}")
        for field in ("variables", "report"):
            if getattr(self, field) is not None and not callable(getattr(self, field)):
                raise InputTypeError(f"Study {name!r}: {field} must be callable or None, got {getattr(self, field)!r}")
        for field in ("summary", "description", "docs"):
            if not isinstance(getattr(self, field), str):
                raise InputTypeError(f"Study {name!r}: {field} must be a string")
        if not self.summary.strip() or "\n" in self.summary:
            raise InputError(f"Study {name!r}: summary must be one line, got {self.summary!r}")
        parameters = inspect.signature(self.function).parameters
        missing = [k for k in STUDY_KEYWORDS if k not in parameters]
        if missing:
            raise InputError(
                f"Study {name!r}: its function must take the keywords {', '.join(STUDY_KEYWORDS)} (the command "
                f"line passes them); {self.function.__name__} lacks {', '.join(missing)}"
            )

    @property
    def command(self) -> str:
        """The subcommand: ``pendulum study <command>``, the name with ``-`` for ``_``."""
        return self.name.replace("_", "-")


_ENTRIES: dict[str, Study] = {}

#: The registered studies by name (read-only; add one with :func:`register_study`), in registration order.
REGISTRY: Mapping[str, Study] = MappingProxyType(_ENTRIES)


def register_study(study: Study) -> Study:
    """Add ``study`` to :data:`REGISTRY`: its command, its figure and its file check follow from the entry.

    Parameters
    ----------
    study : Study
        The entry; its name must not be registered yet.

    Returns
    -------
    Study
        ``study``.

    Raises
    ------
    InputError
        If a study of that name is registered; an :class:`~pendulum.errors.InputTypeError`
        if ``study`` is not a :class:`Study`.

    Examples
    --------
    >>> register_study(REGISTRY["basin"])
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: a study named 'basin' is registered already; give yours another name
    """
    if not isinstance(study, Study):
        raise InputTypeError(f"study must be a pendulum.studies.Study, got {type(study).__name__}")
    if study.name in _ENTRIES:
        raise InputError(f"a study named {study.name!r} is registered already; give yours another name")
    _ENTRIES[study.name] = study
    return study


def _entry(dataset) -> Study:
    """The registry entry of ``dataset.attrs["study"]``; InputError naming the known studies."""
    study = getattr(dataset, "attrs", {}).get("study")
    if study not in _ENTRIES:
        raise InputError(f"not a study Dataset: attrs['study'] is {study!r}; expected one of {', '.join(_ENTRIES)}")
    return _ENTRIES[study]


def plot_study(dataset) -> Figure:
    """The figure of any study Dataset: the figure of the registered study ``dataset.attrs["study"]``.

    Parameters
    ----------
    dataset : xarray.Dataset
        A result of one of the studies (or one reloaded with :func:`pendulum.studies.load`).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If ``attrs["study"]`` is missing or not a registered study.

    Examples
    --------
    >>> from pendulum.studies import RunSettings, basin_monte_carlo
    >>> fig = plot_study(basin_monte_carlo(4, seed=2, settings=RunSettings(t_final=5.0), progress=False))
    >>> fig.axes[0].get_ylabel()
    'initial angular velocity θ̇₀ (rad/s)'
    """
    return _entry(dataset).figure(dataset)


def study_variables(attrs: Mapping) -> dict[str, tuple[str, ...]]:
    """The variables (and their dims) every Dataset of ``attrs["study"]`` holds; {} for a study not registered."""
    entry = _ENTRIES.get(attrs.get("study"))
    if entry is None or entry.variables is None:
        return {}
    return entry.variables(attrs)


# The built-in studies, in the order the command line lists them.
register_study(
    Study(
        name="basin",
        function=_basin.basin,
        figure=_figures.basin_figure,
        summary="success over a plane of initial states (default theta0 x thetadot0, 201x201, 30 s)",
        description="The basin of attraction of upright: a grid over two initial-state coordinates (the others zero).",
        add_options=_basin.add_basin_options,
        arguments=_basin.basin_arguments,
        variables=_basin.basin_variables,
    )
)
register_study(
    Study(
        name="basin_monte_carlo",
        function=_basin.basin_monte_carlo,
        figure=_figures.basin_figure,
        summary="success rate, with its 95 % Wilson interval, of initial states sampled from the 4-D box",
        description="The basin of attraction of upright sampled: N initial states drawn uniformly from the 4-D box "
        "of pendulum.studies.DEFAULT_BOX.",
        add_options=_basin.add_basin_monte_carlo_options,
        arguments=_basin.basin_monte_carlo_arguments,
        variables=_basin.sample_variables,
    )
)
register_study(
    Study(
        name="robustness",
        function=_robustness.robustness,
        figure=_figures.robustness_figure,
        summary="gains fixed, plant varied: admissible (local conditions) vs simulated swing-up from hanging",
        description="The paper's gains on plants around the nominal one (default M, m, l +-50 %, 21^3), the "
        "swing-up from x0 = [0.01, pi, 0, 0]; both rates and where they disagree.",
        add_options=_robustness.add_robustness_options,
        arguments=_robustness.robustness_arguments,
        variables=_robustness.robustness_variables,
    )
)
register_study(
    Study(
        name="robustness_monte_carlo",
        function=_robustness.robustness_monte_carlo,
        figure=_figures.robustness_figure,
        summary="robustness on plants sampled from the box around the nominal plant",
        description="The paper's gains on N plants drawn uniformly from the box of --spread around the nominal "
        "plant; both rates, with the Wilson interval of the success rate, and where they disagree.",
        add_options=_robustness.add_robustness_monte_carlo_options,
        arguments=_robustness.robustness_monte_carlo_arguments,
        variables=_robustness.robustness_monte_carlo_variables,
    )
)
register_study(
    Study(
        name="limits",
        function=_limits.limits,
        figure=_figures.limits_figure,
        summary="success from hanging and over a coarse basin against u_max and x_max",
        description="Force limits (--grid N values log-spaced from 10 to 500 N, or --u-max a,b,...) times track "
        "half-lengths (--x-max, default 0.5,1,2,inf); swing-up time and peak |x| from hanging.",
        add_options=_limits.add_limits_options,
        arguments=_limits.limits_arguments,
        variables=_limits.limits_variables,
        report=_limits.limits_report,
    )
)
register_study(
    Study(
        name="optimal",
        function=_optimal.optimal,
        figure=_figures.optimal_figure,
        summary="the least swing-up time (optimal control, IPOPT) over force limits x track half-lengths",
        description="The limits of the possible: for every --u-max and --x-max, the least time from hanging to "
        "upright at rest, by direct transcription (pendulum.optimal.swing_up); --t-final bounds the horizon.",
        add_options=_optimal.add_optimal_options,
        arguments=_optimal.optimal_arguments,
        variables=_optimal.optimal_variables,
        report=_optimal.optimal_report,
    )
)
