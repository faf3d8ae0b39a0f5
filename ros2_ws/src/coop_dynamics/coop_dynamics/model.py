"""Pinocchio models of the arms, and their per-sample terms over a trajectory.

One ``pin.Model`` per arm, rooted at the world (the base placement is the first
joint's placement), with a tool frame ``<arm>_tool``. Planar arms are chains of
revolute-z joints whose links lie along the x axis of their joint frame.

``arm_terms`` is the batched hot path: for N samples it returns the tool poses,
the tool Jacobians and acceleration drifts in LOCAL_WORLD_ALIGNED (linear
first, then angular; origin at the tool point, axes of the world), and the
inverse-dynamics torques of the free arm. Every quantity is SI, world frame.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from .system import Arm

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclasses.dataclass
class ArmModel:
    """An arm's pinocchio model and data, and its tool frame id."""
    spec: Arm
    model: pin.Model
    data: pin.Data
    tool: int

    @property
    def n(self) -> int:
        return self.model.nv

    @property
    def reach(self) -> float:
        """An upper bound (m) of the distance from the base to the tool point:
        the sum of the joint-to-joint offsets from the base and the tool's
        (planar arms: the sum of the links, the last one with the tool)."""
        m = self.model
        first = np.linalg.inv(self.spec.base) @ m.jointPlacements[1].homogeneous
        total = float(np.linalg.norm(first[:3, 3]))
        total += sum(float(np.linalg.norm(m.jointPlacements[j].translation)) for j in range(2, m.njoints))
        return total + float(np.linalg.norm(m.frames[self.tool].placement.translation))


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(np.array(T[:3, :3]), np.array(T[:3, 3]))


def build_arm_model(arm: Arm, gravity: np.ndarray) -> ArmModel:
    """Build the pinocchio model of an arm (planar, or from its URDF) with its
    base placement, limits and tool frame; gravity is the world-frame vector (m/s^2)."""
    if arm.urdf is not None:
        return _urdf_arm_model(arm, gravity)
    model = pin.Model()
    model.name = arm.name
    model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    parent = 0
    placement = _se3(arm.base)
    for link, joint in zip(arm.links, arm.joints):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, joint.name)
        izz = link.izz
        inertia = pin.Inertia(link.mass, np.array([link.com[0], link.com[1], 0.0]),
                              np.diag([izz, izz, izz]))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        model.addFrame(pin.Frame(f"{joint.name}_link", jid, 0, pin.SE3.Identity(), pin.FrameType.BODY))
        parent = jid
        placement = pin.SE3(np.eye(3), np.array([link.length, 0.0, 0.0]))
    tool = model.addFrame(pin.Frame(f"{arm.name}_tool", parent, 0, placement * _se3(arm.tool),
                                    pin.FrameType.OP_FRAME))
    return _finish(arm, model, tool)


def _finish(arm: Arm, model: pin.Model, tool: int) -> ArmModel:
    """The arm's limits into its model, and the model's data."""
    model.lowerPositionLimit = arm.limits("lower")
    model.upperPositionLimit = arm.limits("upper")
    model.velocityLimit = arm.limits("velocity")
    model.effortLimit = arm.limits("effort")
    return ArmModel(arm, model, model.createData(), tool)


def _urdf_arm_model(arm: Arm, gravity: np.ndarray) -> ArmModel:
    """The URDF's chain from its root link (or ``arm.urdf.root``) to
    ``arm.urdf.tip``: pinocchio reads the file (inertias included), every
    joint off the chain is locked at 0 (its bodies merge into their parents),
    the root link is placed at ``arm.base`` and the joints are renamed with
    the arm's prefix."""
    full = pin.buildModelFromUrdf(arm.urdf.path)
    keep = [full.getJointId(n) for n in arm.urdf.joints]
    lock = [j for j in range(1, full.njoints) if j not in keep]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    base = _se3(arm.base)
    if arm.urdf.root:             # the root link, not the URDF's root, sits at arm.base
        data = model.createData()
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        base = base * data.oMf[model.getFrameId(arm.urdf.root)].inverse()
    for j in range(1, model.njoints):
        if model.parents[j] == 0:
            model.jointPlacements[j] = base * model.jointPlacements[j]
    for f in model.frames:
        if f.parentJoint == 0 and f.name != "universe":
            f.placement = base * f.placement
    for j in range(1, model.njoints):
        model.names[j] = arm.urdf.prefix + model.names[j]
    if list(model.names)[1:] != arm.joint_names or model.nq != model.nv:
        raise ValueError(f"arm {arm.name}: the URDF model's joints {list(model.names)[1:]} do not match "
                         f"the configured chain {arm.joint_names}")
    model.name = arm.name
    model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    tip = model.frames[model.getFrameId(arm.urdf.tip)]
    tool = model.addFrame(pin.Frame(f"{arm.name}_tool", tip.parentJoint, 0, tip.placement * _se3(arm.tool),
                                    pin.FrameType.OP_FRAME))
    return _finish(arm, model, tool)


AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}


def joint_axis(joint) -> np.ndarray:
    """Unit axis (joint frame) of a pinocchio revolute joint model (what the
    simulation's and the viewers' models are built with)."""
    name = joint.shortname()
    if name in AXES:
        return np.array(AXES[name])
    if name == "JointModelRevoluteUnaligned":
        return np.asarray(joint.axis, dtype=float)
    raise ValueError(f"joint type {name} is not a revolute joint (the suite takes revolute arms)")


