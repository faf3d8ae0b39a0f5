"""Closure of the chain: inverse kinematics of each arm for an object pose,
the object pose an arm implies, and the closure residual.

Closure (thesis 3.05-3.07, planar 4.10-4.12): FK_a(q_a) = T_W_O T_O_Ea for every
arm. Planar 2-joint arms with a point grasp and 3-joint arms with a rigid grasp
have closed forms (thesis 4.13-4.21) with two elbow branches (+1 / -1: the sign
of the angle between the last segment and the previous link). Along a path the
branch is kept fixed and the angles are unwrapped, so each joint is continuous.
"""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dgesv as _gesv

from .model import ROWS, ArmModel, Chain, tool_pose


class IKError(ValueError):
    """An object pose that an arm cannot reach or hold within its joint limits.
    ``arm``, ``sample`` (index, or None) and ``kind`` ('unreachable',
    'joint_limit' or 'branch')."""

    def __init__(self, arm: str, sample, kind: str, reason: str):
        where = f"arm {arm}" + (f", sample {sample}" if sample is not None else "")
        super().__init__(f"{where}: {reason}")
        self.arm, self.sample, self.kind = arm, sample, kind


def _yaw(T: np.ndarray) -> np.ndarray:
    return np.arctan2(T[..., 1, 0], T[..., 0, 0])


def _two_link(arm: str, px, py, a1: float, a2: float, delta: float, branch: int):
    """Planar 2-link IK of a point (px, py) in the base frame: first link a1
    along x, last segment of length a2 at angle delta to its link. Returns
    (q1, q2) arrays."""
    c = (px * px + py * py - a1 * a1 - a2 * a2) / (2.0 * a1 * a2)
    bad = np.flatnonzero(np.abs(c) > 1.0 + 1e-12)
    if bad.size:
        k = int(bad[0])
        r = math.hypot(px[k], py[k])
        raise IKError(arm, k, "unreachable",
                      f"tool point at distance {r:.4f} m from the base, reach is "
                      f"[{abs(a1 - a2):.4f}, {a1 + a2:.4f}] m")
    th2 = branch * np.arccos(np.clip(c, -1.0, 1.0))
    q1 = np.arctan2(py, px) - np.arctan2(a2 * np.sin(th2), a1 + a2 * np.cos(th2))
    return q1, th2 - delta


def fit_range(am: ArmModel, Q: np.ndarray, sample_offset: int = 0) -> np.ndarray:
    """Unwrap each joint along the samples, shift it by a multiple of 2 pi into
    its position range if that is possible, and check the range."""
    return fit_ranges([am], Q, sample_offset)


def fit_ranges(arms: list[ArmModel], Q: np.ndarray, sample_offset: int = 0, lo: np.ndarray | None = None,
               hi: np.ndarray | None = None) -> np.ndarray:
    """``fit_range`` of every arm's columns of the stacked joints Q
    (N, n_total; arms in order) at once; lo, hi: their ranges stacked
    (computed when not given). Raises IKError naming the arm and joint."""
    if lo is None:
        lo = np.concatenate([am.spec.limits("lower") for am in arms])
        hi = np.concatenate([am.spec.limits("upper") for am in arms])
    Q = unwrap(Q)
    inside = (Q[0] >= lo) & (Q[0] <= hi)
    if not inside.all():         # shift a joint only where that brings it into range (an in-range start stays)
        shift = np.round((0.5 * (lo + hi) - Q[0]) / (2 * math.pi)) * 2 * math.pi
        Q = Q + np.where(inside, 0.0, shift)
    tol = 1e-9
    bad = (Q < lo - tol) | (Q > hi + tol)
    if bad.any():
        k, j = np.argwhere(bad)[0]
        starts = np.cumsum([0] + [am.n for am in arms])          # each arm's first column
        a = int(np.searchsorted(starts, j, side="right")) - 1
        am, col = arms[a], j - int(starts[a])
        raise IKError(am.spec.name, int(k) + sample_offset, "joint_limit",
                      f"joint {am.spec.joints[col].name} needs {Q[k, j]:.4f} rad, its range is "
                      f"[{lo[j]:.4f}, {hi[j]:.4f}] rad")
    return Q


