"""The Furuta analogue of law (9) (issue 19, item 4): what derive/ emitted for it against a closed loop built here.

The reference is the Furuta pendulum of tests/reference_plants.py (sympy.physics.mechanics from the conventions
alone) under the law written again here, ``tau = k1 (phi - phi_ref) - k2 sin(theta) + (k3 - c thetadot^2) phidot
- k4 thetadot``: its Jacobians by central differences, their eigenvalues and characteristic polynomials by numpy,
its trajectories by SciPy's DOP853.  Nothing of derive/, generated/ or pendulum/ enters the reference.
"""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest
import sympy
from scipy.integrate import solve_ivp

import pendulum
from pendulum.cli import main
from pendulum.errors import InputError
from tests import reference_plants as ref

PLANT = pendulum.plant("furuta")
DEFAULTS = {p.name: p.default for p in PLANT.parameters}
# The box of docs/scripts/furuta_unified.py's gain search: k1, k2, k3, k4 (c does not enter the linearisation).
LOW, HIGH = np.array([1e-5, 1e-2, 1e-3, 1e-4]), np.array([1.0, 10.0, 1.0, 1.0])
# An admissible set that settles the arm within 5 s (the defaults, the search's best swing-up, take longer).
BALANCING = {"k1": 0.001, "k2": 0.1, "k3": 0.003, "k4": 0.01, "c": 0.0}


def law(state, gains) -> float:
    phi, theta, phidot, thetadot = state
    k1, k2, k3, k4, c, phi_ref = gains
    return k1 * (phi - phi_ref) - k2 * math.sin(theta) + (k3 - c * thetadot**2) * phidot - k4 * thetadot


def closed_loop(state, gains, params) -> np.ndarray:
    return ref.furuta_rhs(state, law(state, gains), params)


def reference_jacobian(point, gains, params, h: float = 1e-6) -> np.ndarray:
    """Central differences of the reference closed loop, column by column."""
    columns = []
    for j in range(4):
        step = np.zeros(4)
        step[j] = h
        columns.append((closed_loop(point + step, gains, params) - closed_loop(point - step, gains, params)) / (2 * h))
    return np.column_stack(columns)


def rest(theta: float, phi_ref: float) -> np.ndarray:
    return np.array([phi_ref, theta, 0.0, 0.0])


def random_gains(rng, n: int) -> np.ndarray:
    rows = np.zeros((n, 6))
    rows[:, :4] = 10 ** rng.uniform(np.log10(LOW), np.log10(HIGH), (n, 4))
    rows[:, 4] = rng.uniform(0.0, 1e-3, n)
    rows[:, 5] = rng.uniform(-2.0, 2.0, n)
    return rows


@functools.cache
def conditions(which: str):
    """The emitted Routh-Hurwitz expressions, explicit bounds and Descartes deciders, as numpy functions."""
    from pendulum.generated.conditions import CONDITIONS, SYMBOLS

    symbols = [sympy.Symbol(name) for name in SYMBOLS["furuta_unified"]]
    local = {s.name: s for s in symbols}
    emitted = CONDITIONS["furuta_unified"]["general"][which]

    def compiled(text):
        return sympy.lambdify(symbols, sympy.sympify(text, locals=local), "numpy")

    hurwitz = [compiled(text) for text in emitted["hurwitz"].values()]
    explicit = [compiled(text) for text in emitted["explicit"].values()]
    descartes = [(sign, compiled(decider)) for sign, decider in emitted["descartes"]]
    return hurwitz, explicit, descartes


def _arguments(gains, params: dict) -> list:
    return [params[name] for name in ref.FURUTA_PARAMS] + list(gains)


