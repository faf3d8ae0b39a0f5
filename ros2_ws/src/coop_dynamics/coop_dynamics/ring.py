"""A ring of the last samples seen, with a nearest-sample lookup.

What the collision model's carried bounds (``collision.CollisionModel.
clearance``) and the planner's Newton starts for URDF arms
(``coop_planner.problem``) keep of the samples before: each row a key (a
sample's coordinates, weighted per column and compared by Euclidean
distance) and named arrays of any trailing shape.

The lookup compares in single precision: on one BLAS thread its (N, k) x
(k, size) product costs a tenth of double precision's (measured: 0.12 ms
against 1.3 ms at N = 200, k = 12, size = 512), and a row it picks in place
of the exact nearest is within single precision's rounding of it, which
neither caller depends on (a carried bound holds from any pooled row; a
Newton start only needs to be close).
"""
from __future__ import annotations

import numpy as np


class NearestRing:
    """The last ``size`` rows added (the oldest give way). ``weights``: one
    per key column; ``shapes``: name -> the trailing shape of that array."""

    def __init__(self, size: int, weights, **shapes):
        self.weights = np.asarray(weights, dtype=float)
        self._key = np.zeros((len(self.weights), size), np.float32)   # -2 x the weighted keys, by column
        self._norm = np.full(size, np.inf, np.float32)                # their squared norms (inf: an empty row)
        self.rows = {name: np.zeros((size,) + tuple(shape)) for name, shape in shapes.items()}
        self.filled, self.next = 0, 0

    def __len__(self) -> int:
        return self.filled

    def add(self, key: np.ndarray, **rows: np.ndarray) -> None:
        """Add samples (keys (N, k) and every named array's rows; their last
        ``size`` at most) in place of the oldest."""
        size = len(self._norm)
        m = min(len(key), size)
        at = (self.next + np.arange(m)) % size
        w = key[-m:] * self.weights
        self._key[:, at], self._norm[at] = -2.0 * w.T, np.einsum("mk,mk->m", w, w)
        for name, value in rows.items():
            self.rows[name][at] = value[-m:]
        self.next, self.filled = (self.next + m) % size, min(self.filled + m, size)

    def nearest(self, key: np.ndarray) -> np.ndarray:
        """(N,) the row of each sample's (keys (N, k)) nearest one (to
        single precision)."""
        return np.argmin(self._norm + (key * self.weights).astype(np.float32) @ self._key, axis=1)

    def latest(self, m: int) -> np.ndarray:
        """(m,) the rows of the last m samples added, in their order."""
        return (self.next - m + np.arange(m)) % len(self._norm)
