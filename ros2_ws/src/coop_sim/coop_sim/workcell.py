"""The simulated workcell: the MuJoCo model and data of a system, its state in
the suite's terms (per-arm joint vectors in the arm's joint order, the
object's pose), its motors and the wrenches its grasps carry.

Held joints (``Arm.hold``) are not simulated hinges: they read back as their
posture, at rest, and the torque commanded to them is ignored (their body is
fixed to its parent). Everything SI, world frame.
"""
from __future__ import annotations

import numpy as np
import mujoco

from coop_dynamics.closure import object_pose
from coop_dynamics.kinematics import cross
from coop_dynamics.model import Chain, tool_pose

from .mjcf import OBJECT_BODY, SolverSettings, actuated, grasp_site, mjcf


EQUALITY = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)   # an int: numpy compares an enum element by element (30 us)
SATURATION_TOLERANCE = 1e-6      # relative: a motor saturates when commanded beyond (1 + this) x its limit


class Workcell:
    """MuJoCo model + data of a chain (``coop_dynamics.model.Chain``)."""

    def __init__(self, chain: Chain, settings: SolverSettings = SolverSettings()):
        self.chain = chain
        self.xml = mjcf(chain, settings)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.hinges = actuated(chain)
        self.qadr = np.array([m.jnt_qposadr[m.joint(n).id] for _, _, n in self.hinges])
        self.dadr = np.array([m.jnt_dofadr[m.joint(n).id] for _, _, n in self.hinges])
        self.uadr = np.array([m.actuator(n).id for _, _, n in self.hinges])
        obj_joint = m.joint("object")
        self.obj_q = m.jnt_qposadr[obj_joint.id]
        self.obj_v = m.jnt_dofadr[obj_joint.id]
        self.obj_body = m.body(OBJECT_BODY).id
        self.grasp_sites = [m.site(grasp_site(g.arm)).id for g in chain.system.grasps]
        self.limits = np.array([chain.arms[a].spec.joints[i].effort for a, i, _ in self.hinges])
        # per arm: positions of its simulated joints within the hinge list, and within the arm
        self.arm_hinges = [np.array([k for k, (b, _, _) in enumerate(self.hinges) if b == a])
                           for a in range(len(chain.arms))]
        self.arm_index = [np.array([i for b, i, _ in self.hinges if b == a]) for a in range(len(chain.arms))]
        # every arm's joints stacked (system order): each arm's slice, each hinge's index in the stack
        ends = np.cumsum([am.n for am in chain.arms])
        self.slices = [slice(e - am.n, e) for e, am in zip(ends, chain.arms)]
        self.stacked = np.array([self.slices[a].start + i for a, i, _ in self.hinges])
        self.posture = np.concatenate([am.spec.posture if am.spec.posture else np.zeros(am.n) for am in chain.arms])
        self.saturation = self.limits * (1.0 + SATURATION_TOLERANCE)

    @property
    def time(self) -> float:
        """s, simulated time since the model was made."""
        return float(self.data.time)

    @property
    def joint_names(self) -> list[str]:
        """Every arm's joints (held ones included), arms in system order."""
        return [n for am in self.chain.arms for n in am.spec.joint_names]

    def set_state(self, Q: list[np.ndarray], Qd: list[np.ndarray] | None = None) -> None:
        """Put the arms at joints Q (per arm, rad) with rates Qd (rad/s, default
        rest) and the object where the reference arm's grasp puts it, moving
        with that arm's tool (its rate from the tool's twist)."""
        d = self.data
        d.qvel[:] = 0.0
        d.qpos[self.qadr] = np.concatenate(Q)[self.stacked]
        if Qd is not None:
            d.qvel[self.dadr] = np.concatenate(Qd)[self.stacked]
        X = self.planned_object(Q)
        d.qpos[self.obj_q:self.obj_q + 3] = X[:3, 3]
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, X[:3, :3].ravel())
        d.qpos[self.obj_q + 3:self.obj_q + 7] = quat
        mujoco.mj_forward(self.model, d)
        # the object's twist: from the constraint-consistent velocity of the grasp site
        ref = self.chain.ref
        site = self.grasp_sites[ref]
        tool = self.model.site(f"{self.chain.arms[ref].spec.name}/tool").id
        Jp, Jr = np.zeros((3, self.model.nv)), np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, d, Jp, Jr, tool)
        v_tool, w_tool = Jp @ d.qvel, Jr @ d.qvel
        c = d.xpos[self.obj_body]
        r = d.site_xpos[site] - c
        w = w_tool if self.chain.system.grasps[ref].type == "rigid" else np.zeros(3)
        d.qvel[self.obj_v:self.obj_v + 3] = v_tool - np.cross(w, r)
        d.qvel[self.obj_v + 3:self.obj_v + 6] = d.xmat[self.obj_body].reshape(3, 3).T @ w
        mujoco.mj_forward(self.model, d)

    def planned_object(self, Q: list[np.ndarray]) -> np.ndarray:
        """Object pose (4x4) that the reference arm's joints Q[ref] put it at
        (orientation identity when the object's rotation is free)."""
        ref = self.chain.ref
        return object_pose(self.chain, ref, tool_pose(self.chain.arms[ref], np.asarray(Q[ref])))

    def stacked_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Every arm's joint positions (rad) and rates (rad/s), stacked in
        ``joint_names`` order; held joints at their posture, at rest."""
        d = self.data
        q, qd = self.posture.copy(), np.zeros(len(self.posture))
        q[self.stacked] = d.qpos[self.qadr]
        qd[self.stacked] = d.qvel[self.dadr]
        return q, qd

    def joints(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """``stacked_joints`` per arm (system order), in the arm's joint order."""
        q, qd = self.stacked_joints()
        return [q[s] for s in self.slices], [qd[s] for s in self.slices]

    def object_pose(self) -> np.ndarray:
        """The simulated object's pose T_W_O (4x4, frame at its centre of mass)."""
        X = np.eye(4)
        X[:3, :3] = self.data.xmat[self.obj_body].reshape(3, 3)
        X[:3, 3] = self.data.xpos[self.obj_body]
        return X

    def step(self, torques: list[np.ndarray]) -> np.ndarray:
        """Command every arm's joint torques (per arm, N.m, held joints
        ignored), let the motors saturate at their effort limits and advance
        one timestep; returns the boolean (n_hinges,) of saturated motors
        (commanded beyond their limit by more than ``SATURATION_TOLERANCE``:
        plans meet their limits to 1e-6, and a command at the limit is not clipped)."""
        cmd = np.concatenate(torques)[self.stacked]
        self.data.ctrl[self.uadr] = cmd
        mujoco.mj_step(self.model, self.data)
        return np.abs(cmd) > self.saturation

    def applied(self) -> np.ndarray:
        """The torques the motors applied in the last step (N.m, stacked in
        ``joint_names`` order, zero at held joints): the commands clipped to
        the effort limits."""
        tau = np.zeros(len(self.posture))
        tau[self.stacked] = self.data.actuator_force[self.uadr]
        return tau

    def grasp_wrenches(self) -> list[np.ndarray]:
        """Per arm: the wrench (6,: force N, moment N.m about the grasp point,
        world frame) the arm's grasp constraint applied on the object in the
        last step, from MuJoCo's constraint forces (J^T f on the object's
        free joint; grasp g is equality constraint g)."""
        m, d, n, grasps = self.model, self.data, self.data.nefc, len(self.grasp_sites)
        rows = np.flatnonzero(d.efc_type[:n] == EQUALITY)
        rows = rows[d.efc_id[rows] < grasps]
        J = d.efc_J[:n * m.nv].reshape(n, m.nv)[rows, self.obj_v:self.obj_v + 6]
        gen = np.zeros((grasps, 6))
        np.add.at(gen, d.efc_id[rows], J * d.efc_force[rows, None])
        F, M_c = gen[:, :3], gen[:, 3:] @ d.xmat[self.obj_body].reshape(3, 3).T
        lever = d.xpos[self.obj_body] - d.site_xpos[self.grasp_sites]
        return list(np.hstack([F, M_c + cross(lever, F)]))
