"""Smooth closed-chain trajectories for checks and benchmarks.

A minimum-jerk blend of the object's planar pose from a scenario's start
towards its goal plus a small random sinusoidal wobble, with both arms' joints
from closure. Not a planner: a known-good input for tests and benchmarks.
"""
from __future__ import annotations

import math

import numpy as np

from .closure import endpoint_pose, scenario_branches, solve_ik
from .kinematics import joint_rates

def pose_coords(X):
    return np.array([X[0, 3], X[1, 3], math.atan2(X[1, 0], X[0, 0])])


def planar_poses(c):
    """(N, 4, 4) object poses from (N, 3) planar coordinates x, y, yaw."""
    N = len(c)
    X = np.tile(np.eye(4), (N, 1, 1))
    X[:, 0, 0] = X[:, 1, 1] = np.cos(c[:, 2])
    X[:, 1, 0] = np.sin(c[:, 2])
    X[:, 0, 1] = -X[:, 1, 0]
    X[:, 0, 3], X[:, 1, 3] = c[:, 0], c[:, 1]
    return X


def smooth_trajectory(chain, scenario, T=1.5, N=1001, wobble=0.02, seed=0, reach=None):
    """A smooth closed-chain trajectory from the scenario's start towards its
    goal (minimum-jerk blend plus a random sinusoidal wobble), t in [0, T].
    Returns t, object coords (N,3) and their first two time derivatives, and
    both arms' Q, Qd, Qdd from closure. ``reach``: the fraction of the way
    to the goal (the straight line of some presets leaves the workspace)."""
    reach = 1.0 if reach is None else reach
    rng = np.random.default_rng(seed)
    c0 = pose_coords(endpoint_pose(chain, scenario.start))
    c1 = pose_coords(endpoint_pose(chain, scenario.goal))
    if not chain.system.object_rotates:
        c0[2] = c1[2] = 0.0
    t = np.linspace(0.0, T, N)
    s = t / T
    b = 10 * s**3 - 15 * s**4 + 6 * s**5
    bd = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    bdd = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    amp = wobble * rng.uniform(-1, 1, 3)
    if not chain.system.object_rotates:
        amp[2] = 0.0
    w = 2 * math.pi / T
    c1 = c0 + reach * (c1 - c0)
    c = c0 + np.outer(b, c1 - c0) + np.outer(np.sin(w * t) ** 2, amp)
    cd = np.outer(bd, c1 - c0) + np.outer(w * np.sin(2 * w * t), amp)
    cdd = np.outer(bdd, c1 - c0) + np.outer(2 * w * w * np.cos(2 * w * t), amp)
    X = planar_poses(c)
    V = np.zeros((N, 6))
    A = np.zeros((N, 6))
    V[:, :2], V[:, 5] = cd[:, :2], cd[:, 2]
    A[:, :2], A[:, 5] = cdd[:, :2], cdd[:, 2]
    Qs = solve_ik(chain, X, scenario_branches(chain, scenario))
    Qd, Qdd, _ = joint_rates(chain, Qs, X, V, A)
    return t, X, V, A, Qs, Qd, Qdd
