"""The object's independent coordinates c and the pose, twist and
acceleration they give (method.md sec. 5: the planner splines c).

planar: c = (x, y[, yaw]) in m and rad, world frame; (x, y) for a point-mass
object (a sphere held at its centre, whose spin is free).

spatial: c = (x, y, z[, r]) where r is the rotation vector of the object's
orientation relative to a reference orientation R0 (the start's):
R(c) = R0 exp([r]x). Why this chart: it is minimal (three numbers, nothing
like a quaternion's unit norm for a spline to break), smooth, it makes the
geodesic rotation from start to goal a straight line in c (so the straight
initial shape turns the object about one fixed axis), and its only
singularity, |r| = 2 pi, is far outside any transfer (the planner's knot box
keeps r within half a turn of the segment from 0 to the goal's). Euler
angles would have gimbal lock at reachable orientations.

Twist and acceleration (world frame, at the object's centre; per unit of the
path parameter when c', c'' are lambda-derivatives): v = p', a = p'';
w = R J(r) r', w' = R (J(r) r'' + J'(r) r'), with J the right Jacobian of
SO(3), J(r) = I - (1 - cos t)/t^2 [r]x + (t - sin t)/t^3 [r]x^2, t = |r|.
Everything is vectorised over N samples.
"""
from __future__ import annotations

import math

import numpy as np


