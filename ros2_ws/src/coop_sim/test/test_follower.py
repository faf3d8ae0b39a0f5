"""The trajectory follower against joint_trajectory_controller's rules."""
import numpy as np
import pytest

from coop_sim.follower import Trajectory, sample


def _poly(t):
    return np.stack([np.sin(t), t ** 3 - t], axis=1), np.stack([np.cos(t), 3 * t ** 2 - 1], axis=1), \
        np.stack([-np.sin(t), 6 * t], axis=1)


def test_points_are_passed_exactly_and_quintic_between():
    t = np.linspace(0.0, 1.0, 11)
    P, V, A = _poly(t)
    tr = Trajectory(t, P, V, A, None, start=2.0)
    for k, tk in enumerate(t[:-1]):          # (after the last point its position is held at rest)
        p, v, a, e = sample(tr, 2.0 + tk)
        assert np.allclose(p, P[k], atol=1e-12) and np.allclose(v, V[k], atol=1e-9)
        assert e is None
    # between the points: a quintic through (p, v, a) of a smooth motion is within h^6 of it
    tm = 0.55
    p, v, a, _ = sample(tr, 2.0 + tm)
    Pm, Vm, Am = _poly(np.array([tm]))
    assert np.allclose(p, Pm[0], atol=1e-7) and np.allclose(v, Vm[0], atol=1e-5)


def test_cubic_without_accelerations_and_linear_with_positions_only():
    t = np.array([0.0, 1.0])
    P = np.array([[0.0], [1.0]])
    V = np.array([[0.0], [0.0]])
    p, v, a, _ = sample(Trajectory(t, P, V, None, None, 0.0), 0.5)
    assert p[0] == pytest.approx(0.5) and v[0] == pytest.approx(1.5) and a[0] == pytest.approx(0.0)
    p, v, _, _ = sample(Trajectory(t, P, None, None, None, 0.0), 0.25)
    assert p[0] == pytest.approx(0.25) and v[0] == pytest.approx(1.0)


def test_efforts_are_interpolated_linearly_and_the_end_is_held():
    t = np.array([0.0, 1.0])
    P = np.array([[0.0], [1.0]])
    tr = Trajectory(t, P, np.zeros((2, 1)), np.zeros((2, 1)), np.array([[2.0], [4.0]]), 0.0)
    assert sample(tr, 0.25)[3][0] == pytest.approx(2.5)
    p, v, a, e = sample(tr, 5.0)
    assert p[0] == 1.0 and v[0] == 0.0 and e[0] == 4.0


def test_a_later_first_point_is_reached_from_the_held_state():
    tr = Trajectory(np.array([0.5, 1.0]), np.array([[1.0], [2.0]]), np.zeros((2, 1)), np.zeros((2, 1)), None, 0.0)
    tr = tr.from_state(np.array([0.0]), np.array([0.0]), np.array([0.0]))
    assert sample(tr, 0.0)[0][0] == pytest.approx(0.0)
    assert sample(tr, 0.5)[0][0] == pytest.approx(1.0)
    assert 0.0 < sample(tr, 0.25)[0][0] < 1.0


def test_the_follower_samples_the_quintic_the_planner_checks_its_points_with():
    """Per-segment coefficients computed once, evaluated at one instant: the
    values of coop_planner.points.quintic to rounding."""
    from coop_planner.points import quintic
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.005, 0.02, 40))
    P, V, A = (rng.normal(size=(40, 6)) * s for s in (1.0, 5.0, 50.0))
    tr = Trajectory(t - t[0], P, V, A, None, start=1.0)
    for tau in rng.uniform(0.0, tr.t[-1], 50):
        k = int(np.searchsorted(tr.t, tau, side="right")) - 1
        ref = quintic(tr.t[k:k + 1], tr.t[k + 1:k + 2], P[k:k + 1], V[k:k + 1], A[k:k + 1],
                      P[k + 1:k + 2], V[k + 1:k + 2], A[k + 1:k + 2], np.array([tau]))
        for ours, theirs in zip(sample(tr, 1.0 + tau)[:3], ref):
            np.testing.assert_allclose(ours, theirs[0], rtol=1e-12, atol=1e-9)