def test_the_pivot_chases_the_centre_of_mass_under_positive_gains():
    # At phi = 0 the centre of mass is at y = -l_p sin(theta) (tests/reference_plants.py): theta > 0 puts it behind the
    # pivot, which moves along +y as phi grows.  The law's torque is then negative and turns the arm towards it.
    state = [0.0, 0.1, 0.0, 0.0]
    tau = float(pendulum.FurutaUnified().law()(state, pendulum.FurutaUnified().vector(), PLANT.Params().vector()))
    assert tau == pytest.approx(law(state, pendulum.FurutaUnified().vector()), rel=1e-14) and tau < 0
    assert ref.furuta_rhs(state, tau, DEFAULTS)[2] < 0  # phiddot < 0: the pivot moves to -y, under the centre of mass
    # With the literal signs (+k2 sin(theta), +k4 thetadot, i.e. k2, k4 < 0 here) no positive k2, k4 balances.
    literal = pendulum.FurutaUnified(k2=-0.1, k4=-0.01)
    assert not pendulum.is_admissible(params=PLANT.Params(), controller=literal)


@pytest.mark.parametrize("which, theta", [("up", 0.0), ("down", math.pi)])
def test_emitted_jacobians_are_finite_differences_of_the_independent_closed_loop(which, theta, rng):
    for gains in random_gains(rng, 12):
        params = {name: value * rng.uniform(0.7, 1.3) for name, value in DEFAULTS.items()}
        p = PLANT.Params(**params)
        A = pendulum.linearize(which, params=p, controller=pendulum.FurutaUnified().with_gains(gains))
        expected = reference_jacobian(rest(theta, gains[5]), gains, params)
        np.testing.assert_allclose(A, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())
        # and at the equilibrium as a state, by CasADi's derivative of the composed loop
        at_state = pendulum.linearize(rest(theta, gains[5]), params=p, controller=pendulum.FurutaUnified(*gains))
        np.testing.assert_allclose(at_state, A, rtol=1e-12, atol=1e-12 * np.abs(A).max())


@pytest.mark.parametrize("which, theta", [("up", 0.0), ("down", math.pi)])
def test_emitted_characteristic_polynomials_are_those_of_numpy_eigenvalues(which, theta, rng):
    for gains in random_gains(rng, 12):
        coeffs = pendulum.charpoly(which, params=PLANT.Params(), controller=pendulum.FurutaUnified(*gains))
        eigenvalues = np.linalg.eigvals(reference_jacobian(rest(theta, gains[5]), gains, DEFAULTS))
        expected = np.real(np.poly(eigenvalues))
        np.testing.assert_allclose(coeffs, expected, rtol=1e-5, atol=1e-7 * np.abs(expected).max())


def test_routh_hurwitz_conditions_and_descartes_patterns_agree_with_the_eigenvalues_on_random_gains(rng):
    gains = random_gains(rng, 400)
    stable, decided = {}, {}
    for which, theta in (("up", 0.0), ("down", math.pi)):
        hurwitz, explicit, descartes = conditions(which)
        args = _arguments(gains.T, DEFAULTS)
        holds = np.logical_and.reduce([f(*args) > 0 for f in hurwitz])
        # each condition reduced to a bound on one gain holds exactly where the condition does
        for f, g in zip(hurwitz, explicit, strict=True):
            np.testing.assert_array_equal(np.broadcast_to(g(*args), holds.shape), f(*args) > 0)
        eigenvalues = np.array([np.linalg.eigvals(reference_jacobian(rest(theta, k[5]), k, DEFAULTS)) for k in gains])
        rightmost = eigenvalues.real.max(axis=1)
        clear = np.abs(rightmost) > 1e-6 * np.abs(eigenvalues).max(axis=1)
        np.testing.assert_array_equal(holds[clear], rightmost[clear] < 0)
        # Descartes: each decider has the sign of its coefficient of the characteristic polynomial
        coefficients = np.real(np.array([np.poly(e) for e in eigenvalues]))
        for i, (sign, decider) in enumerate(descartes):
            values = np.broadcast_to(decider(*args) * (1 if sign == "+" else -1), (len(gains),))
            big = np.abs(coefficients[:, i]) > 1e-6 * np.abs(coefficients).max(axis=1)
            np.testing.assert_array_equal(np.sign(values[big]), np.sign(coefficients[big, i]))
        stable[which], decided[which] = rightmost < 0, clear
    assert 50 < stable["up"].sum() < 350  # both verdicts are exercised
    assert not stable["down"].any()  # k1 > 0: the hanging equilibrium is never stable
    admissible = pendulum.is_admissible(gains, params=PLANT.Params(), controller=pendulum.FurutaUnified())
    np.testing.assert_array_equal(admissible[decided["up"]], stable["up"][decided["up"]])


