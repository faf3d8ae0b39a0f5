"""Plan from where the arms are: the object's start pose from measured joints.

The arms' measured state (per joint: position rad, velocity rad/s, age s)
must name every joint of both arms, be fresh, be at rest (a moving start is
out of scope: the planner plans from rest), and the two arms must hold one
object: the object pose that the reference arm's joints imply must put the
other arm's tool where its joints put it (the closure gap, m / rad). Pure
functions (no rclpy); each failure is a PlanningError with its code.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from coop_dynamics.closure import closure_residual, object_pose
from coop_dynamics.model import tool_pose

from .problem import PlanningError


@dataclasses.dataclass(frozen=True)
class StartTolerances:
    """max_age: s, oldest joint reading accepted; velocity: rad/s, largest
    |velocity| counted as rest; closure: m and rad, largest gap between the
    arms' views of the object; joints: rad, largest difference between the
    measured joints and the plan's first point: beyond it the arm is on
    another IK branch; within it the difference is the arms' closure
    mismatch (at most ``closure`` at the tools: real arms and the simulated
    ones, whose grasps are slightly compliant, never close the chain
    exactly), which the controllers take up at the start."""
    max_age: float = 0.5
    velocity: float = 0.01
    closure: float = 1e-3
    joints: float = 0.01


def measured_joints(chain, state: dict, tol: StartTolerances) -> list[np.ndarray]:
    """Per arm (system order) the measured joint positions. ``state``: joint
    name -> (position, velocity, age). Raises START_STATE_MISSING,
    STALE_STATE or START_MOVING."""
    names = [n for am in chain.arms for n in am.spec.joint_names]
    missing = [n for n in names if n not in state]
    if missing:
        raise PlanningError("START_STATE_MISSING", f"no joint state received for {', '.join(missing)} "
                            f"(of {len(names)} joints of {', '.join(chain.system.arm_names)}); publish "
                            "sensor_msgs/JointState with every joint, merged or one message per arm")
    age = max(state[n][2] for n in names)
    if age > tol.max_age:
        oldest = max(names, key=lambda n: state[n][2])
        raise PlanningError("STALE_STATE", f"the joint state of {oldest} is {age:.3f} s old; accepted: at "
                            f"most {tol.max_age:g} s (parameter max_state_age)")
    moving = {n: state[n][1] for n in names if abs(state[n][1]) > tol.velocity}
    if moving:
        worst = max(moving, key=lambda n: abs(moving[n]))
        raise PlanningError("START_MOVING", f"the arms are moving ({worst}: {moving[worst]:.4g} rad/s; "
                            f"{len(moving)} joints above {tol.velocity:g} rad/s): plans start from rest, a "
                            "moving start is out of scope; request again once the arms are still")
    return [np.array([state[n][0] for n in am.spec.joint_names], dtype=float) for am in chain.arms]


def start_pose(chain, q: list[np.ndarray], tol: StartTolerances) -> np.ndarray:
    """The object's pose (4x4, world) that the arms' joints ``q`` hold.
    Raises START_STATE_INCONSISTENT when the arms disagree."""
    tools = [tool_pose(am, qa) for am, qa in zip(chain.arms, q)]
    pos, rot = closure_residual(chain, [T[None] for T in tools])
    gap_p, gap_r = float(pos.max()), float(rot.max())
    if gap_p > tol.closure or gap_r > tol.closure:
        raise PlanningError("START_STATE_INCONSISTENT", f"the arms do not hold one object: closure gap "
                            f"{gap_p:.4g} m / {gap_r:.4g} rad between their tools and the object the "
                            f"{chain.system.arm_names[chain.ref]} arm's joints imply; accepted: at most "
                            f"{tol.closure:g} m / rad (parameter start_closure_tolerance)")
    ref = chain.ref
    yaw = None
    if chain.system.grasps[ref].type != "rigid":
        rigid = [a for a, g in enumerate(chain.system.grasps) if g.type == "rigid"]
        if rigid:                        # the object's yaw from the arm that holds it rigidly
            X = object_pose(chain, rigid[0], tools[rigid[0]])
            yaw = float(np.arctan2(X[1, 0], X[0, 0]))
    return object_pose(chain, ref, tools[ref], yaw)


def check_plan_start(chain, q: list[np.ndarray], plan_start: list[np.ndarray], tol: StartTolerances) -> None:
    """The plan's first point must be the measured joints (the scenario's IK
    branch may be another one). Raises START_STATE_INCONSISTENT."""
    for am, qa, pa in zip(chain.arms, q, plan_start):
        d = np.abs(np.asarray(pa) - qa)
        if d.max() > tol.joints:
            j = int(np.argmax(d))
            raise PlanningError("START_STATE_INCONSISTENT", f"arm {am.spec.name}'s joints are on another IK "
                                f"branch than the scenario plans with ({am.spec.joint_names[j]}: measured "
                                f"{qa[j]:.6g}, plan {pa[j]:.6g} rad); move the arm to the scenario's branch "
                                "or plan with its branches")
