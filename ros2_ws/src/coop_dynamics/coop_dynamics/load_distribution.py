"""Load distribution: which contact wrenches the arms apply to the object.

The object's Newton-Euler equations (thesis 3.08-3.09) about its centre of mass
C, world frame: G w = W_obj, with w = (w_1, w_2) the wrenches each arm applies
ON the object at its grasp point and G = [G_1 G_2] the grasp matrix,
G_a = [[I, 0], [skew(r_a), I]], r_a = p_Ea - p_C (moment columns dropped for a
point grasp; planar systems keep fx, fy, nz). G has more columns than rows, so
the arms can squeeze the object without moving it (null(G)): the torques of a
redundantly actuated closed chain are not unique, which is why the thesis's
matrices (3.27)-(3.32) were singular. A rule must be chosen; every rule here
states itself in the results:

- ``torque_optimal`` (default): minimise sum_j (Gamma_j / Gamma_max,j)^2 over
  both arms subject to G w = W_obj, with Gamma_a = tau0_a + J_a^T w_a. One
  small KKT solve per sample; linear in (tau0, W_obj).
- ``min_norm``: the weighted minimum-norm solution w = G^+ W_obj, minimising
  sum |f|^2 + |n|^2 / L^2 with L the characteristic length of the grasp
  (the largest |r_a|, 1 m if the grasps are at C). Linear; carries no
  internal wrench by construction.
- ``torque_qp``: any wrench inside the torque limits: the torque-optimal one if
  it is within the limits, else the least-squares one under the bounds (a
  small dense QP per sample, proxsuite, warm-started from the neighbouring
  sample), else the one with the smallest peak |Gamma|/Gamma_max (an LP,
  HiGHS) and the sample is reported infeasible. Not linear.

Every function works on N samples at once: G (N, r, m), A (N, n, m),
b (N, n, k), W (N, r, k) for k right-hand sides.
"""
from __future__ import annotations

import numpy as np
from proxsuite import proxqp
from scipy.optimize import linprog

from .kinematics import grasp_offsets_world
from .model import Chain

RULES = ("torque_optimal", "min_norm", "torque_qp")
LINEAR_RULES = ("torque_optimal", "min_norm")


def grasp_matrix(chain: Chain, X: np.ndarray) -> np.ndarray:
    """G (N, r, m): object rows r (fx, fy[, fz], [moments]) by the stacked
    grasp wrench components m, for object poses X (N, 4, 4)."""
    N = len(X)
    blocks = []
    for r, rows in zip(grasp_offsets_world(chain, X), chain.grasp_rows):
        Ga = np.zeros((N, 6, 6))
        Ga[:, :3, :3] = np.eye(3)
        Ga[:, 3:, 3:] = np.eye(3)
        Ga[:, 3, 1], Ga[:, 3, 2] = -r[:, 2], r[:, 1]
        Ga[:, 4, 0], Ga[:, 4, 2] = r[:, 2], -r[:, 0]
        Ga[:, 5, 0], Ga[:, 5, 1] = -r[:, 1], r[:, 0]
        blocks.append(Ga[:, chain.object_rows][:, :, rows])
    return np.concatenate(blocks, axis=2)


def wrench_weights(chain: Chain, X: np.ndarray) -> np.ndarray:
    """Diagonal weights (m,) of the minimum-norm rule: 1 for forces, 1/L^2
    for moments, L = the largest grasp offset |r_a| (1 m if all are zero)."""
    L = max(float(np.linalg.norm(T[:3, 3])) for T in chain.grasp_offsets) or 1.0
    w = []
    for rows in chain.grasp_rows:
        w.extend(1.0 if i < 3 else 1.0 / L**2 for i in rows)
    return np.array(w)


