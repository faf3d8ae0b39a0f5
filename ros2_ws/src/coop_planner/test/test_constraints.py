"""Bounds on T of one shape against a dense scan of T."""
import math

import numpy as np
import pytest

from coop_planner.constraints import acceleration_bound, torque_interval, velocity_bound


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
