"""Hostile input, as a new user would type it: one-line errors naming the option, never a traceback.

Each case was reproduced on main before the fix (a traceback, a MemoryError, a silently ignored
option, or a misleading message).  Sizes are rejected against a documented limit before anything
is allocated, so every case here returns at once.
"""

import math
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

import pendulum
from pendulum.cli import main


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["equilibria", "--params", "l=1e200"], r"Params.J: the rod inertia m l\^2/3 overflows"),
        (["equilibria", "--params", "m=1e308,l=10,J=1"], r"Params: J \+ m l\^2 overflows"),
        (["simulate", "--t-final", "1e308"], "--t-final 1e\\+308 s at the default 200 output times"),
        (["simulate", "--t-final", "1e6"], "--t-final 1e\\+06 s at the default 200 output times"),
        (["simulate", "--n-points", "100000000"], "--n-points: 1 run\\(s\\) x 100000000 output times"),
        (["simulate", "--method", "rk4", "--dt", "1e-12"], "RK4 steps, more than the limit"),
        (["simulate", "--dt", "1e-3"], "--dt applies to --method rk4 only"),
        (["simulate", "--method", "rk4", "--rtol", "1e-6"], "--rtol applies to the adaptive methods only"),
        (["simulate", "--x0", "0,,3.14,0,0"], "--x0: expected 4 comma-separated numbers"),
        (["simulate", "--u-max=-1"], "--u-max must be a positive finite force in N, got -1.0"),
        (["simulate", "--x-max=-1"], "--x-max must be a positive finite track half-length in m, got -1.0"),
        (["simulate", "--x0=0,1e17,0,0", "--t-final", "1"], "wrap it into"),
        (["simulate", "--plot", "/tmp/figure.xyz"], "--plot: cannot write '/tmp/figure.xyz': the extension"),
        (["simulate", "--plot", "/"], "--plot: '/' is a directory"),
        (["simulate", "--plot", ""], "--plot: give a file name"),
        (["gains", "search", "--ranges", "k1=-1e308:1e308"], "too wide to sample"),
        (["gains", "search", "-n", "20000000"], "n must be an integer from 1 to 10,000,000"),
        (["plot", "region", "--resolution", "100000"], "resolution must be an integer from 3 to 2001"),
        (["plot", "region", "--dpi", "100000"], "--dpi must be from 10 to 1200"),
        (["plot", "region", "-o", ""], "-o/--output: give a file name"),
        (["plot", "region", "-o", "region.xyz"], "the extension must be one of"),
        (["plot", "region", "--fix", "k2=3"], "--fix: k2 is on an axis"),
        (["plot", "rootlocus", "--points", "10000000"], "--points must be from 2 to 100000"),
        (["plot", "rootlocus", "--range", "0:1e308"], "the closed-loop Jacobian overflows"),
        (["plot", "region", "--xlim=-1e308:1e308"], "too wide for float64"),
        (["equilibria", "--gains", "k2=1e308"], "the closed-loop Jacobian overflows"),
        (["conditions", "--gains", "k1=1e308,k2=1,k3=1,k4=1"], "the characteristic polynomial overflows"),
    ],
)
def test_bad_command_lines_give_one_line_naming_the_problem_and_exit_2(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: "), err
    assert re.search(message, err), err


def test_an_overflowing_force_is_one_line_without_casadi_warnings():
    # --k2 1e308 used to print ten CasADi "Inf detected" warnings before the error.
    argv = ["simulate", "--k2", "1e308", "--t-final", "1", "--method", "cvodes"]
    out = subprocess.run([sys.executable, "-m", "pendulum", *argv], capture_output=True, text=True)
    assert out.returncode == 1
    assert out.stderr.count("\n") == 1 and "error: non-finite: " in out.stderr, out.stderr
    default = subprocess.run([sys.executable, "-m", "pendulum", *argv[:-2]], capture_output=True, text=True)
    assert default.returncode == 1 and default.stderr.count("\n") == 1, default.stderr


def test_an_internal_error_says_it_is_a_bug_and_shows_the_traceback_only_under_debug(monkeypatch, capsys):
    from pendulum.commands import equilibria

    def broken(args):
        raise KeyError("oops")

    monkeypatch.setattr(equilibria, "run", broken)
    assert main(["equilibria"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error (a bug in pendulum" in err and "--traceback" in err
    assert main(["--traceback", "equilibria"]) == 1
    assert "Traceback" in capsys.readouterr().err


def test_a_warning_is_one_line_on_the_command_line():
    argv = ["simulate", "--t-final", "1", "--method", "rk4", "--dt", "10", "--n-points", "2", "--json"]
    out = subprocess.run([sys.executable, "-m", "pendulum", *argv], capture_output=True, text=True)
    assert out.returncode == 0
    assert out.stderr.startswith("warning: RK4 step h = 1 s is beyond the stability limit"), out.stderr
    assert out.stderr.count("\n") == 1


def test_the_reported_unstable_polynomial_is_not_called_a_boundary(capsys):
    assert main(["conditions", "--gains", "k1=2,k2=21,k3=0.0001,k4=0", "--equilibrium", "up"]) == 0
    out = capsys.readouterr().out
    assert "verdict: unstable" in out and "on the boundary" not in out
    eig = pendulum.eigenvalues("up", controller=pendulum.Unified(k1=2, k2=21, k3=1e-4, k4=0))
    assert eig.real.max() > 1.6  # +1.686 +- 1.850j


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (dict(ranges={"k1": "05"}), ValueError, "k1 must be a pair"),
        (dict(seed="abc"), ValueError, "seed must be a non-negative integer"),
        (dict(controller=[2, 140, 6, 60]), TypeError, "controller must be a controller"),
        (dict(rank_by="swing_up_time", t_final=0.0), ValueError, "t_final must be positive"),
        (dict(ranges={"k1": (0.0, math.inf)}), ValueError, "must be finite"),
    ],
)
def test_search_gains_rejects_what_it_used_to_misread(kwargs, error, message):
    with pytest.raises(error, match=message):
        pendulum.search_gains(n=10, **kwargs)


def test_a_short_ranked_search_does_not_blame_n_points_the_user_never_gave():
    found = pendulum.search_gains({"k2": (100, 200)}, n=5, seed=0, rank_by="swing_up_time", t_final=0.004)
    assert found.rank_by == "swing_up_time"


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        (dict(l=1e200), "Params.J: the rod inertia"),
        (dict(m=1e308, l=10.0), "Params.J: the rod inertia"),
        (dict(m=1e300, l=1e5, J=0.0), r"J \+ m l\^2 overflows"),
        (dict(M=1e308, m=1e308), r"\(M \+ m\)\(J \+ m l\^2\) overflows"),
    ],
)
def test_params_whose_derived_quantities_overflow_are_rejected_naming_them(fields, message):
    with pytest.raises(ValueError, match=message):
        pendulum.Params(**fields)