def min_norm(G: np.ndarray, W: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """w = Q^-1 G^T (G Q^-1 G^T)^-1 W with Q = diag(weights): (N, m, k)."""
    Gi = G / weights[None, None, :]
    return np.einsum("nrm,nrk->nmk", Gi, np.linalg.solve(np.einsum("nrm,nsm->nrs", Gi, G), W))


def internal_directions(G0: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """A basis (m, m - r) of the internal wrenches null(G0) at one pose (G0
    (r, m)), orthonormal in the metric of ``weights`` (the min-norm rule's:
    forces in N, moments in N.m / L)."""
    s = 1.0 / np.sqrt(weights)
    _, sv, Vt = np.linalg.svd(G0 * s[None, :])
    rank = int(np.sum(sv > 1e-10 * sv[0]))
    return s[:, None] * Vt[rank:].T


def internal_basis(G: np.ndarray, weights: np.ndarray, N0: np.ndarray) -> np.ndarray:
    """The internal wrenches of N0's directions at every pose: (N, m, m - r),
    N_k = P_k N0 with P_k = I - Q^-1 G_k^T (G_k Q^-1 G_k^T)^-1 G_k the
    projector onto null(G_k) that the min-norm rule removes (Q = diag(weights)).
    Smooth along a path (unlike an SVD basis per sample, whose signs and
    order can jump), so coefficients on it can be splined in time; full rank
    while null(G_k) stays within 90 degrees of null(G0)."""
    Gi = G / weights[None, None, :]
    GN0 = np.einsum("nrm,mi->nri", G, N0)
    corr = np.einsum("nrm,nri->nmi", Gi, np.linalg.solve(np.einsum("nrm,nsm->nrs", Gi, G), GN0))
    return N0[None] - corr


def torque_optimal(G: np.ndarray, A: np.ndarray, b: np.ndarray, W: np.ndarray) -> np.ndarray:
    """argmin_w ||A w + b||^2 subject to G w = W, by the KKT system. A holds
    the normalised transposed Jacobians (N_a J_a^T blocks), b the normalised
    free-arm torques. Returns w (N, m, k)."""
    N, r, m = G.shape
    K = np.zeros((N, m + r, m + r))
    K[:, :m, :m] = np.einsum("nim,nik->nmk", A, A)
    K[:, :m, m:] = np.transpose(G, (0, 2, 1))
    K[:, m:, :m] = G
    rhs = np.concatenate([-np.einsum("nim,nik->nmk", A, b), W], axis=1)
    return np.linalg.solve(K, rhs)[:, :m, :]


def _peak_lp(G, A, b, W):
    """min t s.t. G w = W, -t <= A w + b <= t for one sample: (w, t)."""
    r, m = G.shape
    n = A.shape[0]
    c = np.zeros(m + 1)
    c[-1] = 1.0
    A_ub = np.block([[A, -np.ones((n, 1))], [-A, -np.ones((n, 1))]])
    b_ub = np.concatenate([-b, b])
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=np.hstack([G, np.zeros((r, 1))]), b_eq=W,
                  bounds=[(None, None)] * (m + 1), method="highs")
    if res.status != 0:
        raise ValueError(f"torque_qp: LP failed: {res.message}")
    return res.x[:m], res.x[-1]


class BoundedQP:
    """min ||A w + b||^2 s.t. G w = W, -1 <= A w + b <= 1, one sample at a
    time on one proxsuite dense QP (r equalities, n two-sided inequalities,
    m variables) warm-started from the previous sample's solution. Columns
    are scaled to unit peak in A and equality rows to unit peak, so the
    tolerance ``eps`` (absolute, in the scaled problem) is one on the
    normalised torques psi = A w + b."""

    def __init__(self, m: int, r: int, n: int, eps: float = 1e-10):
        self.dims, self.eps = (m, r, n), eps
        self.qp = self._new()
        self.started = False

    def _new(self):
        qp = proxqp.dense.QP(*self.dims)
        qp.settings.eps_abs = self.eps
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = 1000
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        return qp

    def solve(self, G: np.ndarray, A: np.ndarray, b: np.ndarray, W: np.ndarray) -> np.ndarray | None:
        """w (m,), or None when the bounds cannot be met (or the solver did not converge)."""
        s = 1.0 / np.maximum(np.abs(A).max(axis=0), 1e-300)
        As, Gs = A * s, G * s
        e = 1.0 / np.maximum(np.abs(Gs).max(axis=1), 1e-300)
        args = (2.0 * As.T @ As, 2.0 * As.T @ b, Gs * e[:, None], W * e, As, -1.0 - b, 1.0 - b)
        if self.started:
            self.qp.update(*args, update_preconditioner=True)
            self.qp.solve()
            if self.qp.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED:
                return self.qp.results.x * s
        # cold: a warm start from a distant sample can end in a false infeasibility or the iteration cap
        self.qp = self._new()
        self.qp.init(*args)
        self.qp.solve()
        self.started = self.qp.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
        return self.qp.results.x * s if self.started else None


def torque_qp(G: np.ndarray, A: np.ndarray, b: np.ndarray, W: np.ndarray):
    """Torque-bounded distribution (one right-hand side: b (N, n), W (N, r)).
    Returns w (N, m) and a boolean (N,) array: True where no wrench keeps every
    |Gamma| <= Gamma_max."""
    w = torque_optimal(G, A, b[..., None], W[..., None])[..., 0]
    psi = np.einsum("nim,nm->ni", A, w) + b
    infeasible = np.zeros(len(G), dtype=bool)
    over = np.flatnonzero(np.abs(psi).max(axis=1) > 1.0)
    if not over.size:
        return w, infeasible
    qp = BoundedQP(G.shape[2], G.shape[1], A.shape[1])
    for k in over:
        x = qp.solve(G[k], A[k], b[k], W[k])
        ok = x is not None and np.abs(A[k] @ x + b[k]).max() <= 1.0 + 1e-9 \
            and np.abs(G[k] @ x - W[k]).max() <= 1e-9 * (1 + np.abs(W[k]).max())
        if ok:
            w[k] = x
            continue
        w[k], t = _peak_lp(G[k], A[k], b[k], W[k])       # the smallest peak, and whether it fits
        infeasible[k] = t > 1.0 + 1e-9
    return w, infeasible
