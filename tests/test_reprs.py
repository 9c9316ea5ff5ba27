"""Results print as one short line (the run, its span and status), not as their arrays."""

import numpy as np

import pendulum


def test_a_trajectory_prints_its_method_span_size_and_status_in_one_line():
    text = repr(pendulum.simulate([0.01, np.pi, 0.0, 0.0], 20.0, u_max=50.0))
    assert "\n" not in text and len(text) < 200, text
    for part in ("t=[0, 20] s", "n_points=2001", "status='ok'", "u_max=50"):
        assert part in text, text


def test_a_batch_prints_its_size_and_status_counts_in_one_line():
    x0 = np.zeros((1000, 4))
    x0[:, 1] = np.linspace(-0.1, 0.1, 1000)
    text = repr(pendulum.simulate_batch(x0, 2.0, n_points=201))
    assert "\n" not in text and len(text) < 200, text
    assert "runs=1000" in text and "n_points=201" in text and "status={" in text, text
