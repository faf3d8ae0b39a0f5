"""Distances between swept spheres in closed form, vectorised.

A sphere is a point swept by its radius, a capsule a segment swept by its
radius. The signed distance of two of them is the distance of their
segments less both radii: apart, and in penetration too (the depth: their
segments' Minkowski difference is a flat parallelogram, so the shortest
way out is its distance to the origin plus the radii, or the radii
alone out of its plane where the segments cross). Measured against coal's
GJK / EPA for these shapes: 3e-12 m apart, 6e-9 m in penetration.

A cylinder is its axis segment swept by its radius where it is apart from
the other body and its closest point lies strictly between its caps: the
swept segment contains the cylinder, and there they share the nearest
point. Its depth in penetration is not the swept segment's (a body near a
cap escapes through the cap, a shorter way): the callers take those cases,
and the caps', from coal.

The planar systems' bodies are all of these (link capsules in the plane, a
sphere or a post standing on the plane), so their clearance needs no GJK
per sample and pair: one vectorised pass over every sample and pair
(``collision.CollisionModel`` uses it where every checked pair is such a
pair).

Segments are (..., 3) end point arrays, world frame, m.
"""
from __future__ import annotations

import dataclasses

import coal
import numpy as np

POINT = 1e-24    # m^2: a segment this short (squared length) is a point (a sphere's both ends coincide)


@dataclasses.dataclass
class Swept:
    """One body as a swept segment in its own frame: from -half to +half
    along its z axis (m; 0: a sphere), its radius (m), and whether its ends
    are flat caps (a cylinder: exact only apart and off them)."""
    half: float
    radius: float
    capped: bool


def swept(geometry) -> Swept | None:
    """A coal sphere, capsule or cylinder (axis: its local z, as coal's) as
    a swept segment; None for any other shape."""
    if isinstance(geometry, coal.Sphere):
        return Swept(0.0, float(geometry.radius), False)
    if isinstance(geometry, (coal.Capsule, coal.Cylinder)):
        return Swept(float(geometry.halfLength), float(geometry.radius), isinstance(geometry, coal.Cylinder))
    return None


def segments(R: np.ndarray, t: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The end points (..., 3) of swept segments with world rotations R
    (..., 3, 3), origins t (..., 3) and half lengths ``half`` (...) along
    their z axes."""
    h = R[..., :, 2] * half[..., None]
    return t - h, t + h


def closest_parameters(p0, p1, q0, q1) -> tuple[np.ndarray, np.ndarray]:
    """The parameters s, t in [0, 1] (shape (...)) of the closest points
    p0 + s (p1 - p0) and q0 + t (q1 - q0) of two segments (Ericson,
    Real-Time Collision Detection, 5.1.9; segments of zero length are
    points; parallel ones take s at its clamped start)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e = _dot(d1, d1), _dot(d2, d2)
    b, c, f = _dot(d1, d2), _dot(d1, r), _dot(d2, r)
    p_point, q_point = a <= POINT, e <= POINT
    a_, e_ = np.where(p_point, 1.0, a), np.where(q_point, 1.0, e)
    denom = a * e - b * b
    s = np.where(denom > 0.0, np.clip((b * f - c * e) / np.where(denom > 0.0, denom, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / e_
    s = np.where(t < 0.0, np.clip(-c / a_, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a_, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    # one of them a point: the other's projection of it
    s = np.where(q_point, np.clip(-c / a_, 0.0, 1.0), s)
    t = np.where(q_point, 0.0, t)
    t = np.where(p_point, np.clip(f / e_, 0.0, 1.0), t)
    s = np.where(p_point, 0.0, s)
    return s, t


def closest_points(p0, p1, q0, q1) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The closest points (..., 3) of two segments and their parameters s, t."""
    s, t = closest_parameters(p0, p1, q0, q1)
    return p0 + s[..., None] * (p1 - p0), q0 + t[..., None] * (q1 - q0), s, t


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", u, v)