def unwrap(Q: np.ndarray) -> np.ndarray:
    """Q (N, n) with each column's jumps of more than pi between consecutive
    rows taken out by whole turns (numpy's unwrap, its corrections exact
    multiples of 2 pi; a copy only where some column wraps)."""
    turns = np.round(np.diff(Q, axis=0) / (2 * math.pi))
    if not turns.any():
        return Q
    out = np.array(Q, dtype=float)
    out[1:] -= 2 * math.pi * np.cumsum(turns, axis=0)
    return out


def ik_arm(am: ArmModel, grasp_type: str, T_W_E: np.ndarray, branch: int = 1) -> np.ndarray:
    """Joint angles (N, n) that put the tool at T_W_E (N, 4, 4), closed form
    for planar 2-joint/point and 3-joint/rigid arms."""
    T_W_E = np.asarray(T_W_E, dtype=float).reshape(-1, 4, 4)
    spec = am.spec
    T_B_E = np.linalg.inv(spec.base) @ T_W_E
    tool = spec.tool
    L = [l.length for l in spec.links]
    tx, ty, tyaw = tool[0, 3], tool[1, 3], math.atan2(tool[1, 0], tool[0, 0])
    if grasp_type == "point" and spec.n == 2:
        a2, delta = math.hypot(L[1] + tx, ty), math.atan2(ty, L[1] + tx)
        q1, q2 = _two_link(spec.name, T_B_E[:, 0, 3], T_B_E[:, 1, 3], L[0], a2, delta, branch)
        Q = np.stack([q1, q2], axis=1)
    elif grasp_type == "rigid" and spec.n == 3:
        phi3 = _yaw(T_B_E) - tyaw
        ox = L[2] + tx
        wx = T_B_E[:, 0, 3] - (np.cos(phi3) * ox - np.sin(phi3) * ty)
        wy = T_B_E[:, 1, 3] - (np.sin(phi3) * ox + np.cos(phi3) * ty)
        q1, q2 = _two_link(spec.name, wx, wy, L[0], L[1], 0.0, branch)
        Q = np.stack([q1, q2, phi3 - q1 - q2], axis=1)
    else:
        raise IKError(spec.name, None, "unsupported",
                      f"no IK for a planar {spec.n}-joint arm with a {grasp_type} grasp "
                      "(supported: 2 joints/point, 3 joints/rigid)")
    return fit_range(am, Q)


def branch_of(am: ArmModel, q: np.ndarray) -> int:
    """Elbow branch (+1/-1) of a joint vector of a planar 2- or 3-joint arm."""
    spec = am.spec
    if spec.n == 2:
        tool = spec.tool
        th2 = q[1] + math.atan2(tool[1, 3], spec.links[1].length + tool[0, 3])
    else:
        th2 = q[1]
    s = math.sin(th2)
    return 1 if s >= 0 else -1


def tool_targets(chain: Chain, X: np.ndarray) -> list[np.ndarray]:
    """Tool pose T_W_Ea = X T_O_Ea of every arm for object poses X (N, 4, 4)."""
    return [X @ T for T in chain.grasp_offsets]


def solve_ik(chain: Chain, X: np.ndarray, branches: list[int], near=None) -> list[np.ndarray]:
    """Both arms' joints (list of (N, n_a)) holding the object at poses X:
    closed forms for planar arms (one elbow branch each), numeric IK from
    the arm's posture and continuous along X for URDF arms (``ik_numeric``).
    ``near``: (joints, ArmTerms) per arm of a slightly different X on the
    same samples: URDF arms then take one Newton step from them
    (``ik_step``), which is all a derivative probe needs."""
    targets = tool_targets(chain, X)
    out = []
    for a, (am, g, T, b) in enumerate(zip(chain.arms, chain.system.grasps, targets, branches)):
        if not am.spec.spatial:
            out.append(ik_arm(am, g.type, T, b))
        elif near is not None:
            out.append(ik_step(am, g.type, T, near[0][a], near[1][a].pose, near[1][a].J))
        else:
            out.append(ik_numeric(am, g.type, T, np.array(am.spec.posture), planar=False))
    return out


