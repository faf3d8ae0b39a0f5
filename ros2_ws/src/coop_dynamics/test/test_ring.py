"""The ring of samples (coop_dynamics.ring) against brute force: the
nearest row by weighted distance (to single precision, the lookup's), the
oldest rows giving way, the latest rows in order."""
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
        latest = ring.latest(len(K))
        assert np.array_equal(ring.rows["value"][latest], V)
        q = rng.normal(size=(25, 3))
        D = (((q[:, None] - K[None]) * w) ** 2).sum(axis=2)           # (25, len(K)) squared distances
        index = {int(row): i for i, row in enumerate(latest)}          # ring row -> position in K
        picked = D[np.arange(25), [index[int(r)] for r in ring.nearest(q)]]
        scale = ((q * w) ** 2).sum(axis=1) + ((K * w) ** 2).sum(axis=1).max()
        assert (picked <= D.min(axis=1) + 1e-6 * scale).all()         # single precision: 6e-8 of the norms
        assert (picked == D.min(axis=1)).mean() >= 0.9                 # and mostly the exact nearest row
