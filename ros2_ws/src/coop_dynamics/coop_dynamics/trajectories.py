"""Smooth closed-chain trajectories for checks and benchmarks.

A minimum-jerk blend of the object's coordinates (``coordinates``: planar
pose, or position and rotation vector) from a scenario's start towards its
goal plus a small random sinusoidal wobble, with both arms' joints from
closure. Not a planner: a known-good input for tests and benchmarks.
"""
from __future__ import annotations

import math

import numpy as np

from .closure import endpoint_pose, scenario_branches, solve_ik
from .coordinates import Coordinates
from .kinematics import joint_rates


def smooth_trajectory(chain, scenario, T=1.5, N=1001, wobble=0.02, seed=0, reach=None):
    """A smooth closed-chain trajectory from the scenario's start towards its
    goal (minimum-jerk blend plus a random sinusoidal wobble), t in [0, T].
    Returns t, the object's poses X (N, 4, 4), twists V and accelerations A
    (N, 6, world frame), and both arms' Q, Qd, Qdd from closure. ``reach``: the fraction of the way
    to the goal (the straight line of some presets leaves the workspace)."""
    reach = 1.0 if reach is None else reach
    rng = np.random.default_rng(seed)
    system = chain.system
    X0, X1 = endpoint_pose(chain, scenario.start), endpoint_pose(chain, scenario.goal)
    co = Coordinates(system.planar, system.object_rotates, X0[:3, :3])
    c0, c1 = co.of(X0), co.of(X1)
    t = np.linspace(0.0, T, N)
    s = t / T
    b = 10 * s**3 - 15 * s**4 + 6 * s**5
    bd = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    bdd = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    amp = wobble * rng.uniform(-1, 1, co.dim)
    w = 2 * math.pi / T
    c1 = c0 + reach * (c1 - c0)
    c = c0 + np.outer(b, c1 - c0) + np.outer(np.sin(w * t) ** 2, amp)
    cd = np.outer(bd, c1 - c0) + np.outer(w * np.sin(2 * w * t), amp)
    cdd = np.outer(bdd, c1 - c0) + np.outer(2 * w * w * np.cos(2 * w * t), amp)
    X, V, A = co.motion(c, cd, cdd)
    Qs = solve_ik(chain, X, scenario_branches(chain, scenario))
    Qd, Qdd, _ = joint_rates(chain, Qs, X, V, A)
    return t, X, V, A, Qs, Qd, Qdd