def test_plants_per_run_follow_the_same_rules():
    from pendulum.model import plant_rows

    with pytest.raises(ValueError, match="overflows"):
        plant_rows([[1e308, 1e308, 1.0, 9.81, 0.0, 1.0]])
    np.testing.assert_array_equal(plant_rows(pendulum.Params().vector()), pendulum.Params().vector()[None])


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex is not installed (Debian: texlive-latex-base)")
def test_the_latex_document_compiles_with_pdflatex(tmp_path, capsys):
    for extra in ([], ["--gains", "k1=2,k2=140,k3=6,k4=60"], ["--form", "paper"]):
        assert main(["conditions", "--format", "latex", *extra]) == 0
        (tmp_path / "conditions.tex").write_text(capsys.readouterr().out)
        result = subprocess.run(
            ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "conditions.tex"],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert result.returncode == 0, result.stdout[-2000:]
        assert (tmp_path / "conditions.pdf").stat().st_size > 10_000


def test_overflowing_gains_are_an_error_not_a_verdict():
    with pytest.raises(ValueError, match=r"gains\[1\]: the characteristic polynomial overflows"):
        pendulum.is_admissible([[2.0, 140.0, 6.0, 60.0], [1e308, 1e308, 1e308, 1e308]])


_START = [0.0, 0.1, 0.0, 0.0]


def _study_limits(**limit):
    from pendulum.studies import limits

    return limits(
        **{k: [v] for k, v in limit.items()}, shape=2, optimal_horizon=None, progress=False
    )  # one value of each given limit


# Every entry point that takes a force limit u_max and a track half-length x_max: the call (a function
# of one limit, or the command line before the option), and the limits for which inf means "no limit".
_LIMIT_ENTRY_POINTS = {
    "simulate": (lambda **limit: pendulum.simulate(_START, 0.1, **limit), {"x_max"}),
    "simulate_batch": (lambda **limit: pendulum.simulate_batch(_START, 0.1, **limit), {"x_max"}),
    "search_gains": (lambda **limit: pendulum.search_gains(n=10, rank_by="peak_force", **limit), {"x_max"}),
    "studies.limits": (_study_limits, {"u_max", "x_max"}),
    "pendulum simulate": (["simulate", "--t-final", "0.1"], {"u_max"}),  # --u-max inf or none: no limit
    "pendulum gains search": (["gains", "search", "-n", "10", "--rank-by", "peak_force"], {"u_max"}),
    "pendulum study basin": (["study", "basin"], {"u_max", "x_max"}),  # there the word inf means none
}


@pytest.mark.parametrize("name", ["u_max", "x_max"])
@pytest.mark.parametrize("entry", list(_LIMIT_ENTRY_POINTS))
def test_every_entry_point_refuses_the_same_bad_limits_with_one_message_naming_the_argument(capsys, entry, name):
    call, inf_means_none = _LIMIT_ENTRY_POINTS[entry]
    kind = "force in N" if name == "u_max" else "track half-length in m"
    for value in [0, -1, math.nan, True, "5", *([] if name in inf_means_none else [math.inf])]:
        number = not isinstance(value, (bool, str))
        if isinstance(call, list):  # the command line: exit status 2, one line naming the option
            option = "--" + name.replace("_", "-")
            text = "five" if isinstance(value, str) else str(value)  # "5" is a valid number when typed
            assert main([*call, f"{option}={text}"]) == 2, (entry, value)
            message = capsys.readouterr().err
            assert message.count("\n") == 1 and option in message, (value, message)
            if number:  # the rule of pendulum._validate.limit; text that is no number is refused before it
                assert f"{option} must be a positive finite {kind}, got {float(value)!r}" in message, message
            else:
                assert repr(text) in message, message
            continue
        with pytest.raises(ValueError) as error:
            call(**{name: value})
        message = str(error.value)
        assert "\n" not in message and f"{name} must be a positive" in message and kind in message, message
        assert message.endswith(f", got {float(value)!r}" if number else f", got {value!r}"), message
        assert ("finite" in message) != (name in inf_means_none), message  # says whether inf is allowed
