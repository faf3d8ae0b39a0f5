"""Two joint_trajectory_controllers in effort mode over the simulated workcell.

Each arm follows its own trajectory (``follower``) with a joint PD on top of
the feed-forward effort: torque = effort + Kp (q_ref - q) + Kd (qd_ref - qd)
per joint (N.m). Without a trajectory, or before one starts, an arm holds its
reference at rest with the closed chain's static torques as feed-forward
(gravity on the arms and the object, shared by ``hold_rule``), so the object
does not fall between motions. A new trajectory replaces an arm's current one
from its own start on, as the controller does.

``Tracking`` accumulates, over a motion, the largest joint error per arm
(rad), the object's position (m) and orientation (rad) error against where the
reference joints put it, and the control steps in which any motor saturated.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import mujoco

from coop_dynamics.closed_chain import inverse_dynamics
from coop_dynamics.closure import rotation_angle

from .follower import Trajectory, sample
from .workcell import Workcell


@dataclasses.dataclass
class Gains:
    """Per arm (system order) joint PD gains: kp N.m/rad, kd N.m.s/rad."""
    kp: list[np.ndarray]
    kd: list[np.ndarray]

    def scaled(self, factor: float) -> "Gains":
        return Gains([k * factor for k in self.kp], [k * factor for k in self.kd])


def default_gains(cell: Workcell, frequency: float = 10.0, damping: float = 1.0) -> Gains:
    """Gains that give each joint, alone and with the rest of its arm still,
    the natural frequency ``frequency`` (Hz) and damping ratio ``damping``:
    kp = M_ii w^2, kd = 2 zeta M_ii w, with M_ii the joint's diagonal inertia
    (kg.m^2) in the workcell's current state."""
    M = np.zeros((cell.model.nv, cell.model.nv))
    mujoco.mj_fullM(cell.model, cell.data, M)
    w = 2 * math.pi * frequency
    kp, kd = [], []
    for a, am in enumerate(cell.chain.arms):
        mii = np.zeros(am.n)
        mii[cell.arm_index[a]] = np.diag(M)[cell.dadr[cell.arm_hinges[a]]]
        kp.append(mii * w * w)
        kd.append(2 * damping * w * mii)
    return Gains(kp, kd)


@dataclasses.dataclass
class Tracking:
    """Tracking of one motion. joint_error: per arm, largest |q_ref - q| (rad);
    object_position / object_orientation: largest error of the simulated
    object against the reference's (m, rad; orientation NaN where the
    object's rotation is free); saturated: control steps with a motor at its
    limit; steps: control steps; final_*: the errors at the motion's end;
    replaced: a newer trajectory replaced the motion before its end."""
    start: float
    end: float
    joint_error: list[float]
    object_position: float = 0.0
    object_orientation: float = 0.0
    saturated: int = 0
    steps: int = 0
    final_object_position: float = 0.0
    final_joint_error: float = 0.0
    replaced: bool = False

    def add(self, errors: list[np.ndarray], pos_err: float, rot_err: float, saturated: bool) -> None:
        self.joint_error = [max(e0, float(np.abs(e).max(initial=0.0))) for e0, e in zip(self.joint_error, errors)]
        self.object_position = max(self.object_position, pos_err)
        self.object_orientation = rot_err if math.isnan(rot_err) else max(self.object_orientation, rot_err)
        self.saturated += int(saturated)
        self.steps += 1
        self.final_object_position = pos_err
        self.final_joint_error = max(float(np.abs(e).max(initial=0.0)) for e in errors)