def ik_step(am: ArmModel, grasp_type: str, T_W_E: np.ndarray, Q: np.ndarray, pose: np.ndarray,
            J: np.ndarray) -> np.ndarray:
    """One Gauss-Newton step per sample (N, n) towards tool poses T_W_E from
    joints Q whose tool poses (N, 4, 4) and LOCAL_WORLD_ALIGNED Jacobians
    (N, 6, n) are known: for targets within h of the poses the result is
    within O(h^2) of the exact IK (a spatial arm's free joints square with
    its grasp's rows). Held joints stay."""
    rows = ROWS[(False, grasp_type)]
    free = np.flatnonzero(~am.spec.held)
    R = pose[:, :3, :3]
    if grasp_type == "rigid":
        e = np.array([pin.log6(pin.SE3(P[:3, :3], P[:3, 3]).actInv(pin.SE3(T[:3, :3], T[:3, 3]))).vector
                      for P, T in zip(pose, T_W_E)])
        Rt = np.transpose(R, (0, 2, 1))                    # LOCAL = blockdiag(R^T, R^T) LWA
        Jl = np.concatenate([Rt @ J[:, :3], Rt @ J[:, 3:]], axis=1)
    else:
        e = T_W_E[:, :3, 3] - pose[:, :3, 3]
        Jl = J[:, :3]
    out = np.array(Q, dtype=float)
    out[:, free] += np.linalg.solve(Jl[:, rows][:, :, free], e[:, rows, None])[..., 0]
    return out


def object_pose(chain: Chain, arm: int, T_W_E: np.ndarray, yaw: float | None = None) -> np.ndarray:
    """Object pose X (4x4) implied by arm's tool pose T_W_E. For a point grasp
    the tool's orientation says nothing: ``yaw`` gives the object's (planar)."""
    T_O_E = chain.grasp_offsets[arm]
    if chain.system.grasps[arm].type == "rigid":
        return T_W_E @ np.linalg.inv(T_O_E)
    X = np.eye(4)
    if yaw is not None:
        c, s = math.cos(yaw), math.sin(yaw)
        X[:2, :2] = [[c, -s], [s, c]]
    X[:3, 3] = T_W_E[:3, 3] - X[:3, :3] @ T_O_E[:3, 3]
    return X


def rotation_angle(R: np.ndarray) -> np.ndarray:
    """Angle (rad) of rotation matrices (..., 3, 3), accurate near zero."""
    vee = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                    R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    return np.arctan2(0.5 * np.linalg.norm(vee, axis=-1),
                      0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0))


