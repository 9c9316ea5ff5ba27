"""Region and root-locus figures: the shaded verdict, the boundary curves and the marks, checked."""

import numpy as np
import pytest

import pendulum
from pendulum import Params, Unified
from pendulum.stability._regions import region_figure, rootlocus_figure, slice_grid


def contour_vertices(ax, name):
    (contour,) = [c for c in ax.collections if c.get_gid() == name]
    return np.concatenate([path.vertices for path in contour.get_paths() if len(path.vertices)])


def test_shaded_map_is_the_eigenvalue_verdict_on_the_grid():
    fig = region_figure("k2", "k4", resolution=31, params=Params())
    shaded = fig.axes[0].images[0].get_array()
    _, _, gains = slice_grid("k2", "k4", resolution=31)
    flat = gains.reshape(-1, 6)
    by_jacobian = np.array(
        [np.linalg.eigvals(pendulum.linearize("up", params=Params(), gains=g)).real.max() < 0 for g in flat]
    )
    np.testing.assert_array_equal(shaded.astype(bool).ravel(), by_jacobian)  # down is unstable wherever k1 > 0


def test_delta3_boundary_passes_through_the_exact_k2_bound_at_the_papers_k4():
    fig = region_figure("k2", "k4", resolution=241, params=Params())
    vertices = contour_vertices(fig.axes[0], "Delta3")
    ((lo, _),) = pendulum.admissible_intervals("k2")  # 40.13 at k4 = 60 (others the paper's)
    near = vertices[np.abs(vertices[:, 1] - 60.0) < 1.0]
    assert near.size and np.min(np.abs(near[:, 0] - lo)) < 1.0


def test_a1_boundary_is_the_line_k4_equal_to_the_emitted_bound():
    fig = region_figure("k2", "k4", resolution=121, params=Params())
    vertices = contour_vertices(fig.axes[0], "a1")
    p = Params()
    bound = (p.J + p.m * p.l**2) * (6.0 - p.beta) / (p.m * p.l)  # k4 > (J + m l^2)(k3 - beta)/(m l), k3 = 6
    np.testing.assert_allclose(vertices[:, 1], bound, atol=1e-6)


def test_papers_gains_are_marked_inside_the_admissible_region():
    fig = region_figure("k1", "k3", resolution=41, params=Params())
    star = next(line for line in fig.axes[0].lines if line.get_marker() == "*")
    assert (star.get_xdata()[0], star.get_ydata()[0]) == (2.0, 6.0)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "paper's gains" in labels and "Delta3 = 0" in labels and "a4 = 0" in labels
    assert fig.axes[0].get_xlabel() == "k1 (N/m)" and fig.axes[0].get_ylabel() == "k3 (N s/m)"


def test_rootlocus_plots_the_upright_eigenvalues_and_shades_the_admissible_interval():
    values = np.linspace(10, 300, 60)
    fig = rootlocus_figure("k2", values, params=Params())
    points = fig.axes[0].collections[0].get_offsets()
    gains = np.tile(Unified().vector(), (60, 1))
    gains[:, 1] = values
    expected = pendulum.eigenvalues("up", params=Params(), gains=gains)
    np.testing.assert_allclose(np.sort(points[:, 0]), np.sort(expected.real.ravel()), rtol=1e-12)
    (abscissa,) = [ax for ax in fig.axes if ax.get_ylabel() == "max Re s (1/s)"]
    x_left = abscissa.patches[0].get_bbox().x0  # the shaded admissible interval starts at the Delta3 bound
    ((lo, _),) = pendulum.admissible_intervals("k2")
    assert x_left == pytest.approx(lo)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: region_figure(x="k2", y="k2"), "different gains"),
        (lambda: region_figure(x="c"), "gain must be one of"),
        (lambda: region_figure(x_range=(5, 1)), "finite low < high"),
        (lambda: region_figure(resolution=2), "resolution"),
        (lambda: rootlocus_figure(values=[1.0, np.nan]), "finite numbers"),
    ],
)
def test_bad_figure_arguments_raise_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_drawn_conditions_are_the_emitted_symbolic_conditions(rng):
    import sympy

    from pendulum.generated.conditions import CONDITIONS, SYMBOLS
    from pendulum.stability._regions import _conditions

    syms = {name: sympy.Symbol(name) for name in SYMBOLS["unified"]}
    params = Params(M=0.8, m=0.3, l=0.5, beta=0.2, J=0.02)
    gains = np.column_stack([rng.uniform(-5, 20, (200, 4)) * [1, 15, 1, 8], np.zeros((200, 2))])
    drawn = _conditions("unified", gains, params.vector())
    numbers = dict(zip(("M", "m", "l", "g", "beta", "J"), params.vector(), strict=True))
    for name, text in CONDITIONS["unified"]["general"]["up"]["hurwitz"].items():
        expr = sympy.sympify(text, locals=syms).subs({syms[k]: v for k, v in numbers.items()})
        f = sympy.lambdify([syms[k] for k in ("k1", "k2", "k3", "k4")], expr, "numpy")
        expected = np.broadcast_to(f(*gains[:, :4].T), 200)
        np.testing.assert_allclose(drawn[name], expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
