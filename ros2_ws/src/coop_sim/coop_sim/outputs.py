"""The simulation's state messages, filled in place (ROS layer).

At 250 Hz, building a state's messages anew (a JointState from lists, a
PoseStamped, a WrenchStamped per arm, their headers) cost the simulation
node more than stepping the physics: rclpy's message constructors and
field setters check every value in Python. ``StateMessages`` keeps one
message of each and sets only what changes: the stamp, the arrays (as
``array.array('d')``, which rclpy's setters take without a per-element
check) and the scalars. rclpy serialises a message when it is published,
so refilling it afterwards is safe.
"""
from __future__ import annotations

import array

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState

from coop_planner.messages import unit_quaternion


def _doubles(x: np.ndarray) -> array.array:
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(x, dtype=float).tobytes())
    return out


class StateMessages:
    """One state's messages: joint states of ``joint_names``, the object's
    pose and ``arms`` grasp wrenches, all in ``frame_id``."""

    def __init__(self, joint_names: list[str], arms: int, frame_id: str = "world"):
        self.joints = JointState(name=list(joint_names))
        self.pose = PoseStamped()
        self.wrenches = [WrenchStamped() for _ in range(arms)]
        for m in (self.joints, self.pose, *self.wrenches):
            m.header.frame_id = frame_id

    def fill(self, stamp, q: np.ndarray, qd: np.ndarray, effort: np.ndarray, X: np.ndarray,
             wrenches: list[np.ndarray]) -> None:
        """Set every message to one state: ``stamp`` (builtin_interfaces/Time),
        joints q (rad), qd (rad/s), effort (N.m), the object's pose X (4x4,
        world) and per arm the grasp wrench (6,: N, N.m, world)."""
        j = self.joints
        j.header.stamp, j.position, j.velocity, j.effort = stamp, _doubles(q), _doubles(qd), _doubles(effort)
        p = self.pose
        p.header.stamp = stamp
        p.pose.position.x, p.pose.position.y, p.pose.position.z = (float(v) for v in X[:3, 3])
        o = p.pose.orientation
        o.x, o.y, o.z, o.w = unit_quaternion(X[:3, :3])
        for m, wr in zip(self.wrenches, wrenches):
            m.header.stamp = stamp
            f, t = m.wrench.force, m.wrench.torque
            f.x, f.y, f.z, t.x, t.y, t.z = (float(v) for v in wr)
