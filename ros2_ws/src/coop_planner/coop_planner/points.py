"""Trajectory points that a trajectory controller follows as planned.

ros2_control's joint_trajectory_controller interpolates between the points
of a JointTrajectory with a quintic polynomial per joint and segment through
the points' positions, velocities and accelerations (cubic where only
positions and velocities are given), and linearly between the points'
efforts (feed-forward). Points at a fixed period let that interpolation leave
the planned motion where it changes fast: it exceeded the velocity limit by
3 % on seed example 2 at 10 ms. ``controller_times`` chooses the point times
instead: the fixed-period grid (the period stays the upper bound on the
spacing) plus the spline's knots, then every segment whose interpolation
strays from the plan at its check instants is split in two, until every
joint's interpolated position is within ``position_tol`` (rad) of the plan
and its velocity, acceleration and (with efforts) linearly interpolated
torque within ``rate_tol`` of that joint's limit (of its planned peak where it
has no limit). Pure functions of arrays (no rclpy).
"""
from __future__ import annotations

import numpy as np

CHECKS = (0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875)   # where a segment's motion is checked (fractions)
EFFORT_CHECKS = (0.25, 0.5, 0.75)                          # and its efforts (each a load distribution)
MAX_ROUNDS = 12


def quintic_coefficients(t0, t1, p0, v0, a0, p1, v1, a1) -> np.ndarray:
    """(K, 6, n): per segment the coefficients c0..c5 of the quintic in
    tau = t - t0 (s) through (p, v, a) at t0 and at t1: t0, t1 (K,), the rest
    (K, n). The polynomial joint_trajectory_controller uses."""
    h = (t1 - t0)[:, None]
    d = p1 - p0
    c3 = (20 * d - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h ** 2) / (2 * h ** 3)
    c4 = (-30 * d + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h ** 2) / (2 * h ** 4)
    c5 = (12 * d - 6 * (v1 + v0) * h - (a0 - a1) * h ** 2) / (2 * h ** 5)
    return np.stack([p0, v0, a0 / 2, c3, c4, c5], axis=1)


def quintic(t0, t1, p0, v0, a0, p1, v1, a1, t):
    """Position, velocity, acceleration at times ``t`` (K,) of the quintic
    through (p, v, a) at t0 and at t1, per segment: t0, t1 (K,), the rest
    (K, n) (``quintic_coefficients``)."""
    c0, c1, c2, c3, c4, c5 = np.moveaxis(quintic_coefficients(t0, t1, p0, v0, a0, p1, v1, a1), 1, 0)
    tau = (t - t0)[:, None]
    p = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))))
    v = c1 + tau * (2 * c2 + tau * (3 * c3 + tau * (4 * c4 + tau * 5 * c5)))
    a = 2 * c2 + tau * (6 * c3 + tau * (12 * c4 + tau * 20 * c5))
    return p, v, a


def _scales(limit: np.ndarray, planned: np.ndarray) -> np.ndarray:
    """Per joint: the limit, or the planned peak where the joint has none."""
    peak = np.abs(planned).max(axis=0)
    return np.where(np.isfinite(limit), limit, np.maximum(peak, 1e-9))


def controller_times(motion, t: np.ndarray, qd_max: np.ndarray, qdd_max: np.ndarray,
                     effort=None, effort_max: np.ndarray | None = None,
                     position_tol: float = 5e-5, rate_tol: float = 0.004) -> np.ndarray:
    """Point times (s, strictly increasing, from ``t``: the fixed-period grid
    and any instants that must be points) such that the controller's
    interpolation keeps to the plan. ``motion(t)`` -> (Q, Qd, Qdd), each (M, n):
    the plan's continuous motion (all arms' joints side by side);
    ``effort(t, Q, Qd, Qdd)`` -> (M, n) torques, N.m, when efforts are published
    (checked as linearly interpolated, against ``effort_max``)."""
    t = np.unique(np.asarray(t, dtype=float))
    if np.all(np.isfinite(qd_max)) and np.all(np.isfinite(qdd_max)):
        v_scale, a_scale = qd_max, qdd_max
    else:                               # a joint without a limit: its planned peak is the scale
        _, Qd, Qdd = motion(np.linspace(t[0], t[-1], 20 * len(t)))
        v_scale, a_scale = _scales(qd_max, Qd), _scales(qdd_max, Qdd)
    for _ in range(MAX_ROUNDS):
        bad = segments_off(motion, t, v_scale, a_scale, effort, effort_max, position_tol, rate_tol)
        if not bad.any():
            return t
        t = np.sort(np.concatenate([t, (t[:-1][bad] + t[1:][bad]) / 2]))
    return t


def segments_off(motion, t, v_scale, a_scale, effort=None, effort_max=None, position_tol=5e-5,
                 rate_tol=0.004) -> np.ndarray:
    """Boolean (len(t) - 1,): the segments whose interpolation strays from the plan."""
    P, V, A = motion(t)
    k = len(t) - 1
    frac = np.asarray(CHECKS)
    tc = (t[:-1, None] + frac[None, :] * np.diff(t)[:, None]).ravel()        # (k * m,)
    seg = np.repeat(np.arange(k), len(frac))
    Pc, Vc, Ac = motion(tc)
    p, v, a = quintic(t[seg], t[seg + 1], P[seg], V[seg], A[seg], P[seg + 1], V[seg + 1], A[seg + 1], tc)
    off = ((np.abs(p - Pc) > position_tol) | (np.abs(v - Vc) > rate_tol * v_scale)
           | (np.abs(a - Ac) > rate_tol * a_scale)).any(axis=1)
    bad = np.bincount(seg, weights=off, minlength=k) > 0
    if effort is not None:
        ef = np.asarray(EFFORT_CHECKS)
        te = (t[:-1, None] + ef[None, :] * np.diff(t)[:, None]).ravel()
        se = np.repeat(np.arange(k), len(ef))
        E, Ee = effort(t, P, V, A), effort(te, *motion(te))
        s = np.tile(ef, k)[:, None]
        lin = (1 - s) * E[se] + s * E[se + 1]
        bad |= np.bincount(se, weights=(np.abs(lin - Ee) > rate_tol * effort_max).any(axis=1), minlength=k) > 0
    return bad
