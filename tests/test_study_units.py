"""Every coordinate and per-run variable of a study carries CF-style ``units`` and ``long_name``, saved and loaded."""

import pytest

from pendulum import studies

SHORT = studies.RunSettings(t_final=1.0)


@pytest.mark.parametrize(
    "make",
    [
        lambda: studies.basin((3, 3), settings=SHORT, progress=False),
        lambda: studies.robustness((2, 2, 2), settings=SHORT, progress=False),
        lambda: studies.limits(
            u_max=[20.0], x_max=[1.0], shape=(2, 2), optimal_horizon=None, settings=SHORT, progress=False
        ),
    ],
    ids=["basin", "robustness", "limits"],
)
def test_every_swept_coordinate_and_run_variable_has_units_and_a_long_name(make, tmp_path):
    dataset = make()
    named = list(dataset.variables)  # every coordinate and variable, the study-specific ones too
    for name in named:
        attrs = dataset[name].attrs
        assert "long_name" in attrs, name
        unitless = name.endswith(("status", "success", "admissible"))  # strings and booleans have no unit
        assert "units" in attrs or unitless, name
    loaded = studies.load(studies.save(dataset, tmp_path / "study.nc"))
    for name in named:
        assert loaded[name].attrs == dataset[name].attrs, name
