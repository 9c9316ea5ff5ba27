"""Params reject values float64 cannot carry through the model; EnergyLQR reports an unsolvable Riccati equation."""

import sys

import numpy as np
import pytest

import pendulum
from pendulum.errors import InputError
from pendulum.model import plant_rows


@pytest.mark.parametrize("field", ["M", "m", "l", "g", "beta", "J"])
def test_a_subnormal_value_is_rejected_naming_the_field_and_the_range(field):
    with pytest.raises(ValueError, match=rf"Params\.{field} = 1e-320 is subnormal: .* at least 2\.225e-308"):
        pendulum.Params(**{field: 1e-320})


def test_the_smallest_normal_float_is_the_limit():
    assert sys.float_info.min == 2.0**-1022  # IEEE 754 binary64: the smallest normal number
    pendulum.Params(beta=sys.float_info.min)  # normal: accepted


@pytest.mark.parametrize(
    ("fields", "quantity"),
    [
        (dict(M=1e-300, m=1e-300), r"\(M \+ m\)\(J \+ m l\^2\)"),
        (dict(m=1e-200, l=1e-60, J=0.0), r"J \+ m l\^2"),
        (dict(M=1e-160, m=1e-160, J=0.0), r"\(M \+ m\)\(J \+ m l\^2\)"),
    ],
)
def test_a_plant_whose_model_quantities_underflow_is_rejected_naming_them(fields, quantity):
    with pytest.raises(ValueError, match=rf"Params: {quantity} underflows \(below 2\.225e-308"):
        pendulum.Params(**fields)


@pytest.mark.parametrize("mass", [1e-6, 1e15, 1e-150, 1e150])
def test_plants_across_the_documented_range_are_accepted(mass):
    p = pendulum.Params(M=mass, m=mass)
    assert p.J == pytest.approx(mass * 0.3**2 / 3, rel=1e-15)


def test_the_rows_of_a_batch_of_plants_follow_the_same_limits():
    with pytest.raises(ValueError, match=r"plants\[1\] M = 1e-320 is subnormal"):
        plant_rows([[1, 1, 0.3, 9.81, 0, 0.03], [1e-320, 1, 0.3, 9.81, 0, 0.03]])
    with pytest.raises(ValueError, match=r"underflows .* for the smallest values given"):
        plant_rows([[1, 1, 0.3, 9.81, 0, 0.03], [1e-300, 1e-300, 0.3, 9.81, 0, 0.0]])


@pytest.mark.parametrize(("Q", "R"), [(np.diag([1e300, 1, 1, 1]), 1e-300), (None, 1e-300)])
def test_extreme_lqr_weights_raise_one_value_error_naming_them(Q, R):
    with pytest.raises(ValueError, match=r"^EnergyLQR: the Riccati equation .* R = 1e-300 .*use weights") as info:
        pendulum.EnergyLQR(Q=Q, R=R)
    assert "\n" not in str(info.value)
    assert type(info.value) is InputError  # not SciPy's LinAlgError
