"""A ring of the last samples seen, with a nearest-sample lookup.

What the collision model's carried bounds (``collision.CollisionModel.
clearance``) and the planner's Newton starts for URDF arms
(``coop_planner.problem``) keep of the samples before: each row a key (a
sample's coordinates, weighted per column and compared by Euclidean
distance) and named arrays of any trailing shape.
"""
from __future__ import annotations

import numpy as np


class NearestRing:
    """The last ``size`` rows added (the oldest give way). ``weights``: one
    per key column; ``shapes``: name -> the trailing shape of that array."""

    def __init__(self, size: int, weights, **shapes):
        self.weights = np.asarray(weights, dtype=float)
        self._key = np.zeros((size, len(self.weights)))        # -2 x the weighted keys
        self._norm = np.full(size, np.inf)                     # their squared norms (inf: an empty row)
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
        self._key[at], self._norm[at] = -2.0 * w, np.einsum("mk,mk->m", w, w)
        for name, value in rows.items():
            self.rows[name][at] = value[-m:]
        self.next, self.filled = (self.next + m) % size, min(self.filled + m, size)

    def nearest(self, key: np.ndarray) -> np.ndarray:
        """(N,) the row of each sample's (keys (N, k)) nearest one."""
        return np.argmin(self._norm + (key * self.weights) @ self._key.T, axis=1)

    def latest(self, m: int) -> np.ndarray:
        """(m,) the rows of the last m samples added, in their order."""
        return (self.next - m + np.arange(m)) % len(self._norm)
