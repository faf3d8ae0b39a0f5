"""Moving-knot clamped cubic splines in normalised time."""
import numpy as np
import pytest

from coop_planner.spline import dense_grid, evaluate, knot_lambdas, moving_knot_spline


@pytest.mark.parametrize("spacing", ["uniform", "cosine"])
@pytest.mark.parametrize("zero_acc", [False, True])
def test_spline_meets_start_goal_knots_and_end_conditions(zero_acc, spacing):
    rng = np.random.default_rng(0)
    start, goal = np.array([0.0, 1.0, -0.5]), np.array([0.4, 0.2, 0.9])
    knots = rng.normal(0, 0.3, (4, 3))
    s = moving_knot_spline(start, goal, knots, zero_end_acceleration=zero_acc, spacing=spacing)
    lam = knot_lambdas(4, spacing)
    np.testing.assert_allclose(s(lam), np.vstack([start, knots, goal]), atol=1e-14)
    for end in (0.0, 1.0):
        np.testing.assert_allclose(s(end, 1), 0.0, atol=1e-12)
        if zero_acc:
            np.testing.assert_allclose(s(end, 2), 0.0, atol=1e-10)
    if not zero_acc:
        assert np.abs(s(0.0, 2)).max() > 1e-3          # the plain clamped spline does not have it
    # derivatives agree with central differences (step 1e-6: truncation error ~1e-12 x third derivative)
    g = np.linspace(0.001, 0.999, 2001)
    p, dp, ddp = evaluate(s, g)
    h = 1e-6
    np.testing.assert_allclose((s(g + h) - s(g - h)) / (2 * h), dp, atol=1e-7)
    np.testing.assert_allclose((s(g + h, 1) - s(g - h, 1)) / (2 * h), ddp, atol=1e-5)


@pytest.mark.parametrize("spacing", ["uniform", "cosine"])
def test_dense_grid_contains_every_knot(spacing):
    g = dense_grid(3, 10, spacing)
    assert len(g) == 41 and np.all(np.diff(g) > 0)
    for k in knot_lambdas(3, spacing):
        assert np.min(np.abs(g - k)) < 1e-15


def test_cosine_knots_cluster_at_the_ends_symmetrically():
    lam = knot_lambdas(8, "cosine")
    assert lam[0] == 0.0 and lam[-1] == 1.0 and np.all(np.diff(lam) > 0)
    np.testing.assert_allclose(lam + lam[::-1], 1.0, atol=1e-15)
    gaps = np.diff(lam)
    assert gaps[0] < 0.25 * gaps[len(gaps) // 2]          # end segments much shorter than the middle
    with pytest.raises(ValueError, match="unknown knot spacing 'chebyshev'"):
        knot_lambdas(4, "chebyshev")