def test_the_k2_interval_starts_where_the_rightmost_upright_eigenvalue_crosses_the_axis():
    controller = pendulum.FurutaUnified()
    ((low, high),) = pendulum.admissible_intervals("k2", params=PLANT.Params(), controller=controller)
    assert high == math.inf
    for k2, sign in ((low * (1 - 1e-4), 1), (low * (1 + 1e-4), -1)):
        gains = controller.vector()
        gains[1] = k2
        rightmost = np.linalg.eigvals(reference_jacobian(rest(0.0, 0.0), gains, DEFAULTS)).real.max()
        assert np.sign(rightmost) == sign, (k2, rightmost)


def test_balancing_from_near_upright_agrees_with_scipy_on_the_independent_dynamics():
    controller = pendulum.FurutaUnified(**BALANCING, phi_ref=0.3)
    x0 = [0.0, 0.2, 0.0, 0.0]
    t = np.linspace(0.0, 5.0, 51)
    run = pendulum.simulate(x0, 5.0, params=PLANT.Params(), controller=controller, n_points=51, rtol=1e-11,
                            atol=1e-11)  # fmt: skip
    gains = controller.vector()
    done = solve_ivp(lambda _t, s: closed_loop(s, gains, DEFAULTS), (0.0, 5.0), x0, method="DOP853", t_eval=t,
                     rtol=1e-12, atol=1e-12)  # fmt: skip
    assert done.success
    np.testing.assert_allclose(run.states, done.y.T, rtol=0, atol=1e-6)
    assert run.status == "converged", run.message
    assert abs(run.states[-1, 0] - 0.3) < 0.05 and abs(run.states[-1, 1]) < 0.01  # at phi_ref, upright


def test_each_runs_phi_ref_column_is_what_its_status_is_measured_against():
    rows = np.tile(pendulum.FurutaUnified(**BALANCING).vector(), (2, 1))
    rows[1, 5] = 1.0  # the second run is commanded to phi = 1 rad
    batch = pendulum.simulate_batch([0.0, 0.1, 0.0, 0.0], 8.0, params=PLANT.Params(),
                                    controller=pendulum.FurutaUnified(), gains=rows)  # fmt: skip
    assert batch.x_ref.tolist() == [0.0, 1.0]
    assert batch.status.tolist() == ["converged", "converged"]
    np.testing.assert_allclose(batch.final[:, 0], [0.0, 1.0], atol=0.05)


def test_gains_are_validated_where_they_enter():
    with pytest.raises(InputError, match=r"FurutaUnified\.k2 must be finite"):
        pendulum.FurutaUnified(k2=math.nan)
    with pytest.raises(InputError, match=r"gains must have shape \(6,\) ordered \['k1', 'k2'"):
        pendulum.FurutaUnified().with_gains([1.0, 2.0])
    with pytest.raises(pendulum.errors.InputTypeError, match="'furuta_unified' is written for the 'furuta' plant"):
        pendulum.charpoly("up", params=pendulum.Params(), controller=pendulum.FurutaUnified())


