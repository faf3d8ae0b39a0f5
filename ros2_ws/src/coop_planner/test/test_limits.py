"""The limits: bounds on T of one shape against a dense scan of T, each
limit's rows against its ratios, the list a search uses."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from coop_planner import limits
from coop_planner.limits import acceleration_bound, torque_interval, velocity_bound


def feasible(H, G, T):
    return np.all(np.abs(H / T**2 + G) <= 1.0 + 1e-12)


@pytest.mark.parametrize("seed", range(8))
def test_torque_interval_matches_a_scan(seed):
    rng = np.random.default_rng(seed)
    N, n = 60, 3
    H = rng.normal(0, 0.5, (N, n))
    G = rng.normal(0, 0.5 if seed % 2 else 0.3, (N, n))
    if seed % 3 == 0:
        G[7, 1] = 1.2 * np.sign(G[7, 1] or 1)        # gravity alone over the limit: needs help from inertia
        H[7, 1] = -np.sign(G[7, 1]) * 2.0
    iv = torque_interval(H, G)
    Ts = np.geomspace(0.05, 50, 40001)
    ok = np.array([feasible(H, G, T) for T in Ts])
    if not ok.any():
        assert not iv.feasible and iv.reason
        return
    assert iv.feasible
    lo, hi = Ts[ok].min(), Ts[ok].max()
    assert iv.lower.value == pytest.approx(lo, rel=5e-4)
    if math.isinf(iv.upper.value):
        assert hi == Ts[-1]
    else:
        assert iv.upper.value == pytest.approx(hi, rel=5e-4)
    # the interval is exactly the feasible set (it is convex in u = 1/T^2)
    inside = (Ts >= iv.lower.value * (1 + 1e-9)) & (Ts <= iv.upper.value * (1 - 1e-9))
    assert np.array_equal(ok[inside], np.ones(inside.sum(), bool))


def test_gravity_beyond_the_limit_everywhere_is_infeasible():
    H = np.zeros((5, 2))
    G = np.full((5, 2), 0.5)
    G[3, 1] = 1.5
    iv = torque_interval(H, G)
    assert not iv.feasible and "joint column 1 at grid sample 3: gravity alone needs 1.500" in iv.reason


def test_velocity_and_acceleration_bounds():
    Qp = np.array([[0.0, 1.0], [3.0, -4.0], [1.0, 0.0]])
    b = velocity_bound(Qp, np.array([2.0, 1.0]))
    assert (b.value, b.joint, b.sample) == (4.0, 1, 1)
    a = acceleration_bound(Qp, np.array([1.0, math.inf]))
    assert a.value == pytest.approx(math.sqrt(3.0)) and a.joint == 0


def _samples(seed: int, N: int = 40, n: int = 4):
    """A stand-in for problem.JointSamples: what the limits read."""
    rng = np.random.default_rng(seed)
    return SimpleNamespace(Qp=rng.normal(size=(N, n)), Qpp=rng.normal(size=(N, n)), H=rng.normal(0, 0.3, (N, n)),
                           G=rng.normal(0, 0.3, (N, n)), elbow=rng.uniform(-1, 1, (N, 2)),
                           clearance=rng.uniform(0.0, 0.2, N))


@pytest.mark.parametrize("seed", range(4))
def test_each_limits_rows_are_its_ratios_and_its_bound_makes_them_bind(seed):
    """Per sample and joint, the largest of a limit's rows A / T^2 + B is its
    ratio (squared for the velocity) at any T; at the closed-form bound the
    largest ratio is exactly 1."""
    s = _samples(seed)
    qd_max, qdd_max = np.array([1.0, 2.0, 0.5, 3.0]), np.array([4.0, math.inf, 2.0, 8.0])
    vel, acc, tor = limits.Velocity(qd_max), limits.Acceleration(qdd_max), limits.Torque()
    for T in (0.3, 1.0, 2.7):
        A, B = vel.rows(s)
        assert np.allclose(A / T**2 + B, vel.ratios(s, T) ** 2, rtol=1e-14)
        A, B = acc.rows(s)
        k = len(acc.cols)
        assert np.allclose(np.maximum(*np.split(A / T**2 + B, 2, axis=1)), acc.ratios(s, T)[:, acc.cols], rtol=1e-14)
        assert k == 3 and np.all(acc.ratios(s, T)[:, 1] == 0.0)
        A, B = tor.rows(s)
        assert np.allclose(np.maximum(*np.split(A / T**2 + B, 2, axis=1)), tor.ratios(s, T), rtol=1e-14)
    assert vel.ratios(s, vel.bound(s).value).max() == pytest.approx(1.0, rel=1e-14)
    assert acc.ratios(s, acc.bound(s).value).max() == pytest.approx(1.0, rel=1e-14)
    iv = tor.interval(s)
    if iv.feasible and iv.lower.value > 0.0:
        assert tor.ratios(s, iv.lower.value).max() == pytest.approx(1.0, rel=1e-12)


def test_the_limits_of_a_search_and_the_rows_that_do_not_scale_with_T():
    """``of`` lists velocity, acceleration, (torque), elbow, clearance; the
    elbow's and the clearance's rows have A = 0 and hold exactly where the
    elbow keeps its margin and the pair its target."""
    problem = SimpleNamespace(qd_max=np.ones(4), qdd_max=np.ones(4), target=0.05, margin=0.05)
    assert [lim.name for lim in limits.of(problem, True, 0.1)] == \
        ["velocity", "acceleration", "torque", "elbow", "clearance"]
    assert [lim.name for lim in limits.of(problem, False, 0.1)] == ["velocity", "acceleration", "elbow", "clearance"]
    s = _samples(9)
    elbow, clear = limits.Elbow(0.1), limits.Clearance(problem)
    for lim, holds in ((elbow, np.abs(s.elbow) <= math.cos(0.1)), (clear, (s.clearance >= 0.05)[:, None])):
        A, B = lim.rows(s)
        assert np.all(A == 0.0) and lim.ratios(s, 1.0) is None
        assert np.array_equal(B <= 1.0 + 1e-15, holds)
    assert elbow.holds(s) == bool(np.all(np.abs(s.elbow) <= math.cos(0.1)))
    s.elbow = s.clearance = None
    assert elbow.rows(s) is None and clear.rows(s) is None and elbow.holds(s)


def test_time_scale_takes_its_bounds_from_the_limit_list():
    """Without a torque limit in the list (kinematic mode) T is the larger of
    the velocity and acceleration bounds whatever the torques; with one, the
    torques bound it too."""
    from coop_planner.criteria import of as criterion
    from coop_planner.timescale import time_scale
    s = _samples(3)
    s.lam = np.linspace(0.0, 1.0, len(s.Qp))
    problem = SimpleNamespace(qd_max=np.full(4, 2.0), qdd_max=np.full(4, 3.0), target=0.05, margin=0.05)
    s.G *= 0.1                                        # gravity well within the limits
    kinematic = time_scale(s, limits.of(problem, False, 0.1), criterion("min_time"))
    assert kinematic.T == max(velocity_bound(s.Qp, problem.qd_max).value,
                              acceleration_bound(s.Qpp, problem.qdd_max).value)
    assert kinematic.t_l.value == 0.0
    s.H *= 100.0                                      # torques far beyond the limits at that T
    assert time_scale(s, limits.of(problem, False, 0.1), criterion("min_time")).T == kinematic.T
    dynamic = time_scale(s, limits.of(problem, True, 0.1), criterion("min_time"))
    assert dynamic.feasible and dynamic.T == dynamic.t_l.value > kinematic.T