def closure_residual(chain: Chain, tool_poses: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Per-sample closure residual from the arms' tool poses (list of (N,4,4)):
    the gap between each arm's tool and where the reference arm's view of the
    object puts it; position (m) and, for rigid grasps, orientation (rad)."""
    ref = chain.ref
    T_ref = tool_poses[ref]
    X = T_ref @ np.linalg.inv(chain.grasp_offsets[ref])
    if not chain.system.object_rotates:
        X = X.copy()
        X[:, :3, :3] = np.eye(3)
        X[:, :3, 3] = T_ref[:, :3, 3] - chain.grasp_offsets[ref][:3, 3]
    pos = np.zeros(len(X))
    rot = np.zeros(len(X))
    for a, T in enumerate(tool_poses):
        if a == ref:
            continue
        P = X @ chain.grasp_offsets[a]
        pos = np.maximum(pos, np.linalg.norm(P[:, :3, 3] - T[:, :3, 3], axis=1))
        if chain.system.grasps[a].type == "rigid":
            Rrel = np.einsum("nji,njk->nik", P[:, :3, :3], T[:, :3, :3])
            rot = np.maximum(rot, rotation_angle(Rrel))
    return pos, rot


def endpoint_pose(chain: Chain, endpoint) -> np.ndarray:
    """Object pose (4x4) of a scenario endpoint (``system.Endpoint``)."""
    if endpoint.pose is not None:
        return np.array(endpoint.pose)
    a = chain.system.arm_names.index(endpoint.arm)
    return object_pose(chain, a, tool_pose(chain.arms[a], np.array(endpoint.q)), endpoint.yaw)


def scenario_branches(chain: Chain, scenario) -> list[int]:
    """Elbow branch of each arm: the scenario's ``branches``, else the branch
    of the start joints where the start is given by joints, else +1 (0 for
    URDF arms, whose branch is the one their posture leads to)."""
    out = []
    for am in chain.arms:
        name = am.spec.name
        if am.spec.spatial:
            out.append(0)                # URDF arms: the posture picks the branch
        elif name in scenario.branches:
            out.append(int(scenario.branches[name]))
        elif scenario.start.arm == name:
            out.append(branch_of(am, np.array(scenario.start.q)))
        else:
            out.append(1)
    return out


MAX_STEP = 0.5     # rad: the most a joint of a continuous IK path moves between consecutive samples


def _newton_step(J: np.ndarray, e: np.ndarray) -> np.ndarray | None:
    """J^-1 e for a square Jacobian by LAPACK's gesv (numpy's solve costs
    5x more per call on these 6x6 systems); None where J is singular."""
    _, _, x, info = _gesv(J, e)
    return x if info == 0 else None


def ik_numeric(am: ArmModel, grasp_type: str, T_W_E: np.ndarray, q0: np.ndarray, planar: bool = True,
               tol: float = 1e-12, max_iter: int = 100, max_step: float = MAX_STEP) -> np.ndarray:
    """Joint angles (N, n) putting the tool at T_W_E (N, 4, 4) for any arm, by
    damped least squares on pinocchio's kinematics. Along a path each sample
    starts from the previous solutions (linear extrapolation; q0 for the
    first), so the solution follows one branch continuously. Held joints
    (``Arm.hold``) stay at q0's values: the arm's stated redundancy resolution. Steps are projected onto the joint
    ranges, so a solution inside them is found where one exists near the
    start. A rigid grasp matches the full pose
    (pinocchio log6, LOCAL frame), a point grasp the tool point's position.
    Raises IKError 'unreachable' when a sample does not converge, 'branch'
    when consecutive samples' joints jump by more than ``max_step`` rad (the
    path needs a branch switch or crosses a singularity)."""
    m, d, fid = am.model, am.data, am.tool
    rows = ROWS[(planar, grasp_type)]
    free = np.flatnonzero(~am.spec.held) if am.spec.hold else np.arange(am.n)
    T_W_E = np.asarray(T_W_E, dtype=float).reshape(-1, 4, 4)
    N = len(T_W_E)
    Q = np.empty((N, am.n))
    q0 = np.array(q0, dtype=float)
    eye = np.eye(len(rows))
    lo, hi = am.spec.limits("lower"), am.spec.limits("upper")
    reach = am.reach
    with np.errstate(over="ignore", invalid="ignore"):      # absurd targets are just far
        dist = np.linalg.norm(T_W_E[:, :3, 3] - am.spec.base[:3, 3], axis=1)
    bad = np.flatnonzero(~(dist <= reach))           # NaN too
    if bad.size:
        k = int(bad[0])
        raise IKError(am.spec.name, k, "unreachable", f"tool point at distance {dist[k]:.4g} m from the "
                      f"arm's base, beyond its reach (at most {reach:.4f} m)")
    frame = pin.ReferenceFrame.LOCAL if grasp_type == "rigid" else pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    block = np.ix_(rows, free)
    square = len(rows) == len(free)
    for k, T in enumerate(T_W_E):
        if k == 0:
            q = q0.copy()
        elif k == 1:
            q = Q[0].copy()
        else:
            q = 2.0 * Q[k - 1] - Q[k - 2]
        target = pin.SE3(T[:3, :3], T[:3, 3])
        err = np.inf
        for _ in range(max_iter):
            pin.forwardKinematics(m, d, q)
            M = pin.updateFramePlacement(m, d, fid)
            if grasp_type == "rigid":
                e = pin.log6(M.actInv(target)).vector[rows]
            else:
                e = (target.translation - M.translation)[rows]
            err = math.sqrt(e @ e)
            if err < tol:
                break
            J = pin.computeFrameJacobian(m, d, q, fid, frame)[block]
            step = _newton_step(J, e) if err < 1e-3 and square else None     # close: plain Newton
            if step is None:
                lam2 = 1e-12 + min(err, 1.0) * 1e-4          # far (or singular): damped least squares
                step = J.T @ np.linalg.solve(J @ J.T + lam2 * eye, e)
            q[free] += step
            np.minimum(np.maximum(q, lo, out=q), hi, out=q)  # projected steps: stay within the ranges
        if not err < tol:
            raise IKError(am.spec.name, k, "unreachable",
                          f"numeric IK did not converge (residual {err:.3g} after {max_iter} iterations): "
                          "the pose is out of reach or needs a branch switch")
        if k > 0 and np.abs(q - Q[k - 1]).max() > max_step:
            j = int(np.argmax(np.abs(q - Q[k - 1])))
            raise IKError(am.spec.name, k, "branch",
                          f"joint {am.spec.joints[j].name} jumps {abs(q[j] - Q[k - 1, j]):.3f} rad between "
                          f"samples {k - 1} and {k}: the path needs a branch switch (or crosses a "
                          "singularity) that the arm cannot make continuously")
        Q[k] = q
    return fit_range(am, Q)
