"""One registry drives the studies: a new study is one module plus one registry entry.

Every entry of ``pendulum.studies.REGISTRY`` is checked to have a ``pendulum study`` subcommand whose
parsed defaults make a call its function accepts, a figure, and a docs page that names its function
and its command; and a toy study defined in this file alone, once registered, runs from the command
line, saves, loads (with its variables checked) and redraws, with no other edit.
"""

from __future__ import annotations

import argparse
import inspect
import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from pendulum.cli import build_parser, main
from pendulum.errors import InputError, InputTypeError
from pendulum.studies import (
    REGISTRY,
    STUDIES,
    RunSettings,
    Study,
    _registry,
    basin,
    basin_monte_carlo,
    limits,
    load,
    optimal,
    plot_study,
    register_study,
    robustness,
    robustness_monte_carlo,
    save,
)

ROOT = Path(__file__).resolve().parent.parent
PNG = b"\x89PNG\r\n\x1a\n"


def study_commands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The subcommands of ``pendulum study``, by name, from the parser itself."""

    def subcommands(p):
        (action,) = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        return action.choices

    return dict(subcommands(subcommands(parser)["study"]))


def test_the_built_in_studies_are_the_registry_in_the_order_the_command_line_lists_them():
    assert STUDIES == ("basin", "basin_monte_carlo", "robustness", "robustness_monte_carlo", "limits", "optimal")
    assert tuple(REGISTRY)[: len(STUDIES)] == STUDIES
    functions = [REGISTRY[name].function for name in STUDIES]
    assert functions == [basin, basin_monte_carlo, robustness, robustness_monte_carlo, limits, optimal]


@pytest.mark.parametrize("name", STUDIES)
def test_every_study_has_a_subcommand_whose_defaults_make_a_call_its_function_accepts(name):
    study = REGISTRY[name]
    commands = study_commands(build_parser())
    assert study.command in commands and study.command == name.replace("_", "-")
    args = build_parser().parse_args(["study", study.command])
    assert args.study_entry is study
    settings = RunSettings(t_final=args.t_final)
    arguments = study.arguments(args, settings)
    arguments.setdefault("settings", settings)
    assert isinstance(arguments["settings"], RunSettings)
    # the call the command makes binds to the study's signature (without running it)
    inspect.signature(study.function).bind(**arguments, executor=None, progress=False)


@pytest.mark.parametrize("name", STUDIES)
def test_every_study_takes_one_settings_object_and_the_execution_keywords_and_none_of_its_fields(name):
    parameters = inspect.signature(REGISTRY[name].function).parameters
    assert parameters["settings"].default == RunSettings()
    for keyword in ("executor", "chunk_timeout", "progress"):
        assert parameters[keyword].kind is inspect.Parameter.KEYWORD_ONLY
    fields = {"t_final", "params", "controller", "tolerance", "method", "rtol", "atol", "output_dt", "chunk_size"}
    assert not fields & set(parameters), f"{name} still takes RunSettings fields {fields & set(parameters)}"
    if name not in ("limits", "optimal"):  # these sweep u_max and x_max: they are their own arguments
        assert not {"u_max", "x_max"} & set(parameters)


@pytest.mark.parametrize("name", STUDIES)
def test_every_study_has_a_figure_and_a_docs_page_naming_its_function_and_its_command(name):
    study = REGISTRY[name]
    assert callable(study.figure) and study.summary and "\n" not in study.summary
    page = (ROOT / "docs" / f"{study.docs}.rst").read_text()
    assert f"pendulum.studies.{study.function.__name__}`" in page, f"docs/{study.docs}.rst does not name it"
    assert f"pendulum study {study.command} " in page, (
        f"docs/{study.docs}.rst shows no `pendulum study {study.command}`"
    )


def test_plot_study_refuses_a_dataset_of_no_registered_study_naming_the_known_ones():
    with pytest.raises(InputError, match=r"attrs\['study'\] is 'nope'; expected one of basin, basin_monte_carlo"):
        plot_study(xr.Dataset(attrs={"study": "nope"}))


# --- a toy study, written here alone ------------------------------------------------------------------------


def toy(size: int = 3, *, settings=RunSettings(), executor=None, chunk_timeout=None, progress=True):
    """A study that runs nothing: ``size`` runs, the even ones successful."""
    success = np.arange(size) % 2 == 0
    dataset = xr.Dataset(
        {"status": ("run", np.where(success, "converged", "diverged")), "success": ("run", success)},
        coords={"run": np.arange(size)},
    )
    dataset.attrs = {"study": "toy", "t_final": settings.t_final, "success_rate": float(success.mean())}
    return dataset


def toy_figure(dataset):
    from matplotlib.figure import Figure

    fig = Figure()
    fig.subplots().set_title(f"toy of {dataset.sizes['run']} runs")
    return fig


def add_toy_options(parser):
    parser.add_argument("--size", type=int, default=3, help="runs")


def toy_arguments(args, settings):
    if args.size < 1:
        raise InputError(f"--size must be positive, got {args.size}")
    return {"size": args.size}


TOY = Study(
    name="toy",
    function=toy,
    figure=toy_figure,
    summary="a study that runs nothing",
    add_options=add_toy_options,
    arguments=toy_arguments,
    variables=lambda attrs: {"status": ("run",), "success": ("run",)},
    report=lambda dataset: {"toy_runs": int(dataset.sizes["run"])},
)


@pytest.fixture
def registered_toy():
    study = register_study(TOY)
    yield study
    _registry._ENTRIES.pop("toy")


def test_a_registered_toy_study_runs_saves_and_redraws_from_the_command_line_with_no_other_edit(
    registered_toy, tmp_path, capsys
):
    assert "toy" in study_commands(build_parser())
    saved, figure = tmp_path / "toy.nc", tmp_path / "toy.png"
    assert main(["study", "toy", "--size", "5", "--t-final", "7", "--json", "--quiet", "--save", str(saved)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert (report["study"], report["runs"], report["t_final"], report["toy_runs"]) == ("toy", 5, 7.0, 5)
    assert report["success_rate"] == pytest.approx(3 / 5)
    assert load(saved).success.values.tolist() == [True, False, True, False, True]
    assert plot_study(toy(4)).axes[0].get_title() == "toy of 4 runs"
    assert main(["study", "plot", str(saved), "-o", str(figure)]) == 0
    assert figure.read_bytes()[:8] == PNG
    assert main(["study", "toy", "--size", "0"]) == 2
    assert "--size must be positive, got 0" in capsys.readouterr().err


def test_load_refuses_a_saved_toy_study_without_a_variable_its_entry_requires(registered_toy, tmp_path):
    path = save(toy(3).drop_vars("success"), tmp_path / "toy.nc")
    with pytest.raises(InputError, match=r"is incomplete: no variable 'success'"):
        load(path)


@pytest.mark.parametrize(
    ("changes", "error", "words"),
    [
        (dict(name="plot"), InputError, "taken by the command 'pendulum study plot'"),
        (dict(name="Toy study"), InputError, "Study.name must be a lowercase identifier"),
        (dict(figure="toy.png"), InputTypeError, "figure must be callable"),
        (dict(summary="two\nlines"), InputError, "summary must be one line"),
        (dict(function=lambda size=3: None), InputError, "must take the keywords settings, executor"),
    ],
)
def test_a_study_entry_is_checked_when_it_is_made(changes, error, words):
    fields = {f: getattr(TOY, f) for f in ("name", "function", "figure", "summary", "add_options", "arguments")}
    with pytest.raises(error, match=words.replace("(", r"\(")):
        Study(**{**fields, **changes})


def test_a_second_study_of_a_registered_name_is_refused():
    with pytest.raises(InputError, match="a study named 'basin' is registered already"):
        register_study(REGISTRY["basin"])
