"""What the scene draws, as plain arrays (no ROS): the arms' joint origins
and tool points (world frame, m) from pinocchio's forward kinematics of the
suite's own models, and the object's pose the reference arm's joints imply."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from coop_dynamics.closure import object_pose
from coop_dynamics.model import Chain, tool_pose


def arm_points(am, q: np.ndarray) -> np.ndarray:
    """(n + 1, 3): the origins of an arm's joints, base to tip, then its tool point (m, world frame)."""
    pin.framesForwardKinematics(am.model, am.data, np.asarray(q, dtype=float))
    pts = [am.data.oMi[j].translation.copy() for j in range(1, am.model.njoints)]
    pts.append(am.data.oMf[am.tool].translation.copy())
    return np.array(pts)


def object_of(chain: Chain, Q: list[np.ndarray]) -> np.ndarray:
    """Object pose (4x4) the reference arm's joints put it at (orientation
    identity where the object's rotation is free)."""
    ref = chain.ref
    return object_pose(chain, ref, tool_pose(chain.arms[ref], np.asarray(Q[ref])))


def link_radius(chain: Chain) -> float:
    """m: the drawn links' radius, 3 % of the longest arm's reach (at least 1 cm)."""
    return max(0.01, 0.03 * max(am.reach for am in chain.arms))
