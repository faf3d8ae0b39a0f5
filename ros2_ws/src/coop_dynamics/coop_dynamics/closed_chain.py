"""Closed-chain inverse dynamics over a whole trajectory, and the H/T^2 + G split.

Arm a (thesis 3.02): Gamma_a = M_a qdd_a + h_a(q_a, qd_a) + J_a^T w_a, where
tau0_a = M_a qdd_a + h_a is pinocchio's ``rnea`` of the free arm and w_a the
wrench the arm applies on the object at its grasp (world frame). The object's
required wrench about its centre of mass C (world frame) is
W_obj = (m (a_C - g), I_W wdot + w x I_W w). A load-distribution rule
(``load_distribution``) picks w with G w = W_obj. The object's motion is taken
from the reference arm (``Chain.ref``); the closure residual says how well the
other arm agrees.

With a linear rule, normalised torques split exactly into
psi = Gamma / Gamma_max = H / T^2 + G (method.md sec. 4) for a shape run in
normalised time: ``torque_split`` returns H and G directly.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import load_distribution as ld
from .closure import closure_residual
from .kinematics import check_rank, cross, object_motion
from .model import Chain, arm_terms, arm_torques


@dataclasses.dataclass
class ChainDynamics:
    """Closed-chain dynamics of N samples. Lists are per arm (system order).

    tau: (N, n_a) joint torques, N.m; ratio: tau / effort limit;
    wrench, manipulating, internal: (N, 6) wrench each arm applies on the object
    at its grasp point, world frame (force N, moment N.m; zero rows for
    components a grasp does not transmit), total = manipulating + internal;
    object_wrench: (N, 6) wrench the grasps apply on the object about C (the
    object's required wrench in the rows the model's grasps transmit: the
    grasp wrenches balance it exactly); bearing_wrench: (N, 6) the rest of the
    required wrench, which no grasp row carries (planar systems: force along
    z, moments about x and y, e.g. the weight when gravity is along the joint
    axes): the arms' joint bearings carry it, outside the model; zero for
    spatial systems;
    closure_position (m) / closure_orientation (rad): (N,) residuals;
    qp_infeasible: (N,) samples where no distribution meets the limits
    (torque_qp rule only; all False otherwise)."""
    rule: str
    tau: list[np.ndarray]
    ratio: list[np.ndarray]
    wrench: list[np.ndarray]
    manipulating: list[np.ndarray]
    internal: list[np.ndarray]
    object_wrench: np.ndarray
    bearing_wrench: np.ndarray
    closure_position: np.ndarray
    closure_orientation: np.ndarray
    qp_infeasible: np.ndarray

    @property
    def peak_ratio(self) -> float:
        """Largest |Gamma| / Gamma_max over arms, joints and samples."""
        return max(float(np.abs(r).max()) for r in self.ratio)

    @property
    def feasible(self) -> bool:
        return self.peak_ratio <= 1.0 + 1e-9

    @property
    def max_internal_force(self) -> float:
        return max(float(np.linalg.norm(w[:, :3], axis=1).max()) for w in self.internal)

    def over_limit(self, arm: int) -> np.ndarray:
        """Indices of samples where a joint of ``arm`` exceeds its torque limit."""
        return np.flatnonzero(np.abs(self.ratio[arm]).max(axis=1) > 1.0 + 1e-9)


def object_wrench(chain: Chain, X: np.ndarray, V: np.ndarray, A: np.ndarray,
                  gravity: np.ndarray | None = None) -> np.ndarray:
    """Wrench (N, 6) the contacts must apply on the object about C, world frame.
    gravity: world vector (m/s^2); the system's when None."""
    obj = chain.system.object
    g = chain.system.gravity if gravity is None else gravity
    R = X[:, :3, :3]
    I_W = R @ obj.inertia @ np.transpose(R, (0, 2, 1))
    w, wd = V[:, 3:], A[:, 3:]
    F = obj.mass * (A[:, :3] - g)
    M = np.einsum("nij,nj->ni", I_W, wd) + cross(w, np.einsum("nij,nj->ni", I_W, w))
    return np.hstack([F, M])


def _blocks(chain: Chain, J: list[np.ndarray]) -> np.ndarray:
    """A = blockdiag(N_a J_a[rows]^T): (N, n_total, m)."""
    N = len(J[0])
    n_tot = sum(am.n for am in chain.arms)
    m = sum(len(r) for r in chain.grasp_rows)
    A = np.zeros((N, n_tot, m))
    i = c = 0
    for am, rows, Ja in zip(chain.arms, chain.grasp_rows, J):
        n, k = am.n, len(rows)
        A[:, i:i + n, c:c + k] = np.transpose(Ja[:, rows, :], (0, 2, 1)) / am.spec.limits("effort")[None, :, None]
        i, c = i + n, c + k
    return A


def _distribute(chain, rule, X, G, A, b, W, split: bool = True):
    """Wrenches (N, m, k) for normalised free-arm torques b (N, n, k) and
    object wrenches W (N, r, k), with the grasp matrix G and the blocks A
    (``_blocks``) at the poses X; also the manipulating part (None unless
    ``split`` or the rule needs it) and QP flags."""
    manip = ld.min_norm(G, W, ld.wrench_weights(chain, X)) if split or rule == "min_norm" else None
    infeasible = np.zeros(len(X), dtype=bool)
    if rule == "torque_optimal":
        w = ld.torque_optimal(G, A, b, W)
    elif rule == "min_norm":
        w = manip
    elif rule == "torque_qp":
        w1, infeasible = ld.torque_qp(G, A, b[..., 0], W[..., 0])
        w = w1[..., None]
    else:
        raise ValueError(f"unknown load-distribution rule {rule!r}; rules: {', '.join(ld.RULES)}")
    return w, manip, infeasible


