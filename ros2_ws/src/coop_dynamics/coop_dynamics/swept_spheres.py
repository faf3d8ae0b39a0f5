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
point. In penetration its depth is the swept segment's only while the
other body stays inside the caps' slab by at least that depth (``margin``:
then every translation shorter than the depth leaves the body inside the
slab, where the cylinder is the infinite one, whose depth the closed form
is; a body near a cap escapes through it, a shorter way): the callers take
the other cases, and the caps', from coal.

The planar systems' bodies are all of these (link capsules in the plane, a
sphere or a post standing on the plane), so their clearance needs no GJK
per sample and pair: ``compiled_clearance`` compiles these expressions
(``Casadi``) over every sample and pair; ``Numpy`` evaluates the same on
arrays (the tests' check of them against brute force).

Segments are end points, world frame, m: (..., 3) arrays (``Numpy``) or
(3, 1) casadi columns (``Casadi``).
"""
from __future__ import annotations

import dataclasses

import casadi as ca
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


class Numpy:
    """The closed forms' operations on numpy arrays of segments (..., 3)."""
    dot = staticmethod(lambda u, v: np.einsum("...i,...i->...", u, v))
    where = staticmethod(np.where)
    unit = staticmethod(lambda x: np.clip(x, 0.0, 1.0))
    along = staticmethod(lambda p0, p1, s: p0 + s[..., None] * (p1 - p0))
    norm = staticmethod(lambda u: np.sqrt(np.einsum("...i,...i->...", u, u)))
    fmax, fabs = staticmethod(np.fmax), staticmethod(np.fabs)


class Casadi:
    """The same on casadi column vectors (3, 1): the closed forms as
    expressions (``compiled_clearance``)."""
    dot = staticmethod(ca.dot)
    where = staticmethod(ca.if_else)
    unit = staticmethod(lambda x: ca.fmin(ca.fmax(x, 0.0), 1.0))
    along = staticmethod(lambda p0, p1, s: p0 + s * (p1 - p0))
    norm = staticmethod(ca.norm_2)
    fmax, fabs = staticmethod(ca.fmax), staticmethod(ca.fabs)


def closest_parameters(p0, p1, q0, q1, ops=Numpy):
    """The parameters s, t in [0, 1] (shape (...)) of the closest points
    p0 + s (p1 - p0) and q0 + t (q1 - q0) of two segments (Ericson,
    Real-Time Collision Detection, 5.1.9: s from the lines' closest points,
    or, for parallel segments and where q is a point, q0's projection on p;
    t from s, and s again where t was clamped; a point's segment has zero
    length and the safe divisions make these formulas its projections)."""
    w, unit = ops.where, ops.unit
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e = ops.dot(d1, d1), ops.dot(d2, d2)
    b, c, f = ops.dot(d1, d2), ops.dot(d1, r), ops.dot(d2, r)
    a_, e_ = w(a <= POINT, 1.0, a), w(e <= POINT, 1.0, e)
    denom = a * e - b * b
    proj = unit(-c / a_)                                 # q0's projection on p
    s = w(denom > POINT * POINT, unit((b * f - c * e) / w(denom > POINT * POINT, denom, 1.0)), proj)
    t = (b * s + f) / e_
    s = w(t < 0.0, proj, w(t > 1.0, unit((b - c) / a_), s))
    return s, unit(t)


def signed_distance(p0, p1, r1, q0, q1, r2, ops=Numpy):
    """(d, s, t, gap): the signed distance of two swept segments (radii r1,
    r2), the closest points' parameters and the vector from the first's
    closest point to the second's."""
    s, t = closest_parameters(p0, p1, q0, q1, ops)
    gap = ops.along(q0, q1, t) - ops.along(p0, p1, s)
    return ops.norm(gap) - r1 - r2, s, t, gap


def margin(c0, c1, q0, q1, r, ops=Numpy):
    """How far (m) a swept segment (ends q0, q1, radius r) stays inside the
    slab between the caps of a cylinder with axis ends c0, c1: the half
    length less the segment's largest axial reach from the centre and less
    its radius (negative: it reaches past a cap)."""
    axis, mid = c1 - c0, (c0 + c1) / 2
    length = ops.norm(axis)
    reach = ops.fmax(ops.fabs(ops.dot(q0 - mid, axis)), ops.fabs(ops.dot(q1 - mid, axis))) / length
    return length / 2 - reach - r
