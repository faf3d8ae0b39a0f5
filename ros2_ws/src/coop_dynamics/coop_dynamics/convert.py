"""Conversions between ROS messages and the library's arrays (no node logic).

Trajectory checks live here too: they turn a ``JointTrajectory`` into arrays or
say precisely why they cannot.
"""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Wrench

from coop_msgs.msg import ArmDynamics, ClosedChainDynamics


class TrajectoryError(ValueError):
    """A trajectory message that cannot be used; the message says why."""


def duration_to_s(d) -> float:
    return d.sec + d.nanosec * 1e-9


def s_to_duration(t: float) -> Duration:
    sec = math.floor(t)
    ns = int(round((t - sec) * 1e9))
    if ns >= 1_000_000_000:
        sec, ns = sec + 1, ns - 1_000_000_000
    return Duration(sec=int(sec), nanosec=ns)


def stamp_key(stamp) -> tuple[int, int]:
    return (stamp.sec, stamp.nanosec)


def add_time(stamp, t: float) -> Time:
    total = stamp.sec * 1_000_000_000 + stamp.nanosec + int(round(t * 1e9))
    return Time(sec=total // 1_000_000_000, nanosec=total % 1_000_000_000)


def pose_array(p) -> np.ndarray:
    """A geometry_msgs/Pose as a 4x4 pose (its quaternion normalised)."""
    import pinocchio as pin
    q = p.orientation
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion(q.w, q.x, q.y, q.z).normalized().toRotationMatrix()
    T[:3, 3] = p.position.x, p.position.y, p.position.z
    return T


def trajectory_arrays(msg, joint_names: list[str]):
    """(t, Q, Qd, Qdd) arrays of a JointTrajectory for an arm whose model has
    ``joint_names``; raises TrajectoryError with the reason."""
    if list(msg.joint_names) != list(joint_names):
        raise TrajectoryError(f"joint names {list(msg.joint_names)} do not match the arm's {list(joint_names)}")
    pts = msg.points
    if len(pts) < 2:
        raise TrajectoryError(f"{len(pts)} point(s): at least 2 are needed")
    n = len(joint_names)
    for k, p in enumerate(pts):
        for field in ("positions", "velocities", "accelerations"):
            if len(getattr(p, field)) != n:
                raise TrajectoryError(f"point {k}: {len(getattr(p, field))} {field} for {n} joints "
                                      "(positions, velocities and accelerations are all required)")
    t = np.array([duration_to_s(p.time_from_start) for p in pts])
    Q = np.array([p.positions for p in pts], dtype=float)
    Qd = np.array([p.velocities for p in pts], dtype=float)
    Qdd = np.array([p.accelerations for p in pts], dtype=float)
    for name, arr in (("time_from_start", t), ("positions", Q), ("velocities", Qd), ("accelerations", Qdd)):
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            raise TrajectoryError(f"point {int(bad[0][0])}: non-finite {name}")
    dt = np.diff(t)
    if (dt <= 0).any():
        k = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise TrajectoryError(f"time_from_start not strictly increasing at point {k} "
                              f"({t[k - 1]:.6f} s then {t[k]:.6f} s)")
    return t, Q, Qd, Qdd


def wrenches(W: np.ndarray) -> list[Wrench]:
    """geometry_msgs/Wrench messages of (N, 6) wrenches (force N, torque N.m)."""
    out = []
    for w in W:
        m = Wrench()
        m.force.x, m.force.y, m.force.z = float(w[0]), float(w[1]), float(w[2])
        m.torque.x, m.torque.y, m.torque.z = float(w[3]), float(w[4]), float(w[5])
        out.append(m)
    return out


def dynamics_message(header, plan_id: str, scenario: str, chain, t: np.ndarray, dyn) -> ClosedChainDynamics:
    """A ClosedChainDynamics message of a computed ``ChainDynamics``."""
    msg = ClosedChainDynamics(header=header, plan_id=plan_id, scenario=scenario,
                              status=ClosedChainDynamics.STATUS_OK, distribution_rule=dyn.rule)
    msg.feasible = bool(dyn.feasible)
    msg.time_from_start = t.tolist()
    for a, (am, g) in enumerate(zip(chain.arms, chain.system.grasps)):
        lim = am.spec.limits("effort")
        arm = ArmDynamics(arm=am.spec.name, joint_names=am.spec.joint_names, grasp_type=g.type)
        arm.effort = dyn.tau[a].ravel().tolist()
        arm.effort_limit = lim.tolist()
        arm.peak_ratio = np.abs(dyn.ratio[a]).max(axis=0).tolist()
        arm.over_limit_samples = dyn.over_limit(a).astype(int).tolist()
        arm.wrench = wrenches(dyn.wrench[a])
        arm.wrench_manipulating = wrenches(dyn.manipulating[a])
        arm.wrench_internal = wrenches(dyn.internal[a])
        msg.arms.append(arm)
    msg.object_wrench = wrenches(dyn.object_wrench)
    msg.bearing_wrench = wrenches(dyn.bearing_wrench)
    msg.max_abs_effort_ratio = float(dyn.peak_ratio)
    msg.max_internal_force = float(dyn.max_internal_force)
    msg.max_closure_position_residual = float(dyn.closure_position.max())
    msg.max_closure_orientation_residual = float(dyn.closure_orientation.max())
    return msg


def effort_array(arm_msg) -> np.ndarray:
    """(N, n) efforts of an ArmDynamics message."""
    n = len(arm_msg.joint_names)
    return np.asarray(arm_msg.effort, dtype=float).reshape(-1, n)
