"""Whose error it is decides the exit status: bad input 2, a failed computation 1, a bug in pendulum 1.

Bad input (:class:`pendulum.errors.InputError`, raised where the library validates what it is given)
is one line ``error: ...`` and exit status 2, like an argparse usage error.  A computation that
could not be done on valid input (:class:`pendulum.errors.PendulumError`) is one line and exit 1.
Any other exception, a plain ValueError or TypeError included, is a bug in pendulum: one line saying
so, exit 1, and the traceback under ``--traceback``.
"""

import numpy as np
import pytest

import pendulum
import pendulum.stability
from pendulum.cli import main
from pendulum.errors import InputError, InputTypeError, PendulumError, SimulationError


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["simulate", "--t-final", "-1"], "--t-final must be a positive number of seconds, got -1.0"),
        (["simulate", "--x0", "1,2,3"], "--x0: expected 4 comma-separated numbers x,theta,xdot,thetadot"),
        (["simulate", "--x0=0,pi,0,0"], "--x0: theta='pi' is not a number"),
        (["simulate", "--params", "l=-1"], "Params.l must be positive, got -1.0"),
        (["simulate", "--k2", "1e400"], "Unified.k2 must be finite, got inf"),  # argparse reads 1e400 as inf
        (["simulate", "--u-max=-1"], "--u-max must be a positive finite force in N, got -1.0"),
        (["equilibria", "--gains", "k2=1e308"], "the closed-loop Jacobian overflows"),
        (["conditions", "--gains", "k9=1"], "--gains: unknown name 'k9'"),
        (["conditions", "--form", "paper", "--params", "beta=1"], "--form paper fixes beta = 0"),
        (["conditions", "--gains", "k1=1e308,k2=1,k3=1,k4=1"], "the characteristic polynomial overflows"),
        (["gains", "search", "--ranges", "k1=5:1"], "--ranges: 'k1=5:1' needs finite low <= high"),
        (["gains", "search", "-n", "20000000"], "n must be an integer from 1 to 10,000,000"),
        (["plot", "region", "--resolution", "2"], "resolution must be an integer from 3 to 2001"),
        (["plot", "rootlocus", "--dpi", "5"], "--dpi must be from 10 to 1200, got 5"),
        (["compare", "--t-final", "0"], "--t-final must be a positive number of seconds, at most 1000"),
        (["animate", "-o", "swingup.txt"], "--output: the animation is a .gif or an .mp4"),
    ],
)
def test_bad_input_through_the_command_line_is_one_error_line_and_exit_2(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: "), err
    assert message in err, err
    assert "Traceback" not in err and "internal error" not in err


def _break_linearize(monkeypatch, error: Exception) -> None:
    """Make ``pendulum equilibria`` fail inside its computation (pendulum.stability.linearize) with ``error``."""

    def broken(*args, **kwargs):
        raise error

    monkeypatch.setattr(pendulum.stability, "linearize", broken)


@pytest.mark.parametrize(
    "error",
    [
        ValueError("operands could not be broadcast together"),  # a plain ValueError is a bug, not bad input
        TypeError("unsupported operand type(s)"),
        ZeroDivisionError("float division by zero"),
        np.linalg.LinAlgError("Singular matrix"),  # a third-party library's ValueError
    ],
    ids=["ValueError", "TypeError", "ZeroDivisionError", "LinAlgError"],
)
def test_an_error_inside_a_computation_is_an_internal_error_exit_1_naming_traceback(monkeypatch, capsys, error):
    _break_linearize(monkeypatch, error)
    assert main(["equilibria"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("internal error (a bug in pendulum, please report it): "), err
    assert f"{type(error).__name__}: {error}" in err and "rerun with --traceback" in err, err


@pytest.mark.parametrize(
    "argv",
    [["--traceback", "equilibria"], ["equilibria", "--traceback"], ["--debug", "equilibria"]],
    ids=["before the command", "after the command", "--debug, the old name"],
)
def test_traceback_prints_the_traceback_of_an_internal_error(monkeypatch, capsys, argv):
    _break_linearize(monkeypatch, ZeroDivisionError("float division by zero"))
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.startswith("Traceback (most recent call last):"), err
    assert "in broken" in err  # the frame where the bug is
    last = err.strip().splitlines()[-1]
    assert last == "internal error (a bug in pendulum, please report it): ZeroDivisionError: float division by zero"


def test_traceback_also_shows_where_bad_input_was_refused_and_keeps_exit_2(capsys):
    assert main(["simulate", "--t-final", "-1", "--traceback"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("Traceback (most recent call last):") and "InputError" in err, err
    assert err.strip().splitlines()[-1] == "error: --t-final must be a positive number of seconds, got -1.0"


def test_traceback_is_listed_in_the_help_and_debug_is_not(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert "--traceback" in out and "--debug" not in out


def test_a_failed_simulation_is_one_error_line_and_exit_1(monkeypatch, capsys):
    def failing(*args, **kwargs):
        raise SimulationError("the integration failed at t = 1.5 s: the state is not finite", 1.5)

    monkeypatch.setattr(pendulum.simulation, "simulate", failing)
    assert main(["simulate", "--t-final", "2"]) == 1
    err = capsys.readouterr().err
    assert err == "error: the integration failed at t = 1.5 s: the state is not finite\n"


def test_any_pendulum_error_is_exit_1_not_a_bug(monkeypatch, capsys):
    from pendulum.simulation import CompilerError

    _break_linearize(monkeypatch, CompilerError("gcc failed to compile f.c"))
    assert main(["equilibria"]) == 1
    assert capsys.readouterr().err == "error: gcc failed to compile f.c\n"


@pytest.mark.parametrize(
    ("error", "status", "message"),
    [
        (KeyboardInterrupt(), 130, ""),
        (BrokenPipeError(), 0, ""),
        (MemoryError(), 1, "error: out of memory; ask for a smaller computation"),
    ],
    ids=["KeyboardInterrupt", "BrokenPipeError", "MemoryError"],
)
def test_interrupts_closed_pipes_and_memory_keep_their_exit_status(monkeypatch, capsys, error, status, message):
    _break_linearize(monkeypatch, error)
    assert main(["equilibria"]) == status
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == (1 if message else 0), err


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: pendulum.Params(m=-1), "Params.m must be positive, got -1.0"),
        (lambda: pendulum.Params(l="0.3"), "Params.l must be a real number, got '0.3'"),
        (lambda: pendulum.Unified(k2=float("nan")), "Unified.k2 must be finite"),
        (lambda: pendulum.EnergyLQR(R=-1.0), "EnergyLQR.R must be positive"),
        (lambda: pendulum.paper_case(3), "the paper has cases 1 and 2, got 3"),
        (lambda: pendulum.linearize("sideways"), "equilibrium must be 'up', 'down' or a state array"),
        (lambda: pendulum.hurwitz([0.0, 1.0, 2.0]), "the leading coefficient must be nonzero"),
        (lambda: pendulum.is_admissible([[1e308] * 4]), r"gains[0]: the characteristic polynomial overflows"),
        (lambda: pendulum.search_gains(n=0), "n must be an integer from 1 to 10,000,000, got 0"),
        (lambda: pendulum.simulation.check_output_size(10**9, 10), "run(s) x 10 output times"),
        (lambda: pendulum.simulation.compute_metrics([0.0], [[0.0] * 4], [0.0]), "with N >= 2"),
    ],
    ids=lambda value: value if isinstance(value, str) else None,
)
def test_the_library_reports_bad_values_as_input_errors(call, message):
    with pytest.raises(InputError) as error:
        call()
    assert message in str(error.value)
    assert isinstance(error.value, ValueError)  # what callers catching ValueError still see
    assert not isinstance(error.value, PendulumError)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: pendulum.eigenvalues("up", params=pendulum.Unified()), "params must be a pendulum.Params"),
        (lambda: pendulum.linearize("up", controller=pendulum.Params()), "controller must be a controller"),
        (lambda: pendulum.simulation.set_compile_notes("yes"), "enabled must be True or False"),
    ],
    ids=["params", "controller", "set_compile_notes"],
)
def test_the_library_reports_arguments_of_the_wrong_type_as_input_type_errors(call, message):
    with pytest.raises(InputTypeError, match=message) as error:
        call()
    assert isinstance(error.value, TypeError) and isinstance(error.value, InputError)
