"""``pendulum conditions``: its JSON, text and LaTeX against numbers computed elsewhere."""

import functools
import json
import re
import subprocess
import sys

import numpy as np
import pytest
import sympy
from scipy.optimize import brentq

import pendulum
from pendulum import Params, Unified
from pendulum.cli import main
from tests import reference_model as ref

NAMES = ("M", "m", "l", "g", "beta", "J", "k1", "k2", "k3", "k4")
SYMS = {name: sympy.Symbol(name) for name in NAMES}


def reference_k2_bound() -> float:
    """The smallest k2 (k1, k3, k4 = 2, 6, 60, the paper's plant) at which upright is stable: where the rightmost
    eigenvalue of the complex-step Jacobian of tests/reference_model.py crosses the imaginary axis (brentq)."""
    plant = [1.0, 1.0, 0.3, 9.81, 1e-4, 0.03]

    def rightmost(k2):
        A = ref.closed_loop_jacobian(np.zeros(4), [2.0, k2, 6.0, 60.0, 3.0, 0.0], plant)
        return np.linalg.eigvals(A).real.max()

    return brentq(rightmost, 30.0, 60.0, xtol=1e-12)


def run_cli(capsys, *argv):
    status = main(["conditions", *argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def symbolic_json():
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert main(["conditions", "--format", "json"]) == 0
    return json.loads(buffer.getvalue())


def numbers(params: Params, gains: Unified) -> dict:
    values = dict(zip(("M", "m", "l", "g", "beta", "J"), params.vector(), strict=True))
    values.update(k1=gains.k1, k2=gains.k2, k3=gains.k3, k4=gains.k4)
    return {SYMS[k]: v for k, v in values.items()}


def value(text: str, subs: dict) -> float:
    """The expression ``text`` at the numbers ``subs`` (by symbol), in floats."""
    return float(_parsed(text)(*(subs[SYMS[name]] for name in NAMES)))


@functools.cache
def _parsed(text: str):
    """``text`` parsed by SymPy once, as a function of NAMES (each test evaluates the same strings many times)."""
    return sympy.lambdify([SYMS[name] for name in NAMES], sympy.sympify(text, locals=SYMS), modules="math")


def random_cases(rng, n):
    for _ in range(n):
        params = Params(
            M=rng.uniform(0.3, 3),
            m=rng.uniform(0.1, 2),
            l=rng.uniform(0.1, 1),
            beta=rng.uniform(0, 1),
            J=rng.uniform(0, 0.2),
        )
        gains = Unified(k1=rng.uniform(-2, 20), k2=rng.uniform(0, 300), k3=rng.uniform(-2, 20), k4=rng.uniform(0, 150))
        yield params, gains


def test_json_has_exactly_the_documented_keys_per_equilibrium(symbolic_json):
    assert set(symbolic_json) == {"up", "down"}
    for entry in symbolic_json.values():
        assert set(entry) == {"charpoly", "hurwitz", "descartes"}
        assert len(entry["charpoly"]) == 5 and entry["charpoly"][0] == "1"
        assert len(entry["hurwitz"]) == 6 and len(entry["descartes"]) == 5
        for text in entry["charpoly"] + entry["hurwitz"] + entry["descartes"]:
            assert sympy.sympify(text, locals=SYMS).free_symbols <= set(SYMS.values())


def test_json_coefficient_strings_evaluate_to_charpoly_numbers(symbolic_json, rng):
    for params, gains in random_cases(rng, 25):
        subs = numbers(params, gains)
        for which in ("up", "down"):
            parsed = [value(t, subs) for t in symbolic_json[which]["charpoly"]]
            np.testing.assert_allclose(
                parsed, pendulum.charpoly(which, params=params, controller=gains), rtol=1e-10, atol=1e-12
            )


def test_json_hurwitz_inequalities_decide_stability_like_the_eigenvalues(symbolic_json, rng):
    for params, gains in random_cases(rng, 40):
        subs = numbers(params, gains)
        for which in ("up", "down"):
            holds = all(value(t, subs) > 0 for t in symbolic_json[which]["hurwitz"])
            max_real = pendulum.eigenvalues(which, params=params, controller=gains).real.max()
            if abs(max_real) > 1e-7:
                assert holds == (max_real < 0)


def test_json_descartes_pattern_has_the_signs_of_the_coefficients(symbolic_json, rng):
    for params, gains in random_cases(rng, 25):
        subs = numbers(params, gains)
        for which in ("up", "down"):
            signs = [np.sign(value(t, subs)) for t in symbolic_json[which]["descartes"]]
            np.testing.assert_array_equal(signs, np.sign(pendulum.charpoly(which, params=params, controller=gains)))


def test_params_are_substituted_leaving_only_gains(capsys):
    status, out, _ = run_cli(capsys, "--format", "json", "--params", "M=2,m=0.5,l=0.4,beta=0.1")
    assert status == 0
    report = json.loads(out)
    params, gains = Params(M=2, m=0.5, l=0.4, beta=0.1), Unified(k1=3, k2=90, k3=4, k4=40)
    subs = numbers(params, gains)
    for which in ("up", "down"):
        for text in report[which]["charpoly"] + report[which]["hurwitz"]:
            assert sympy.sympify(text, locals=SYMS).free_symbols <= {SYMS[k] for k in ("k1", "k2", "k3", "k4")}
        parsed = [value(t, subs) for t in report[which]["charpoly"]]
        np.testing.assert_allclose(parsed, pendulum.charpoly(which, params=params, controller=gains), rtol=1e-10)


def test_paper_form_matches_the_charpoly_of_the_beta_zero_rod_plant(capsys):
    status, out, _ = run_cli(capsys, "--format", "json", "--form", "paper", "--equilibrium", "up")
    assert status == 0
    report = json.loads(out)
    assert set(report) == {"up"}
    params, gains = Params(beta=0.0), Unified(k1=1, k2=50, k3=3, k4=20)
    parsed = [value(t, numbers(params, gains)) for t in report["up"]["charpoly"]]
    np.testing.assert_allclose(parsed, pendulum.charpoly("up", params=params, controller=gains), rtol=1e-10)


def test_gains_print_each_condition_with_value_verdict_and_the_eigenvalues(capsys):
    status, out, _ = run_cli(capsys, "--gains", "k1=2,k2=140,k3=6,k4=60")
    assert status == 0
    assert "plant: M=1, m=1, l=0.3, g=9.81, beta=0.0001, J=0.03" in out
    assert out.count(": holds]") >= 6  # every upright condition holds at the paper's gains
    for eig in pendulum.eigenvalues("up", params=Params(), controller=Unified()):
        assert f"{eig.real:+.6f} {eig.imag:+.6f}j" in out
    assert "admissible (up stable and down unstable): yes" in out
    assert f"k2 alone may range over ({reference_k2_bound():.6g}, inf)" in out  # (40.1313, inf)


def test_gains_json_evaluation_agrees_with_the_api(capsys):
    status, out, _ = run_cli(capsys, "--format", "json", "--gains", "k1=2,k2=30,k3=6,k4=60", "--params", "M=1")
    assert status == 0
    up = json.loads(out)["up"]["evaluation"]
    gains = Unified(k2=30)
    assert (
        up["stable"]
        is bool(pendulum.hurwitz(pendulum.charpoly("up", params=Params(), controller=gains)).stable)
        is False
    )
    assert up["admissible"] is False
    np.testing.assert_allclose(up["coefficients"], pendulum.charpoly("up", params=Params(), controller=gains))


def test_text_shows_why_the_hanging_equilibrium_is_unstable_for_positive_k1(capsys):
    status, out, _ = run_cli(capsys)
    assert status == 0
    assert "a4 has the sign of -k1: for every k1 > 0" in out
    assert "k4 > (J + l**2*m)*(-beta + k3)/(l*m)" in out  # the a1 bound, factored
    assert "k3 > beta" in out and "k1 > 0" in out


def test_latex_is_a_complete_document_with_balanced_braces_and_environments(capsys):
    for extra in ([], ["--form", "paper"], ["--params", "M=2", "--gains", "k2=100"]):
        status, out, _ = run_cli(capsys, "--format", "latex", *extra)
        assert status == 0
        assert out.startswith(r"\documentclass{article}") and out.rstrip().endswith(r"\end{document}")
        depth = 0
        for char in re.sub(r"\\[{}]", "", out):
            depth += {"{": 1, "}": -1}.get(char, 0)
            assert depth >= 0
        assert depth == 0
        begins = re.findall(r"\\begin\{([^}]*)\}", out)
        ends = re.findall(r"\\end\{([^}]*)\}", out)
        assert begins[0] == "document" and set(begins[1:]) <= {"align*", "center", "tabular"}
        assert sorted(begins) == sorted(ends)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--params", "M=abc"], "--params: M='abc' is not a number"),
        (["--params", "Q=1"], "--params: unknown name 'Q'"),
        (["--params", "M"], "--params: expected name=value"),
        (["--params", "l=-1"], "Params.l must be positive"),
        (["--gains", "k5=1"], "--gains: unknown name 'k5'"),
        (["--form", "paper", "--params", "beta=0.1"], "--form paper fixes beta = 0"),
        (["--format", "pdf"], "invalid choice"),
        (["--equilibrium", "left"], "invalid choice"),
    ],
)
def test_bad_options_give_one_line_and_exit_status_2(capsys, argv, message):
    status, out, err = run_cli(capsys, *argv)
    assert status == 2 and out == ""
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_real_process_reports_malformed_params_without_traceback():
    done = subprocess.run(
        [sys.executable, "-m", "pendulum", "conditions", "--params", "M=1,,l="],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert done.stderr.startswith("error: --params: expected name=value") and "Traceback" not in done.stderr


def test_conditions_read_the_emitted_strings_without_importing_derive():
    code = (
        "import sys, io, contextlib; from pendulum.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()): status = main(['conditions'])\n"
        "assert status == 0 and not any(m == 'derive' or m.startswith('derive.') for m in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd="/")
    assert done.returncode == 0, done.stderr