def skew(r: np.ndarray) -> np.ndarray:
    """[r]x for r (N, 3): (N, 3, 3)."""
    K = np.zeros(r.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -r[..., 2], r[..., 1]
    K[..., 1, 0], K[..., 1, 2] = r[..., 2], -r[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -r[..., 1], r[..., 0]
    return K


def _powers(t: np.ndarray):
    """(small, ts, t^2, t^4): where t < 0.1 the coefficients take their
    series (no cancellation), elsewhere their closed forms at ts (1 where small)."""
    small = t < 0.1
    t2 = t * t
    return small, np.where(small, 1.0, t), t2, t2 * t2


def _exp_coefficients(t: np.ndarray):
    """a = (1 - cos t)/t^2 and sin(t)/t (``_coefficients``' first and last):
    all that exp_so3 needs."""
    small, ts, t2, t4 = _powers(t)
    a = np.where(small, 0.5 - t2 / 24 + t4 / 720 - t4 * t2 / 40320, (1 - np.cos(ts)) / ts**2)
    s = np.where(small, 1 - t2 / 6 + t4 / 120 - t4 * t2 / 5040, np.sin(ts) / ts)
    return a, s


def _coefficients(t: np.ndarray):
    """a = (1 - cos t)/t^2, b = (t - sin t)/t^3, alpha = a'(t)/t,
    beta = b'(t)/t and sin(t)/t, with series below t = 0.1 (no cancellation)."""
    small, ts, t2, t4 = _powers(t)
    a, s = _exp_coefficients(t)
    b = np.where(small, 1 / 6 - t2 / 120 + t4 / 5040 - t4 * t2 / 362880, (ts - np.sin(ts)) / ts**3)
    al = np.where(small, -1 / 12 + t2 / 180 - t4 / 6720 + t4 * t2 / 453600,
                  (ts * np.sin(ts) - 2 * (1 - np.cos(ts))) / ts**4)
    be = np.where(small, -1 / 60 + t2 / 1260 - t4 / 60480 + t4 * t2 / 4989600,
                  ((1 - np.cos(ts)) * ts - 3 * (ts - np.sin(ts))) / ts**5)
    return a, b, al, be, s


def exp_so3(r: np.ndarray) -> np.ndarray:
    """Rotation matrices exp([r]x) (N, 3, 3) of rotation vectors r (N, 3), rad."""
    t = np.linalg.norm(r, axis=-1)
    a, s = _exp_coefficients(t)
    K = skew(r)
    return np.eye(3) + s[..., None, None] * K + a[..., None, None] * (K @ K)


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of one rotation matrix, |r| <= pi."""
    import pinocchio as pin
    return np.array(pin.log3(np.asarray(R, dtype=float)))


def right_jacobian(r: np.ndarray, rp: np.ndarray | None = None):
    """J(r) (N, 3, 3) and, given rp = r' (N, 3), J'(r) r' (N, 3)."""
    t = np.linalg.norm(r, axis=-1)
    a, b, al, be, _ = _coefficients(t)
    K = skew(r)
    K2 = K @ K
    J = np.eye(3) - a[..., None, None] * K + b[..., None, None] * K2
    if rp is None:
        return J, None
    Kp = skew(rp)
    rr = np.sum(r * rp, axis=-1)                       # t t'
    dJ = (-(al * rr)[..., None, None] * K - a[..., None, None] * Kp
          + (be * rr)[..., None, None] * K2 + b[..., None, None] * (Kp @ K + K @ Kp))
    return J, np.einsum("nij,nj->ni", dJ, rp)


class Coordinates:
    """The object's coordinates on a system: ``dim`` numbers per pose.

    planar: bool; rotates: whether the orientation is controlled
    (``System.object_rotates``); R0: the reference orientation (3x3) of the
    spatial chart (the start's)."""

    def __init__(self, planar: bool, rotates: bool, R0: np.ndarray | None = None):
        self.planar, self.rotates = planar, rotates
        self.R0 = np.eye(3) if R0 is None else np.array(R0, dtype=float)
        self.dim = (2 if planar else 3) + ((1 if planar else 3) if rotates else 0)

    def of(self, X: np.ndarray) -> np.ndarray:
        """Coordinates (dim,) of one object pose (4x4); the spatial rotation
        vector is the one of R0^T R with |r| <= pi."""
        if self.planar:
            c = [X[0, 3], X[1, 3]] + ([math.atan2(X[1, 0], X[0, 0])] if self.rotates else [])
            return np.array(c)
        c = np.array(X[:3, 3], dtype=float)
        return np.concatenate([c, log_so3(self.R0.T @ X[:3, :3])]) if self.rotates else c

    def poses(self, c: np.ndarray) -> np.ndarray:
        """Object poses (N, 4, 4) of coordinates (N, dim)."""
        N = len(c)
        X = np.tile(np.eye(4), (N, 1, 1))
        if self.planar:
            X[:, 0, 3], X[:, 1, 3] = c[:, 0], c[:, 1]
            if self.rotates:
                X[:, 0, 0] = X[:, 1, 1] = np.cos(c[:, 2])
                X[:, 1, 0] = np.sin(c[:, 2])
                X[:, 0, 1] = -X[:, 1, 0]
            return X
        X[:, :3, 3] = c[:, :3]
        X[:, :3, :3] = self.R0 @ exp_so3(c[:, 3:]) if self.rotates else self.R0
        return X

    def twists(self, c: np.ndarray) -> np.ndarray:
        """(N, 6, dim): the object's twist (linear, angular; world frame, at
        its origin) per unit of each coordinate at c (N, dim): ``motion``'s
        V with c' a unit vector."""
        N = len(c)
        V = np.zeros((N, 6, self.dim))
        if self.planar:
            V[:, 0, 0] = V[:, 1, 1] = 1.0
            if self.rotates:
                V[:, 5, 2] = 1.0
            return V
        V[:, 0, 0] = V[:, 1, 1] = V[:, 2, 2] = 1.0
        if self.rotates:
            J, _ = right_jacobian(c[:, 3:])
            V[:, 3:, 3:] = self.poses(c)[:, :3, :3] @ J
        return V

    def motion(self, c: np.ndarray, cp: np.ndarray, cpp: np.ndarray):
        """Poses X (N, 4, 4), twists V and accelerations A (N, 6: linear,
        angular; world frame at the object's centre) of a path c with its
        derivatives c', c'' (N, dim)."""
        X = self.poses(c)
        N = len(c)
        V, A = np.zeros((N, 6)), np.zeros((N, 6))
        if self.planar:
            V[:, :2], A[:, :2] = cp[:, :2], cpp[:, :2]
            if self.rotates:
                V[:, 5], A[:, 5] = cp[:, 2], cpp[:, 2]
            return X, V, A
        V[:, :3], A[:, :3] = cp[:, :3], cpp[:, :3]
        if self.rotates:
            r, rp, rpp = c[:, 3:], cp[:, 3:], cpp[:, 3:]
            J, dJrp = right_jacobian(r, rp)
            R = X[:, :3, :3]
            V[:, 3:] = np.einsum("nij,nj->ni", R, np.einsum("nij,nj->ni", J, rp))
            A[:, 3:] = np.einsum("nij,nj->ni", R, np.einsum("nij,nj->ni", J, rpp) + dJrp)
        return X, V, A
