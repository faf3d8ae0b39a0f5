"""Following a JointTrajectory the way ros2_control's joint_trajectory_controller does.

The reference at time t (s, simulated) of one arm's trajectory that starts at
``start`` (the message's ``header.stamp``; zero = when it arrived):

- before the start: the state the controller held when the trajectory came
  (the previous trajectory's reference, or the hold posture);
- if the first point is later than the start: from the held state to the
  first point (the controller interpolates from its current state);
- between points: a quintic through positions, velocities and accelerations
  when the points have all three (``coop_planner.points.quintic_coefficients``,
  once per segment: the polynomial the planner checks its points with), a
  cubic Hermite through positions and velocities, linear through positions
  alone; feed-forward effort linearly between the points' efforts;
- after the last point: its position held, at rest, with its effort.

Pure numpy, one arm per ``Trajectory``; times in s, joints rad, efforts N.m.
"""
from __future__ import annotations

import dataclasses
import functools

import numpy as np

from coop_planner.points import quintic_coefficients


@dataclasses.dataclass
class Trajectory:
    """One arm's trajectory in the arm's joint order: point times ``t`` (K,)
    from its start, positions P (K, n), velocities V and accelerations A
    (K, n) or None, efforts E (K, n) or None; ``start``: s, simulated time."""
    t: np.ndarray
    P: np.ndarray
    V: np.ndarray | None
    A: np.ndarray | None
    E: np.ndarray | None
    start: float

    @functools.cached_property
    def quintics(self) -> np.ndarray:
        """(K - 1, 6, n): each segment's quintic coefficients in the time
        from its first point (``quintic_coefficients``), computed once."""
        return quintic_coefficients(self.t[:-1], self.t[1:], self.P[:-1], self.V[:-1], self.A[:-1],
                                    self.P[1:], self.V[1:], self.A[1:])

    @property
    def end(self) -> float:
        """s, simulated time of the last point."""
        return self.start + float(self.t[-1])

    def from_state(self, q: np.ndarray, qd: np.ndarray, effort: np.ndarray) -> "Trajectory":
        """This trajectory with the held state (q, qd, effort) as a point at
        its start when its first point comes later (the controller's rule)."""
        if self.t[0] <= 0.0:
            return self
        n = self.P.shape[1]
        pre = lambda X, x: None if X is None else np.vstack([x, X])
        return Trajectory(np.concatenate([[0.0], self.t]), pre(self.P, q),
                          pre(self.V, qd), pre(self.A, np.zeros(n)), pre(self.E, effort), self.start)


def sample(tr: Trajectory, time: float):
    """Reference (position, velocity, acceleration, effort or None) of one
    trajectory at simulated ``time`` (s); callers handle time < start."""
    tau = min(max(time - tr.start, float(tr.t[0])), float(tr.t[-1]))
    k = min(max(int(tr.t.searchsorted(tau, side="right")) - 1, 0), len(tr.t) - 2)
    t0, t1 = tr.t[k], tr.t[k + 1]
    h = t1 - t0
    effort = None
    if tr.E is not None:
        w = (tau - t0) / h
        effort = (1 - w) * tr.E[k] + w * tr.E[k + 1]
    if tau >= tr.t[-1]:
        n = tr.P.shape[1]
        return tr.P[-1].copy(), np.zeros(n), np.zeros(n), effort
    if tr.V is not None and tr.A is not None:
        p, v, a = _powers(tau - t0) @ tr.quintics[k]
        return p, v, a, effort
    if tr.V is not None:
        return (*_cubic(h, tau - t0, tr.P[k], tr.V[k], tr.P[k + 1], tr.V[k + 1]), effort)
    w = (tau - t0) / h
    n = tr.P.shape[1]
    return (1 - w) * tr.P[k] + w * tr.P[k + 1], (tr.P[k + 1] - tr.P[k]) / h, np.zeros(n), effort


def _powers(s: float) -> np.ndarray:
    """(3, 6): the rows that take a quintic's coefficients c0..c5 to its
    position, velocity and acceleration at s."""
    s2, s3 = s * s, s * s * s
    return np.array([[1.0, s, s2, s3, s2 * s2, s3 * s2],
                     [0.0, 1.0, 2 * s, 3 * s2, 4 * s3, 5 * s2 * s2],
                     [0.0, 0.0, 2.0, 6 * s, 12 * s2, 20 * s3]])


def _cubic(h, s, p0, v0, p1, v1):
    """Hermite cubic through (p0, v0) at 0 and (p1, v1) at h, at s."""
    d = p1 - p0
    c2 = (3 * d - (2 * v0 + v1) * h) / h ** 2
    c3 = (-2 * d + (v0 + v1) * h) / h ** 3
    return (p0 + s * (v0 + s * (c2 + s * c3)), v0 + s * (2 * c2 + 3 * s * c3), 2 * c2 + 6 * s * c3)
