"""Kinematics of the object held by the arms (thesis 3.10-3.16, method.md sec. 2).

Object twist V = (v_C, w) and acceleration A = (a_C, wdot) are world-frame
6-vectors at the object's centre of mass C (m/s, rad/s; m/s^2, rad/s^2). A
grasp E_a at offset r_a = p_Ea - p_C moves with the tool twist
(v_C + w x r_a, w) and classical acceleration (a_C + wdot x r_a + w x (w x r_a), wdot);
a point grasp keeps only the linear part. The arms' tool Jacobians and drifts
are pinocchio's, in LOCAL_WORLD_ALIGNED at the tool point.
"""
from __future__ import annotations

import numpy as np

from .model import ArmTerms, Chain, arm_drift, arm_terms

SINGULAR_RCOND = 1e-6


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays (np.cross costs ~40 us of
    axis bookkeeping per call, which the planner's hot path feels)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


class SingularError(ValueError):
    """A configuration where an arm's tool Jacobian (on the rows its grasp
    fixes) loses rank: the arm cannot realise the grasp's motion there."""

    def __init__(self, arm: str, sample: int, rcond: float, detail: str = ""):
        super().__init__(f"arm {arm}, sample {sample}: singular configuration "
                         f"(tool Jacobian condition 1/{1 / max(rcond, 1e-300):.3g}){detail}")
        self.arm, self.sample, self.rcond = arm, sample, rcond


def rank_conditions(Jr: np.ndarray) -> np.ndarray:
    """Reciprocal condition numbers s_min / s_max (N,) of Jr (N, r, n), r <= n:
    2 x 2 in closed form (s^2 = (F +- root) / 2 with F the squared Frobenius
    norm and root = sqrt(F^2 - 4 det^2); the smaller as 2 det^2 / (F + root),
    free of cancellation; 4x cheaper than numpy's batched SVD, equal to it to
    1e-15), others by SVD."""
    if Jr.shape[1:] == (2, 2):
        a, b, c, d = Jr[:, 0, 0], Jr[:, 0, 1], Jr[:, 1, 0], Jr[:, 1, 1]
        F = a * a + b * b + c * c + d * d
        det2 = (a * d - b * c) ** 2
        big = F + np.sqrt(np.maximum(F * F - 4.0 * det2, 0.0))       # 2 s_max^2
        return np.sqrt(4.0 * det2 / np.maximum(big * big, 1e-300))  # s_min / s_max = 2 |det| / big
    s = np.linalg.svd(Jr, compute_uv=False)
    return s[:, Jr.shape[1] - 1] / np.maximum(s[:, 0], 1e-300)


def singular_samples(Jr: np.ndarray, floor: float = SINGULAR_RCOND) -> tuple[np.ndarray, np.ndarray]:
    """The samples (indices, ascending) where Jr (N, r, n) has a reciprocal
    condition number s_min / s_max not above floor, and those numbers
    (``rank_conditions``). Square Jacobians larger than 2 x 2 are first
    cleared by |det| / |J|_F^r, a lower bound of s_min / s_max (|det| =
    prod s <= s_min s_max^(r - 1), s_max <= |J|_F): only the samples it
    does not clear take the SVD (the determinant is 4-7x cheaper)."""
    N, r, n = Jr.shape
    if r != n or r <= 2:
        rcond = rank_conditions(Jr)
        bad = np.flatnonzero(~(rcond > floor))
        return bad, rcond[bad]
    F = np.einsum("nij,nij->n", Jr, Jr)
    open_ = np.flatnonzero(~(np.abs(np.linalg.det(Jr)) > floor * F ** (r / 2)))
    rcond = rank_conditions(Jr[open_])
    bad = ~(rcond > floor)
    return open_[bad], rcond[bad]


def check_rank(arm: str, Jr: np.ndarray) -> None:
    """Raise SingularError at the first sample where Jr (N, r, n) has a
    reciprocal condition number below SINGULAR_RCOND (or is not full row rank)."""
    r = Jr.shape[1]
    if Jr.shape[2] < r:
        raise SingularError(arm, 0, 0.0, f": {Jr.shape[2]} joints cannot realise {r} grasp constraints")
    bad, rcond = singular_samples(Jr)
    if bad.size:
        raise SingularError(arm, int(bad[0]), float(rcond[0]))


def object_motion(chain: Chain, terms: ArmTerms, Qd: np.ndarray, Qdd: np.ndarray):
    """Object pose X (N,4,4), twist V (N,6) and acceleration A (N,6) from the
    reference arm's terms (with drift) and joint rates."""
    ref = chain.ref
    T_O_E = chain.grasp_offsets[ref]
    VE = np.einsum("nij,nj->ni", terms.J, Qd)
    AE = np.einsum("nij,nj->ni", terms.J, Qdd) + terms.drift
    X = terms.pose @ np.linalg.inv(T_O_E)
    if chain.system.object_rotates:
        w, wd = VE[:, 3:], AE[:, 3:]
        r = X[:, :3, 3] - terms.pose[:, :3, 3]          # p_C - p_E
        v = VE[:, :3] + cross(w, r)
        a = AE[:, :3] + cross(wd, r) + cross(w, cross(w, r))
    else:                                                # point mass at the grasp point
        X = X.copy()
        X[:, :3, :3] = np.eye(3)
        X[:, :3, 3] = terms.pose[:, :3, 3] - T_O_E[:3, 3]
        w = wd = np.zeros_like(VE[:, 3:])
        v, a = VE[:, :3], AE[:, :3]
    return X, np.hstack([v, w]), np.hstack([a, wd])


def grasp_offsets_world(chain: Chain, X: np.ndarray) -> list[np.ndarray]:
    """r_a = p_Ea - p_C in the world frame, (N, 3) per arm."""
    return [np.einsum("nij,j->ni", X[:, :3, :3], T[:3, 3]) for T in chain.grasp_offsets]


def tool_motion(chain: Chain, X: np.ndarray, V: np.ndarray, A: np.ndarray):
    """Each arm's tool twist and classical acceleration (lists of (N, 6)) for
    an object motion (X, V, A)."""
    out = []
    v, w, a, wd = V[:, :3], V[:, 3:], A[:, :3], A[:, 3:]
    for r in grasp_offsets_world(chain, X):
        VE = np.hstack([v + cross(w, r), w])
        AE = np.hstack([a + cross(wd, r) + cross(w, cross(w, r)), wd])
        out.append((VE, AE))
    return out


def joint_rates(chain: Chain, Qs: list[np.ndarray], X: np.ndarray, V: np.ndarray, A: np.ndarray,
                geometry: list[ArmTerms] | None = None):
    """Joint velocities and accelerations of every arm (lists of (N, n_a))
    that realise the object motion (X, V, A) with joints Qs (held joints at
    rest: each arm's free joints match its grasp's rows one to one). Also
    returns the ArmTerms (pose, J, drift) at those rates. ``geometry``: the
    arms' ArmTerms (pose, J) at Qs when already known (rank checked).
    Raises SingularError."""
    Qd, Qdd, terms = [], [], []
    for a, (am, rows, Q, (VE, AE)) in enumerate(zip(chain.arms, chain.grasp_rows, Qs, tool_motion(chain, X, V, A))):
        free = np.flatnonzero(~am.spec.held)           # held joints do not move
        t0 = arm_terms(am, Q, dynamics=False) if geometry is None else geometry[a]
        Jr = t0.J[:, rows][:, :, free]
        if geometry is None:
            check_rank(am.spec.name, Jr)
        qd = np.zeros(Q.shape)
        qd[:, free] = np.linalg.solve(Jr, VE[:, rows, None])[..., 0]
        drift = arm_drift(am, np.ascontiguousarray(Q, dtype=float), qd)
        qdd = np.zeros(Q.shape)
        qdd[:, free] = np.linalg.solve(Jr, (AE - drift)[:, rows, None])[..., 0]
        Qd.append(qd)
        Qdd.append(qdd)
        terms.append(ArmTerms(t0.pose, t0.J, drift, None, None))
    return Qd, Qdd, terms
