"""Segment distances (coop_dynamics.segments) against coal's capsule and
sphere solvers: random segments in space and in the plane, parallel ones,
points, and nearly crossing ones (penetrations)."""
import coal
import numpy as np
import pytest

from coop_dynamics.segments import segment_distances


def _coal_body(p, q, r):
    """coal's capsule of radius r from p to q (a sphere where they coincide) and its transform."""
    v = q - p
    L = float(np.linalg.norm(v))
    M = np.eye(4)
    M[:3, 3] = (p + q) / 2
    if L < 1e-9:
        return coal.Sphere(r), coal.Transform3s(M[:3, :3], M[:3, 3])
    z = v / L
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    M[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    return coal.Capsule(r, L), coal.Transform3s(M[:3, :3], M[:3, 3])


@pytest.mark.parametrize("case", ["space", "plane", "parallel", "point", "points", "crossing"])
def test_segment_distance_less_the_radii_is_coals_signed_distance(case):
    rng = np.random.default_rng(["space", "plane", "parallel", "point", "points", "crossing"].index(case))
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    request.gjk_tolerance = 1e-9
    P1, Q1, P2, Q2, ours, theirs = [], [], [], [], [], []
    for _ in range(300):
        p1, q1, p2, q2 = (rng.normal(size=3) * 0.5 for _ in range(4))
        if case == "plane":
            p1[2] = q1[2] = p2[2] = q2[2] = 0.0
        elif case == "parallel":
            q2 = p2 + (q1 - p1) * rng.uniform(0.2, 1.5)
        elif case == "point":
            q1 = p1.copy()
        elif case == "points":
            q1, q2 = p1.copy(), p2.copy()
        elif case == "crossing":
            p2 = p1 + 0.3 * (q1 - p1) + rng.normal(size=3) * 1e-3
        r1, r2 = rng.uniform(0.01, 0.1, 2)
        result.clear()
        theirs.append(coal.distance(*_coal_body(p1, q1, r1), *_coal_body(p2, q2, r2), request, result))
        ours.append(float(segment_distances(p1, q1, p2, q2)) - r1 - r2)
        for a, b in zip((P1, Q1, P2, Q2), (p1, q1, p2, q2)):
            a.append(b)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
    if case == "crossing":
        assert (np.array(theirs) < 0).mean() > 0.9
    # vectorised: the same values as one by one
    many = segment_distances(*(np.array(a).reshape(30, 10, 3) for a in (P1, Q1, P2, Q2)))
    np.testing.assert_array_equal(many.ravel(), [segment_distances(*x) for x in zip(P1, Q1, P2, Q2)])
