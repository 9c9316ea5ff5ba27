"""admissible_intervals over plants from micrograms to 1e15 kg, against an exact rational reference.

The reference is built here from the printed equations of motion (eqs. (1)-(2)), not from derive/:
linearised at theta = 0 and theta = pi under law (9), the closed loop is D0 q'' = K q + C q', so its
characteristic polynomial is det(s^2 D0 - s C - K), written out below with the plant's floats as
exact sympy Rationals.  Its Hurwitz matrix minors (generic, from the matrix) are exact polynomials
in the varied gain; sympy isolates their real roots exactly, and between them the exact Routh array
decides admissibility.
"""

from fractions import Fraction
from itertools import pairwise

import numpy as np
import pytest
import sympy

import pendulum
from pendulum import Params, Unified
from tests.reference_model import closed_loop_jacobian

GAINS = ("k1", "k2", "k3", "k4")
K = sympy.Symbol("k")


def _mul(a, b):
    out = [0] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] = out[i + j] + x * y
    return out


def _charpolys(params: Params, gains, number=Fraction):
    """Exact characteristic polynomials (coefficients, highest power first) at theta = 0 and theta = pi.

    ``gains`` are exact numbers or sympy expressions; the plant's floats become exact ``number``s.
    """
    M, m, l, g, beta, J = (number(float(v)) for v in params.vector())  # every float is exactly a rational
    k1, k2, k3, k4 = gains
    # polynomials in s, lowest power first.
    # up: (M+m) x'' + m l th'' = k1 x + k2 th + (k3 - beta) x' + k4 th';  m l x'' + (J + m l^2) th'' = m g l th
    x_row = [-k1, -(k3 - beta), M + m]
    up = [
        p - q
        for p, q in zip(_mul(x_row, [-m * g * l, 0, J + m * l**2]), _mul([-k2, -k4, m * l], [0, 0, m * l]), strict=True)
    ]
    # down (theta = pi + phi): cos(theta) = -1, sin(theta) = -phi
    down = [
        p - q
        for p, q in zip(_mul(x_row, [m * g * l, 0, J + m * l**2]), _mul([k2, -k4, -m * l], [0, 0, -m * l]), strict=True)
    ]
    return [[sympy.expand(c) if number is sympy.Rational else c for c in reversed(p)] for p in (up, down)]


def _hurwitz_minors(c):
    """Leading principal minors of the Hurwitz matrix of c[0] s^n + ... + c[n], c[0] > 0."""
    n = len(c) - 1
    H = sympy.Matrix(n, n, lambda i, j: c[2 * j - i + 1] if 0 <= 2 * j - i + 1 <= n else 0)
    return [H[:k, :k].det() for k in range(1, n + 1)]


def _routh_stable(c) -> bool:
    """Exact Routh array on Fractions: every root in the open left half-plane."""
    if c[0] < 0:
        c = [-x for x in c]
    rows = [c[0::2], c[1::2]]
    while len(rows[-1]) < len(rows[-2]):
        rows[-1].append(Fraction(0))
    for _ in range(len(c) - 2):
        top, bottom = rows[-2], rows[-1]
        if bottom[0] <= 0:
            return False
        nxt = [top[j + 1] - top[0] * bottom[j + 1] / bottom[0] for j in range(len(top) - 1)] + [Fraction(0)]
        rows.append(nxt)
    return all(r[0] > 0 for r in rows[: len(c)])


def _exact_admissible(params: Params, gains) -> bool:
    up, down = _charpolys(params, [Fraction(v) for v in gains])
    stable = _routh_stable(up)
    if stable:  # then the hanging equilibrium has a positive real root: its constant coefficient is negative
        assert down[-1] / down[0] < 0
    return stable


def _reference_intervals(gain: str, params: Params, controller: Unified):
    """Exact intervals of ``gain`` (as floats), from exact roots of the minors and the exact Routh array."""
    values = [sympy.Rational(float(getattr(controller, name))) for name in GAINS]
    values[GAINS.index(gain)] = K
    edges = set()
    for c in _charpolys(params, values, number=sympy.Rational):
        for poly in (*c[1:], *_hurwitz_minors(c)):
            p = sympy.Poly(poly, K)
            if p.degree() > 0:
                for (lo, hi), _ in p.intervals(eps=sympy.Rational(1, 10**40)):
                    edges.add((lo + hi) / 2)
    edges = sorted(edges)
    if not edges:
        probes, bounds = [sympy.Integer(0)], [(-np.inf, np.inf)]
    else:
        span = max(abs(edges[0]), abs(edges[-1]), edges[-1] - edges[0], 1)
        probes = [edges[0] - span, *((a + b) / 2 for a, b in pairwise(edges)), edges[-1] + span]
        bounds = list(zip([-np.inf, *edges], [*edges, np.inf], strict=True))
    out = []
    for (lo, hi), probe in zip(bounds, probes, strict=True):
        exact = [probe if name == gain else float(getattr(controller, name)) for name in GAINS]
        if not _exact_admissible(
            params, [Fraction(int(v.p), int(v.q)) if name == gain else v for v, name in zip(exact, GAINS, strict=True)]
        ):
            continue
        if out and out[-1][1] == lo:
            out[-1] = (out[-1][0], hi)
        else:
            out.append((lo, hi))
    return [(float(lo), float(hi)) for lo, hi in out]


