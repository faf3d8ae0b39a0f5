"""The closed forms of swept spheres (coop_dynamics.swept_spheres) against
brute force: segments' closest points against a dense search of both
segments, including points (a sphere's segment) and parallel segments
(the numpy evaluation of the expressions ``compiled_clearance`` compiles;
the compiled ones against coal: test_collision)."""
import numpy as np
import pytest

from coop_dynamics.swept_spheres import Numpy, closest_parameters, signed_distance


def _dense(p0, p1, q0, q1, n=601):
    s = np.linspace(0.0, 1.0, n)
    P, Q = p0 + s[:, None] * (p1 - p0), q0 + s[:, None] * (q1 - q0)
    return np.linalg.norm(P[:, None] - Q[None], axis=2).min()


def test_closest_points_against_a_dense_search():
    rng = np.random.default_rng(7)
    cases = []
    for k in range(120):
        p0, p1, q0, q1 = rng.normal(size=(4, 3))
        kind = k % 6
        if kind == 1:
            p1 = p0.copy()                                   # a point and a segment
        elif kind == 2:
            q1 = q0.copy()
        elif kind == 3:
            p1, q1 = p0.copy(), q0.copy()                    # two points
        elif kind == 4:
            q1 = q0 + 0.7 * (p1 - p0)                        # parallel
        elif kind == 5:
            q0, q1 = p0 + 0.2 * (p1 - p0) + [0, 0, 0.1], p0 + 0.6 * (p1 - p0) + [0, 0, 0.1]   # overlapping, parallel
        cases.append((p0, p1, q0, q1))
    P0, P1, Q0, Q1 = (np.array(c) for c in zip(*cases))
    s, t = closest_parameters(P0, P1, Q0, Q1)
    assert ((s >= 0) & (s <= 1) & (t >= 0) & (t <= 1)).all()
    d = np.linalg.norm(Numpy.along(Q0, Q1, t) - Numpy.along(P0, P1, s), axis=1)
    np.testing.assert_allclose(signed_distance(P0, P1, 0.01, Q0, Q1, 0.02)[0], d - 0.03, atol=1e-15)
    for m, c in enumerate(cases):
        dense = _dense(*c)
        step = max(np.linalg.norm(c[1] - c[0]), np.linalg.norm(c[3] - c[2])) / 600
        assert dense - step <= d[m] <= dense + 1e-12, (m % 6, d[m], dense)   # never farther than a grid point pair


def test_margin_inside_a_cylinders_caps():
    """A standing cylinder (axis -0.15 .. 0.15 m along z, centred at (1, 0,
    0.1)) and a tilted segment of radius 0.03 m: the half length less the
    segment's largest axial reach from the centre less its radius, either
    axis direction."""
    from coop_dynamics.swept_spheres import margin
    c0, c1 = np.array([1.0, 0.0, -0.05]), np.array([1.0, 0.0, 0.25])
    q0, q1 = np.array([0.5, 0.2, 0.12]), np.array([1.5, -0.1, 0.04])
    for a, b in ((c0, c1), (c1, c0)):
        assert margin(a, b, q0, q1, 0.03) == pytest.approx(0.15 - 0.06 - 0.03, abs=1e-15)
