"""The epigraph rows' Jacobian as an operator, formed row by row only where
the SQP asks (``sqp.Rows``: ``rows``, ``dot``, ``tdot``).

The search's rows are g = 1 - A / T^2 - B per sample and limit row (N
samples, M rows each, sample-major), and every sample depends only on its
own spline values (c, c', c''), which are linear in the knots. So

    d g / d knots = L (local derivatives, (N, M, 3, d)) x Bk (the spline
    basis' derivatives per sample, (N, K, 3)) x span (the knots' scaling),

and the planned internal wrench's columns are E (N, n, n_int) times its
splines' basis (N, K + 2) on the torque rows, exactly. The dense matrix
(N M rows x K d + parts (K + 2) n_int + 1 columns: thousands of rows on the
exchange step's grid) is what one SQP iteration used to build, copy and
multiply; the QP reads only the rows near active (``sqp.SCREEN``), its
screen needs J d on all rows (here from the local derivatives: O(N M 3 d)),
and the BFGS update J' lam only on the rows with multipliers.

Pure numpy; no planner state (``Search.constraint_operator`` builds it).
"""
from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass
class InternalColumns:
    """The planned internal wrench's columns (``Search.nu_of``'s layout:
    parts x (K + 2) x n_int, after the knots' columns): on the torque rows
    ``col .. col + n`` (+H / T^2 + G <= 1) d g = coef[part] E basis, on the
    next n rows (-H / T^2 - G) its negative. E (N, n, n_int): the torques of
    the internal directions per sample; basis (N, K + 2): the internal
    splines' basis; coef (parts,): -(1 / T^2, 1) x each part's scale."""
    E: np.ndarray
    basis: np.ndarray
    col: int
    coef: np.ndarray

    @property
    def width(self) -> int:
        return len(self.coef) * self.basis.shape[1] * self.E.shape[2]


class EpigraphJacobian:
    """d g / d (scaled knots, scaled internal-wrench values, T) of a shape's
    epigraph rows (``sqp.Rows``). L (N, M, 3, d): d g / d (c, c', c'') per
    sample and row; Bk (N, K, 3): d (c, c', c'') / d knots; span: the knots'
    scale ((d,) or (K, d)); dT (N M,): d g / d T (already in the solver's
    T units); internal: the internal wrench's columns (None: none)."""

    def __init__(self, L: np.ndarray, Bk: np.ndarray, span: np.ndarray, dT: np.ndarray,
                 internal: InternalColumns | None = None):
        self.L, self.Bk, self.dT, self.internal = L, Bk, dT, internal
        N, M, _, d = L.shape
        K = Bk.shape[1]
        self.span = np.broadcast_to(span, (K, d))
        self.M, self.n_knot = M, K * d
        self.shape = (N * M, self.n_knot + (internal.width if internal else 0) + 1)

    def rows(self, idx: np.ndarray) -> np.ndarray:
        """The dense rows idx (len(idx), columns), C-contiguous."""
        idx = np.asarray(idx, dtype=np.intp)
        n_s, r = np.divmod(idx, self.M)
        out = np.empty((len(idx), self.shape[1]))
        knots = np.matmul(self.Bk[n_s], self.L[n_s, r])                   # (l, K, d)
        knots *= self.span
        out[:, :self.n_knot] = knots.reshape(len(idx), self.n_knot)
        if self.internal is not None:
            self._internal_rows(n_s, r, out[:, self.n_knot:-1])
        out[:, -1] = self.dT[idx]
        return out

    def _internal_rows(self, n_s: np.ndarray, r: np.ndarray, out: np.ndarray) -> None:
        """The internal wrench's columns of the rows (sample n_s, row r) into
        out (l, width): zero but on the torque rows."""
        c = self.internal
        n = c.E.shape[1]
        j = r - c.col
        on = np.flatnonzero((j >= 0) & (j < 2 * n))
        out[:] = 0.0
        if not on.size:
            return
        j, at = j[on], n_s[on]
        per = c.basis[at][:, :, None] * c.E[at, j % n][:, None, :]         # (on, K + 2, n_int)
        per *= np.where(j < n, 1.0, -1.0)[:, None, None]
        out[on] = (c.coef[None, :, None, None] * per[:, None]).reshape(len(on), -1)

    def dot(self, v: np.ndarray) -> np.ndarray:
        """J v (N M,) for a direction v of every column."""
        N, M, _, d = self.L.shape
        vx = v[:self.n_knot].reshape(-1, d) * self.span                  # (K, d)
        w = np.matmul(self.Bk.transpose(0, 2, 1), vx)                    # (N, 3, d): the local direction
        out = np.matmul(self.L.reshape(N, M, -1), w.reshape(N, -1, 1))[:, :, 0]
        if self.internal is not None:
            c = self.internal
            n = c.E.shape[1]
            vn = v[self.n_knot:-1].reshape(len(c.coef), c.basis.shape[1], -1)      # (parts, K + 2, n_int)
            u = np.einsum("p,nk,pki->ni", c.coef, c.basis, vn)
            t = np.matmul(c.E, u[:, :, None])[:, :, 0]                             # (N, n)
            out[:, c.col:c.col + n] += t
            out[:, c.col + n:c.col + 2 * n] -= t
        out = out.reshape(-1)
        out += self.dT * v[-1]
        return out

    def tdot(self, lam: np.ndarray) -> np.ndarray:
        """J' lam (columns,), from the rows where lam is not zero."""
        nz = np.flatnonzero(lam)
        return self.rows(nz).T @ lam[nz]

    def dense(self) -> np.ndarray:
        """The whole matrix (N M, columns)."""
        return self.rows(np.arange(self.shape[0]))
