"""The closed forms of swept spheres (coop_dynamics.swept_spheres) against
brute force: segments' closest points against a dense search of both
segments, including points (a sphere's segment) and parallel segments."""
import numpy as np

from coop_dynamics.swept_spheres import closest_points, segments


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
    a, b, s, t = closest_points(P0, P1, Q0, Q1)
    assert ((s >= 0) & (s <= 1) & (t >= 0) & (t <= 1)).all()
    np.testing.assert_allclose(a, P0 + s[:, None] * (P1 - P0), atol=1e-15)
    d = np.linalg.norm(a - b, axis=1)
    for m, c in enumerate(cases):
        dense = _dense(*c)
        step = max(np.linalg.norm(c[1] - c[0]), np.linalg.norm(c[3] - c[2])) / 600
        assert dense - step <= d[m] <= dense + 1e-12, (m % 6, d[m], dense)   # never farther than a grid point pair


def test_segments_lie_along_the_bodies_z_axes():
    R = np.linalg.qr(np.random.default_rng(2).normal(size=(3, 3)))[0]
    t = np.array([0.1, -0.2, 0.3])
    a, b = segments(R[None], t[None], np.array([0.25]))
    np.testing.assert_allclose(a[0], t - 0.25 * R[:, 2])
    np.testing.assert_allclose(b[0], t + 0.25 * R[:, 2])