class Controllers:
    """One controller per arm of ``cell`` (see the module's docstring)."""

    def __init__(self, cell: Workcell, gains: Gains, hold_rule: str = "torque_qp"):
        self.cell, self.gains, self.hold_rule = cell, gains, hold_rule
        n = len(cell.chain.arms)
        self.trajectories: list[Trajectory | None] = [None] * n
        self.pending: list[Trajectory | None] = [None] * n
        self.hold_q, _ = cell.joints()
        self.hold_effort = self.static_torques(self.hold_q)
        self.tracking: Tracking | None = None
        self.finished: list[Tracking] = []
        self.last_effort = [e.copy() for e in self.hold_effort]

    def static_torques(self, Q: list[np.ndarray]) -> list[np.ndarray]:
        """Closed-chain torques (per arm, N.m) that hold the arms and the object
        at rest at joints Q, shared by the hold rule."""
        z = [np.zeros((1, len(q))) for q in Q]
        dyn = inverse_dynamics(self.cell.chain, [np.asarray(q)[None] for q in Q], z, z, rule=self.hold_rule)
        return [t[0] for t in dyn.tau]

    def hold(self) -> None:
        """Drop every trajectory and hold the arms where they are, at rest."""
        self.hold_q, _ = self.cell.joints()
        self.hold_effort = self.static_torques(self.hold_q)
        self.trajectories = [None] * len(self.trajectories)
        self.pending = [None] * len(self.pending)
        self.tracking = None

    def load(self, arm: int, tr: Trajectory) -> None:
        """Take a new trajectory for ``arm``: it replaces the current one from its start."""
        self.pending[arm] = tr

    @property
    def busy(self) -> bool:
        """A trajectory runs or waits to start."""
        return any(t is not None for t in self.trajectories + self.pending)

    def _reference(self, a: int, time: float):
        """(q, qd, effort) reference of arm a at ``time``, switching to its pending
        trajectory at that one's start."""
        p = self.pending[a]
        if p is not None and time >= p.start:
            if self.tracking is not None:          # a running motion is replaced from here on
                self.tracking.replaced = True
                self.finished.append(self.tracking)
                self.tracking = None
            q, qd, e = self._reference_of(a, time)
            self.trajectories[a] = p.from_state(q, qd, e)
            self.pending[a] = None
        return self._reference_of(a, time)

    def _reference_of(self, a: int, time: float):
        tr = self.trajectories[a]
        if tr is None:
            return self.hold_q[a], np.zeros(len(self.hold_q[a])), self.hold_effort[a]
        q, qd, _, e = sample(tr, time)
        return q, qd, (self.last_effort[a] if e is None else e)

    def _effort(self, a: int, time: float, h: float) -> np.ndarray:
        """Feed-forward effort (N.m) of arm a over the step [time, time + h]:
        the reference effort at the step's midpoint, or, where a pending
        trajectory starts inside the step, each side's effort at its own
        midpoint weighted by its share of the step (the step carries the
        new trajectory's impulse from its start on: a start between two
        steps moved by up to a step otherwise, and on the feed-forward
        alone the object's error grew 5x with that phase)."""
        p, end = self.pending[a], time + h
        if p is None or p.start >= end:
            return self._reference_of(a, time + 0.5 * h)[2]
        w = (p.start - time) / h
        before = self._reference_of(a, 0.5 * (time + p.start))[2]
        after = sample(p.from_state(*self._reference_of(a, p.start)), 0.5 * (p.start + end))[3]
        return w * before + (1 - w) * (before if after is None else after)

    def step(self) -> None:
        """One control step: references, PD + feed-forward torques, one physics
        step, tracking. The PD acts on the state at the step's start; the
        feed-forward effort is the trajectory's at the step's midpoint
        (``_effort``; a torque held over a step acts, to second order, as the
        continuous one at its midpoint: sampled at the start it lags by half
        a step, which alone made the object drift by 3 mm over the demo's
        transfer)."""
        cell = self.cell
        time = cell.time
        Q, Qd = cell.joints()
        refs = [self._reference(a, time) for a in range(len(Q))]
        efforts = [self._effort(a, time, cell.model.opt.timestep) for a in range(len(Q))]
        torques = [e + kp * (q_r - q) + kd * (qd_r - qd)
                   for (q_r, qd_r, _), e, q, qd, kp, kd in zip(refs, efforts, Q, Qd, self.gains.kp, self.gains.kd)]
        active = any(tr is not None and time <= tr.end for tr in self.trajectories)
        if active and self.tracking is None:
            starts = [tr.start for tr in self.trajectories if tr is not None]
            ends = [tr.end for tr in self.trajectories if tr is not None]
            self.tracking = Tracking(min(starts), max(ends), [0.0] * len(Q))
        saturated = cell.step(torques)
        if self.tracking is not None:
            self._track(refs, Q, saturated.any())
            if not active:
                self._finish()

    def _track(self, refs, Q, saturated: bool) -> None:
        cell = self.cell
        q_ref = [r[0] for r in refs]
        X_ref = cell.planned_object(q_ref)
        X = cell.object_pose()
        pos = float(np.linalg.norm(X[:3, 3] - X_ref[:3, 3]))
        rot = (float(rotation_angle(X_ref[:3, :3].T @ X[:3, :3])) if cell.chain.system.object_rotates
               else math.nan)
        self.tracking.add([r - q for r, q in zip(q_ref, Q)], pos, rot, saturated)

    def _finish(self) -> None:
        """The motion ended: hold the last points, record the tracking."""
        for a, tr in enumerate(self.trajectories):
            if tr is not None:
                q, _, _, e = sample(tr, tr.end)
                self.hold_q[a] = q
                if e is not None:
                    self.last_effort[a] = e
        self.hold_effort = self.static_torques(self.hold_q)
        self.last_effort = [e.copy() for e in self.hold_effort]
        self.trajectories = [None] * len(self.trajectories)
        self.finished.append(self.tracking)
        self.tracking = None


def execute(ctl: Controllers, trajectories: list[Trajectory], settle: float = 0.0) -> Tracking:
    """Load one trajectory per arm (system order), step until the motion has
    ended and ``settle`` s more; returns the motion's tracking."""
    for a, tr in enumerate(trajectories):
        ctl.load(a, tr)
    done = len(ctl.finished)
    end = max(tr.end for tr in trajectories)
    while len(ctl.finished) == done or ctl.cell.time < end + settle:
        ctl.step()
    return ctl.finished[done]