def run_cli(capsys, *argv):
    status = main(["conditions", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_prints_the_furuta_conditions_which_evaluate_to_the_reference_polynomials(capsys):
    status, out, _ = run_cli(capsys, "--plant", "furuta", "--format", "json")
    assert status == 0
    report = json.loads(out)
    names = [sympy.Symbol(n) for n in (*ref.FURUTA_PARAMS, "k1", "k2", "k3", "k4")]
    gains = np.array([0.002, 0.3, 0.004, 0.02, 0.0, 0.0])
    values = dict(zip(names, [DEFAULTS[n] for n in ref.FURUTA_PARAMS] + list(gains[:4]), strict=True))
    for which, theta in (("up", 0.0), ("down", math.pi)):
        parsed = [float(sympy.sympify(text, locals={s.name: s for s in names}).subs(values)) for text in
                  report[which]["charpoly"]]  # fmt: skip
        expected = np.real(np.poly(np.linalg.eigvals(reference_jacobian(rest(theta, 0.0), gains, DEFAULTS))))
        np.testing.assert_allclose(parsed, expected, rtol=1e-5)
    status, out, _ = run_cli(capsys, "--plant", "furuta", "--gains", "k1=0.002,k2=0.3,k3=0.004,k4=0.02")
    assert status == 0
    assert "== upright equilibrium (theta = 0, phi = phi_ref, at rest)" in out
    assert "plant: m_p=0.024, l_p=0.0645" in out and "k3 > b_p*k1/(g*l_p*m_p) + b_r" not in out  # substituted
    assert "admissible (up stable and down unstable): yes" in out
    assert "a4 has the sign of -k1: for every k1 > 0" in out
    status, symbolic, _ = run_cli(capsys, "--plant", "furuta")
    assert status == 0 and "k3 > b_p*k1/(g*l_p*m_p) + b_r" in symbolic and "c and phi_ref do not enter" in symbolic


def test_cli_cartpole_is_the_default_plant(capsys):
    assert run_cli(capsys, "--plant", "cartpole")[1] == run_cli(capsys)[1]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--plant", "segway"], "--plant: unknown plant 'segway'; the plants are 'cartpole', 'double_cartpole'"),
        (
            ["--plant", "double_cartpole"],
            "no stability conditions for the 'double_cartpole' plant; it does for cartpole",
        ),
        (["--plant", "furuta", "--form", "paper"], "--form paper: the 'furuta' plant's conditions are emitted in"),
        (["--plant", "furuta", "--params", "M=1"], "--params: unknown name 'M'; expected one of m_p, l_p"),
        (["--plant", "furuta", "--gains", "x_ref=1"], "--gains: unknown name 'x_ref'; expected one of k1, k2, k3, k4"),
    ],
)
def test_cli_usage_errors_name_the_remedy(capsys, argv, message):
    status, out, err = run_cli(capsys, *argv)
    assert status == 2 and not out
    assert message in err and "Traceback" not in err


def test_the_default_gains_swing_up_from_hanging_as_scipy_does_on_the_independent_model():
    """The finding of docs/findings.rst (*The unified law on a Furuta pendulum*): the defaults, the search's best
    set, swing the QUBE-Servo 2 up from 0.01 rad off hanging, with about 1.5 N m and two turns of the arm; the
    first 4 s (the swing-up and the catch, at 2.7 s) agree with DOP853 on the reference model."""
    controller = pendulum.FurutaUnified()
    x0 = [0.0, math.pi - 0.01, 0.0, 0.0]
    run = pendulum.simulate(x0, 20.0, params=PLANT.Params(), controller=controller, n_points=2001, rtol=1e-10,
                            atol=1e-10)  # fmt: skip
    assert run.status == "converged", run.message
    gains = controller.vector()
    t = run.t[run.t <= 4.0 + 1e-9]
    done = solve_ivp(lambda _t, s: closed_loop(s, gains, DEFAULTS), (0.0, 4.0), x0, method="DOP853", t_eval=t,
                     rtol=1e-11, atol=1e-11)  # fmt: skip
    assert done.success
    np.testing.assert_allclose(run.states[: t.size], done.y.T, rtol=0, atol=1e-3)  # |phidot| peaks near 64 rad/s
    assert abs(math.remainder(done.y[1, -1], 2 * math.pi)) < 0.05  # SciPy's run is upright at 4 s too
    torque = np.array([law(s, gains) for s in done.y.T])
    assert 1.0 < np.abs(torque).max() < 2.0 and np.abs(done.y[0]).max() > 2 * math.pi
    # the QUBE-Servo 2's stall torque is about 0.05 N m: clipped there, the same gains do not swing it up
    assert pendulum.simulate(x0, 20.0, params=PLANT.Params(), controller=controller, u_max=0.05).status != "converged"
