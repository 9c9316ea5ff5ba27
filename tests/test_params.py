"""Validation of the plant parameters and gains where they enter."""

import math

import numpy as np
import pytest

import pendulum


def test_defaults_are_the_papers_plant():
    p = pendulum.Params()
    assert (p.M, p.m, p.l, p.g, p.beta) == (1.0, 1.0, 0.3, 9.81, 1e-4)
    assert p.J == pytest.approx(1.0 * 0.3**2 / 3, rel=1e-15)


def test_unspecified_J_is_a_uniform_rod_of_the_given_mass_and_length():
    assert pendulum.Params(m=2.0, l=0.5).J == pytest.approx(2.0 * 0.25 / 3)


def test_vector_follows_the_generated_argument_order():
    p = pendulum.Params(M=2.0, m=0.5, l=0.4, g=9.8, beta=0.1, J=0.01)
    np.testing.assert_array_equal(p.vector(), [2.0, 0.5, 0.4, 9.8, 0.1, 0.01])
    assert pendulum.PARAM_NAMES == ("M", "m", "l", "g", "beta", "J")


@pytest.mark.parametrize("field", ["M", "m", "l", "g"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_masses_length_or_gravity_are_rejected_by_name(field, value):
    with pytest.raises(ValueError, match=rf"Params\.{field} must be positive"):
        pendulum.Params(**{field: value})


@pytest.mark.parametrize("field", ["beta", "J"])
def test_negative_friction_or_inertia_is_rejected_by_name(field):
    with pytest.raises(ValueError, match=rf"Params\.{field} must be non-negative"):
        pendulum.Params(**{field: -0.1})


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("field", ["M", "m", "l", "g", "beta", "J"])
def test_non_finite_values_are_rejected_by_name(field, value):
    with pytest.raises(ValueError, match=rf"Params\.{field} must be finite"):
        pendulum.Params(**{field: value})


@pytest.mark.parametrize("value", ["1.0", None, True, 1 + 2j])
def test_non_numbers_are_rejected(value):
    with pytest.raises(ValueError, match=r"Params\.M must be a real number"):
        pendulum.Params(M=value)


def test_zero_friction_and_point_mass_are_allowed():
    p = pendulum.Params(beta=0.0, J=0.0)
    assert (p.beta, p.J) == (0.0, 0.0)


def test_params_are_frozen():
    with pytest.raises(AttributeError):
        pendulum.Params().M = 2.0  # type: ignore[misc]


def test_default_gains_are_the_papers():
    assert pendulum.Unified().vector().tolist() == [2.0, 140.0, 6.0, 60.0, 3.0, 0.0]


@pytest.mark.parametrize("field", ["k1", "k2", "k3", "k4", "c", "x_ref"])
def test_non_finite_gains_are_rejected_by_name(field):
    with pytest.raises(ValueError, match=rf"Unified\.{field} must be finite"):
        pendulum.Unified(**{field: math.nan})


def test_wrappers_reject_bad_state_shapes_and_nan():
    with pytest.raises(ValueError, match=r"state must have shape \(4,\) or \(B, 4\)"):
        pendulum.dynamics([0.0, 0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="state contains NaN"):
        pendulum.dynamics([0.0, math.nan, 0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="u contains NaN"):
        pendulum.dynamics([0.0, 0.0, 0.0, 0.0], math.nan)
    with pytest.raises(ValueError, match=r"u must be a scalar or have shape \(2,\)"):
        pendulum.dynamics(np.zeros((2, 4)), [1.0, 2.0, 3.0])
