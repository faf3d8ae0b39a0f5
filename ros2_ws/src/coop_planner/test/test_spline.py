"""Moving-knot clamped cubic splines in normalised time."""
import numpy as np
import pytest

from coop_planner.spline import dense_grid, evaluate, knot_lambdas, moving_knot_spline


@pytest.mark.parametrize("zero_acc", [False, True])
def test_spline_meets_start_goal_knots_and_end_conditions(zero_acc):
    rng = np.random.default_rng(0)
    start, goal = np.array([0.0, 1.0, -0.5]), np.array([0.4, 0.2, 0.9])
    knots = rng.normal(0, 0.3, (4, 3))
    s = moving_knot_spline(start, goal, knots, zero_end_acceleration=zero_acc)
    lam = knot_lambdas(4)
    np.testing.assert_allclose(s(lam), np.vstack([start, knots, goal]), atol=1e-14)
    for end in (0.0, 1.0):
        np.testing.assert_allclose(s(end, 1), 0.0, atol=1e-12)
        if zero_acc:
            np.testing.assert_allclose(s(end, 2), 0.0, atol=1e-10)
    if not zero_acc:
        assert np.abs(s(0.0, 2)).max() > 1e-3          # the plain clamped spline does not have it
    # derivatives agree with finite differences
    g = np.linspace(0, 1, 20001)
    p, dp, ddp = evaluate(s, g)
    np.testing.assert_allclose(np.gradient(p, g, axis=0)[5:-5], dp[5:-5], atol=1e-6)


def test_dense_grid_contains_every_knot():
    g = dense_grid(3, 10)
    assert len(g) == 41 and np.all(np.diff(g) > 0)
    for k in knot_lambdas(3):
        assert np.min(np.abs(g - k)) < 1e-15
