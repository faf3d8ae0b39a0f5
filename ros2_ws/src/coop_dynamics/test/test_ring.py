"""The ring of samples (coop_dynamics.ring) against brute force: the
nearest row by weighted distance, the oldest rows giving way, the latest
rows in order."""
import numpy as np

from coop_dynamics.ring import NearestRing


def test_nearest_rows_and_wrapping_against_brute_force():
    rng = np.random.default_rng(3)
    w = np.array([1.0, 1.0, 0.1])
    ring = NearestRing(50, w, value=(2,))
    keys, values = [], []
    for n in (7, 30, 1, 40, 120):                    # the last adds wrap around, the 120 more than the ring holds
        k, v = rng.normal(size=(n, 3)), rng.normal(size=(n, 2))
        ring.add(k, value=v)
        keys.append(k), values.append(v)
        K, V = np.concatenate(keys)[-50:], np.concatenate(values)[-50:]
        assert len(ring) == len(K)
        assert np.array_equal(ring.rows["value"][ring.latest(len(K))], V)
        q = rng.normal(size=(25, 3))
        want = V[np.argmin((((q[:, None] - K[None]) * w) ** 2).sum(axis=2), axis=1)]
        assert np.array_equal(ring.rows["value"][ring.nearest(q)], want)