def _split(chain: Chain, v: np.ndarray) -> list[np.ndarray]:
    """Split stacked grasp components (N, m, ...) into per-arm 6D arrays."""
    out, c = [], 0
    for rows in chain.grasp_rows:
        full = np.zeros((v.shape[0], 6) + v.shape[2:])
        full[:, rows] = v[:, c:c + len(rows)]
        out.append(full)
        c += len(rows)
    return out


def inverse_dynamics(chain: Chain, Qs, Qds, Qdds, rule: str = "torque_optimal") -> ChainDynamics:
    """Closed-chain inverse dynamics of both arms' joint trajectories
    (lists of (N, n_a) arrays: rad, rad/s, rad/s^2). Raises SingularError
    (which arm, which sample) where an arm cannot realise its grasp."""
    terms = [arm_terms(am, Q, Qd, Qdd) for am, Q, Qd, Qdd in zip(chain.arms, Qs, Qds, Qdds)]
    for am, rows, t in zip(chain.arms, chain.grasp_rows, terms):
        check_rank(am.spec.name, t.J[:, rows, :])
    pos, rot = closure_residual(chain, [t.pose for t in terms])
    ref = chain.ref
    X, V, A = object_motion(chain, terms[ref], Qds[ref], Qdds[ref])
    Wfull = object_wrench(chain, X, V, A)
    Wgrasp = np.zeros_like(Wfull)
    Wgrasp[:, chain.object_rows] = Wfull[:, chain.object_rows]
    W = Wfull[:, chain.object_rows, None]
    limits = [am.spec.limits("effort") for am in chain.arms]
    b = np.concatenate([t.tau / lim for t, lim in zip(terms, limits)], axis=1)[..., None]
    G, Ablk = ld.grasp_matrix(chain, X), _blocks(chain, [t.J for t in terms])
    w, manip, infeasible = _distribute(chain, rule, X, G, Ablk, b, W)
    psi = (np.einsum("nim,nmk->nik", Ablk, w) + b)[..., 0]
    ratio, tau, i = [], [], 0
    for am, lim in zip(chain.arms, limits):
        ratio.append(psi[:, i:i + am.n])
        tau.append(psi[:, i:i + am.n] * lim)
        i += am.n
    wrench = [x[..., 0] for x in _split(chain, w)]
    manipulating = [x[..., 0] for x in _split(chain, manip)]
    internal = [a - b_ for a, b_ in zip(wrench, manipulating)]
    return ChainDynamics(rule, tau, ratio, wrench, manipulating, internal, Wgrasp, Wfull - Wgrasp, pos, rot,
                         infeasible)


def torque_split(chain: Chain, Qs, Qps, Qpps, terms, X, Vp, Ap, rule: str = "torque_optimal",
                 internal: np.ndarray | None = None):
    """H, G (N, n_total): normalised torques psi = H / T^2 + G of a shape in
    normalised time (primes: d/dlambda; Vp, Ap: object twist and acceleration
    at T = 1). ``terms``: the arms' ArmTerms at (Q, Q') (pose, J). Only linear
    rules split. With ``internal`` (internal wrench directions N0 at the
    path's start) also E, their torques (``internal_torques``), from the same
    grasp matrix."""
    if rule not in ld.LINEAR_RULES:
        raise ValueError(f"rule {rule!r} is not linear: no H/T^2 + G split (use {' or '.join(ld.LINEAR_RULES)})")
    tau_h, tau_g = [], []
    for am, Q, Qp, Qpp in zip(chain.arms, Qs, Qps, Qpps):
        tau, grav = arm_torques(am, Q, Qp, Qpp)
        lim = am.spec.limits("effort")
        tau_h.append((tau - grav) / lim)
        tau_g.append(grav / lim)
    b = np.stack([np.concatenate(tau_h, axis=1), np.concatenate(tau_g, axis=1)], axis=2)
    zero = np.zeros(3)
    W = np.stack([object_wrench(chain, X, Vp, Ap, gravity=zero)[:, chain.object_rows],
                  object_wrench(chain, X, np.zeros_like(Vp), np.zeros_like(Ap))[:, chain.object_rows]],
                 axis=2)
    G, Ablk = ld.grasp_matrix(chain, X), _blocks(chain, [t.J for t in terms])
    w, _, _ = _distribute(chain, rule, X, G, Ablk, b, W, split=False)
    psi = np.einsum("nim,nmk->nik", Ablk, w) + b
    if internal is None:
        return psi[..., 0], psi[..., 1]
    return psi[..., 0], psi[..., 1], _internal_torques(chain, X, G, Ablk, internal)


def internal_torques(chain: Chain, X: np.ndarray, J: list[np.ndarray], N0: np.ndarray) -> np.ndarray:
    """E (N, n_total, n_int): the normalised torques Gamma / Gamma_max that a
    unit of each internal wrench direction N0 (``ld.internal_directions``,
    at the path's start) costs at the poses X (N, 4, 4) with the arms' grasp
    Jacobians J (list of (N, 6, n_a)). Squeezing by nu changes psi by E nu and
    nothing in the object's motion."""
    return _internal_torques(chain, X, ld.grasp_matrix(chain, X), _blocks(chain, J), N0)


def _internal_torques(chain: Chain, X, G, A, N0) -> np.ndarray:
    Nk = ld.internal_basis(G, ld.wrench_weights(chain, X), N0)
    return np.einsum("nim,nmk->nik", A, Nk)


def start_internal_directions(chain: Chain, X0: np.ndarray) -> np.ndarray:
    """``ld.internal_directions`` of the grasp matrix at pose X0 (4, 4)."""
    return ld.internal_directions(ld.grasp_matrix(chain, X0[None])[0], ld.wrench_weights(chain, X0[None]))