def test_the_reference_polynomial_is_the_characteristic_polynomial_of_the_reference_model():
    params, gains = Params(M=2.0, m=0.7, l=0.4, beta=0.2, J=0.01), Unified(k1=3, k2=150, k3=5, k4=50)
    up, _ = _charpolys(params, [Fraction(float(v)) for v in gains.vector()[:4]])
    A = closed_loop_jacobian(np.zeros(4), gains.vector(), params.vector())
    np.testing.assert_allclose(np.array(up, dtype=float) / float(up[0]), np.poly(A), rtol=1e-10)


MASSES = (1e-6, 1e-3, 1.0, 1e3, 1e8, 1e14, 1e15)


def _designs(mass: float):
    """The paper's gains (for a heavy plant only k2 can be moved into the region), and gains scaled with the mass."""
    yield Unified()
    yield Unified(k1=2 * mass, k2=140 * mass, k3=6 * mass, k4=60 * mass)


@pytest.mark.parametrize("mass", MASSES)
def test_admissible_intervals_agree_with_exact_routh_hurwitz_and_is_admissible(mass):
    params = Params(M=mass, m=mass)
    for controller in _designs(mass):
        for gain in GAINS:
            got = pendulum.admissible_intervals(gain, params=params, controller=controller)
            want = _reference_intervals(gain, params, controller)
            assert len(got) == len(want), (gain, controller, got, want)
            for (lo, hi), (want_lo, want_hi) in zip(got, want, strict=True):
                for edge, want_edge in ((lo, want_lo), (hi, want_hi)):
                    assert edge == pytest.approx(want_edge, rel=1e-12, abs=0), (gain, controller, got, want)
            column = GAINS.index(gain)
            probes, expected = [], []
            for lo, hi in got:
                for edge, side in ((lo, 1), (hi, -1)):
                    if np.isfinite(edge):
                        step = 1e-7 * (abs(edge) or (hi - lo if np.isfinite(hi - lo) else 1.0))
                        probes += [edge + side * step, edge - side * step]
                        expected += [True, False]
            if not got:
                probes, expected = [float(getattr(controller, gain))], [False]
            trial = np.repeat(controller.vector()[None], len(probes), axis=0)
            trial[:, column] = probes
            verdict = pendulum.is_admissible(trial, params=params, controller=controller)
            np.testing.assert_array_equal(verdict, expected, err_msg=f"{gain} {controller} {got}")
            for row, ok in zip(trial, expected, strict=True):
                assert _exact_admissible(params, row[:4].tolist()) == ok


def test_the_issue_plant_of_1e15_kg_has_the_admissible_k2_it_accepts():
    params = Params(M=1e15, m=1e15)
    assert pendulum.is_admissible([2, 3e16, 6, 60], params=params)
    ((lo, hi),) = pendulum.admissible_intervals("k2", params=params)
    assert lo < 3e16 < hi == np.inf


def test_at_1e14_kg_the_k2_edge_is_the_closed_form_bound():
    # k2 > (M+m) g + k1 k4/(k3-beta) + g D (k3-beta)/(l m k4 - (J + m l^2)(k3-beta)), D = J(M+m) + M m l^2
    p = Params(M=1e14, m=1e14)
    M, m, l, g, beta, J = (Fraction(float(v)) for v in p.vector())
    k1, k3, k4 = Fraction(2), Fraction(6), Fraction(60)
    D = J * (M + m) + M * m * l**2
    bound = (M + m) * g + k1 * k4 / (k3 - beta) + g * D * (k3 - beta) / (l * m * k4 - (J + m * l**2) * (k3 - beta))
    ((lo, _),) = pendulum.admissible_intervals("k2", params=p)
    assert lo == pytest.approx(float(bound), rel=1e-13)  # 2.0131e15 (the 2.76e15 of the old finite differences)


def test_the_intervals_scale_with_the_plant_when_the_gains_do():
    base = {gain: pendulum.admissible_intervals(gain) for gain in GAINS}
    for mass in (1e-6, 1e12):
        scaled = Unified(k1=2 * mass, k2=140 * mass, k3=6 * mass, k4=60 * mass)
        params = Params(M=mass, m=mass, beta=1e-4 * mass)  # every coefficient a_i as for the paper's plant
        for gain in GAINS:
            got = pendulum.admissible_intervals(gain, params=params, controller=scaled)
            np.testing.assert_allclose(np.array(got) / mass, np.array(base[gain]), rtol=1e-12)


@pytest.mark.parametrize("mass", [1e-300, 1e-160])
def test_plants_too_light_for_float64_are_rejected_before_the_analysis(mass):
    with pytest.raises(ValueError, match=r"Params: .* underflows \(below 2\.225e-308"):
        Params(M=mass, m=mass)


def test_the_lightest_plant_params_accept_is_still_analysed():
    params = Params(M=1e-150, m=1e-150, beta=1e-154)  # (M + m)(J + m l^2) ~ 2.4e-301: normal
    got = pendulum.admissible_intervals(
        "k2", params=params, controller=Unified(k1=2e-150, k2=1.4e-148, k3=6e-150, k4=6e-149)
    )
    want = pendulum.admissible_intervals("k2")
    np.testing.assert_allclose(np.array(got) / 1e-150, np.array(want), rtol=1e-12)