def tool_pose(am: ArmModel, q: np.ndarray) -> np.ndarray:
    """T_W_E (4x4) of the tool for one joint vector q (rad)."""
    pin.framesForwardKinematics(am.model, am.data, np.asarray(q, dtype=float))
    return am.data.oMf[am.tool].homogeneous


@dataclasses.dataclass
class ArmTerms:
    """Per-sample terms of one arm over N samples (world frame, SI).

    pose: (N, 4, 4) tool poses; J: (N, 6, n) tool Jacobians (LWA);
    drift: (N, 6) tool classical acceleration at zero joint acceleration (Jdot qd);
    tau: (N, n) free-arm inverse dynamics M qdd + h (including gravity);
    grav: (N, n) gravity torques g(q). Entries not requested are None."""
    pose: np.ndarray
    J: np.ndarray
    drift: np.ndarray | None
    tau: np.ndarray | None
    grav: np.ndarray | None


def arm_terms(am: ArmModel, Q: np.ndarray, Qd: np.ndarray | None = None,
              Qdd: np.ndarray | None = None, dynamics: bool = True) -> ArmTerms:
    """Evaluate the arm at N samples: Q, Qd, Qdd are (N, n) arrays (rad, rad/s,
    rad/s^2). Without Qd only poses and Jacobians are computed; without Qdd (or
    with dynamics=False) no torques."""
    m, d, fid = am.model, am.data, am.tool
    Q = np.ascontiguousarray(Q, dtype=float)
    N, n = Q.shape
    pose = np.empty((N, 4, 4))
    J = np.empty((N, 6, n))
    drift = np.empty((N, 6)) if Qd is not None else None
    want_tau = dynamics and Qd is not None and Qdd is not None
    tau = np.empty((N, n)) if want_tau else None
    grav = np.empty((N, n)) if dynamics else None
    zero = np.zeros(n)
    for k in range(N):
        q = Q[k]
        if Qd is not None:
            pin.forwardKinematics(m, d, q, Qd[k], zero)
        else:
            pin.forwardKinematics(m, d, q)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacement(m, d, fid)
        pose[k] = d.oMf[fid].homogeneous
        J[k] = pin.getFrameJacobian(m, d, fid, LWA)
        if drift is not None:
            drift[k] = pin.getFrameClassicalAcceleration(m, d, fid, LWA).vector
        if want_tau:
            tau[k] = pin.rnea(m, d, q, Qd[k], Qdd[k])
        if grav is not None:
            grav[k] = pin.computeGeneralizedGravity(m, d, q)
    return ArmTerms(pose, J, drift, tau, grav)


def arm_drift(am: ArmModel, Q: np.ndarray, Qd: np.ndarray) -> np.ndarray:
    """Tool classical acceleration at zero joint acceleration, Jdot qd (N, 6),
    LOCAL_WORLD_ALIGNED: the cheap second pass of ``kinematics.joint_rates``."""
    m, d, fid = am.model, am.data, am.tool
    N, n = Q.shape
    out = np.empty((N, 6))
    zero = np.zeros(n)
    for k in range(N):
        pin.forwardKinematics(m, d, Q[k], Qd[k], zero)
        out[k] = pin.getFrameClassicalAcceleration(m, d, fid, LWA).vector
    return out


def arm_torques(am: ArmModel, Q: np.ndarray, Qd: np.ndarray, Qdd: np.ndarray):
    """Free-arm inverse dynamics M qdd + h and gravity torques g(q), two
    (N, n) arrays (N.m): the planner's hot path needs no kinematics here."""
    m, d = am.model, am.data
    Q, Qd, Qdd = (np.ascontiguousarray(a, dtype=float) for a in (Q, Qd, Qdd))
    tau = np.empty(Q.shape)
    grav = np.empty(Q.shape)
    for k in range(len(Q)):
        tau[k] = pin.rnea(m, d, Q[k], Qd[k], Qdd[k])
        grav[k] = pin.computeGeneralizedGravity(m, d, Q[k])
    return tau, grav


# Rows of a 6D twist/wrench (linear x, y, z, angular x, y, z) that a grasp or
# the object uses: planar systems only have in-plane components.
ROWS = {
    (True, "rigid"): np.array([0, 1, 5]),
    (True, "point"): np.array([0, 1]),
    (False, "rigid"): np.arange(6),
    (False, "point"): np.arange(3),
}


@dataclasses.dataclass
class Chain:
    """The closed chain: the system, one ArmModel per arm (system order), the
    wrench rows each grasp transmits, the object's controlled rows, and the
    reference arm whose grasp fixes the object's pose (a rigid one if any)."""
    system: object
    arms: list[ArmModel]
    grasp_rows: list[np.ndarray]
    object_rows: np.ndarray
    ref: int

    @property
    def grasp_offsets(self) -> list[np.ndarray]:
        """T_O_E of each arm's grasp (4x4)."""
        return [g.pose for g in self.system.grasps]


def build_chain(system) -> Chain:
    """Build every arm's model and the closed chain's bookkeeping."""
    arms = [build_arm_model(a, system.gravity) for a in system.arms]
    rows = [ROWS[(system.planar, g.type)] for g in system.grasps]
    if system.object_rotates:
        obj_rows = ROWS[(system.planar, "rigid")]
    else:
        obj_rows = ROWS[(system.planar, "point")]
    rigid = [i for i, g in enumerate(system.grasps) if g.type == "rigid"]
    return Chain(system, arms, rows, obj_rows, rigid[0] if rigid else 0)
