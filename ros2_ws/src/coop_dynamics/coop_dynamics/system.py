"""The data of a cooperating-arms system: arms, object, grasps, obstacles,
scenarios (frozen dataclasses) and the pose maths they are written in.

Loading a system file into these is ``coop_dynamics.loading``; URDF arms are
read by ``coop_dynamics.urdf_arms``. Plain data: numpy arrays, no pinocchio,
no rclpy. Units are SI; poses are 4x4 homogeneous matrices.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

class ConfigError(ValueError):
    """A configuration file is invalid; the message names file, key and reason."""


def fail(source: str, key: str, reason: str):
    """Raise the ConfigError of ``key`` in file ``source``."""
    raise ConfigError(f"{source}: {key}: {reason}")


def pose_of(d: dict | None) -> np.ndarray:
    """The 4x4 pose of a {x, y, z, roll, pitch, yaw} mapping (missing = 0)."""
    d = d or {}
    return pose_matrix(*(float(d.get(k, 0.0)) for k in POSE_KEYS))


@dataclasses.dataclass(frozen=True)
class Joint:
    """One revolute joint: position range (rad), |velocity| (rad/s),
    |acceleration| (rad/s^2, inf if not limited) and |torque| (N.m) limits."""
    name: str
    lower: float
    upper: float
    velocity: float
    acceleration: float
    effort: float


@dataclasses.dataclass(frozen=True)
class Link:
    """A planar link: joint-to-joint length (m), centre of mass (x, y) in the
    link frame (m, x along the link), mass (kg), inertia about the COM (kg.m^2)."""
    length: float
    com: tuple[float, float]
    mass: float
    izz: float
    radius: float | None = None     # collision capsule radius (m); None: not checked


@dataclasses.dataclass(frozen=True)
class UrdfChain:
    """An arm taken from a URDF: the file, the tip link and the root link
    (the chain runs from the root, by default the URDF's own root, to the tip;
    every joint off that chain is locked at 0), the URDF names of the chain's
    joints (root to tip) and the prefix that makes them the system's joint
    names."""
    path: str
    tip: str
    joints: tuple[str, ...]
    prefix: str
    root: str = ""


@dataclasses.dataclass(frozen=True)
class Arm:
    """A serial arm. ``base``: T_W_B (4x4). ``tool``: the tool frame relative
    to the end of the last link (planar) or to the URDF tip link (4x4).
    Planar arms have ``links``; URDF arms have ``urdf`` (inertias come from
    the file), a ``posture`` (rad: the IK's starting point, which picks the
    branch) and the joints ``hold`` keeps at that posture (how a redundant
    arm's extra freedom is resolved)."""
    name: str
    base: np.ndarray
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    tool: np.ndarray
    urdf: UrdfChain | None = None
    posture: tuple[float, ...] | None = None
    hold: tuple[str, ...] = ()
    collision: tuple = ("urdf",)     # URDF arms: ("urdf",), ("none",) or ("capsules", radius m)

    @property
    def spatial(self) -> bool:
        """True for an arm built from a URDF (any joint axes), False for a planar chain."""
        return self.urdf is not None

    @property
    def held(self) -> np.ndarray:
        """Boolean mask (n,) of the joints held at the posture (redundancy resolution)."""
        return np.array([j.name in self.hold for j in self.joints], dtype=bool)

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    def limits(self, field: str) -> np.ndarray:
        """One limit field of every joint as an array (e.g. 'effort')."""
        return np.array([getattr(j, field) for j in self.joints], dtype=float)


@dataclasses.dataclass(frozen=True)
class RigidObject:
    """The carried object: mass (kg) and inertia about its centre of mass C in
    the object frame (3x3, kg.m^2). The object frame is at C."""
    name: str
    mass: float
    inertia: np.ndarray
    shape: tuple = ()          # ("box", (sx, sy, sz)) m, ("sphere", (diameter,)) m, or () when only the inertia is given


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """A fixed obstacle: ``shape`` ("box", (sx, sy, sz)), ("cylinder",
    (radius, length)) along its z axis, or ("sphere", (radius,)), m; ``pose``
    T_W_O (4x4) of its centre."""
    name: str
    shape: tuple
    pose: np.ndarray


@dataclasses.dataclass(frozen=True)
class Grasp:
    """Grasp of one arm: its tool frame E in the object frame (T_O_E, 4x4).
    rigid: full pose fixed, transmits force and moment; point: only the tool
    point's position fixed, transmits a force."""
    arm: str
    type: str
    pose: np.ndarray


@dataclasses.dataclass(frozen=True)
class Endpoint:
    """A scenario's start or goal: an object pose (4x4, from x, y, z, roll,
    pitch, yaw as written) or an arm's joint vector whose tool pose fixes the object (with yaw when that
    arm's grasp is a point grasp and the object's rotation is controlled)."""
    pose: np.ndarray | None = None
    arm: str | None = None
    q: tuple[float, ...] | None = None
    yaw: float | None = None


@dataclasses.dataclass(frozen=True)
class PlanDefaults:
    """A scenario's planner settings: what its requests leave unset (the
    planner resolves and validates a request against them). criterion:
    min_time | time_torque | time_torque_power, with its weights mu in
    (0, 1) and alpha in [0, 1]; mode: kinematic | dynamic (torque limits);
    knots: interior spline knots; knot_spacing: uniform | cosine;
    clearance: m between checked collision pairs (None: the planning
    node's). The defaults here are a scenario file's."""
    criterion: str = "min_time"
    mu: float = 0.5
    alpha: float = 0.5
    mode: str = "dynamic"
    knots: int = 4
    knot_spacing: str = "uniform"
    clearance: float | None = None


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A transfer on a system and its default request settings (``plan``)."""
    name: str
    system: str
    description: str
    start: Endpoint
    goal: Endpoint
    branches: dict[str, int]
    reference: dict[str, Any]
    plan: PlanDefaults = PlanDefaults()
    environment: tuple[Obstacle, ...] = ()          # this transfer's obstacles (added to the system's)


@dataclasses.dataclass(frozen=True)
class System:
    """Two arms holding one object. ``gravity``: world frame, m/s^2."""
    name: str
    description: str
    planar: bool
    gravity: np.ndarray
    arms: tuple[Arm, ...]
    object: RigidObject
    grasps: tuple[Grasp, ...]
    source: str
    environment: tuple[Obstacle, ...] = ()
    allowed_contacts: tuple[tuple[str, str], ...] = ()

    def arm(self, name: str) -> Arm:
        for a in self.arms:
            if a.name == name:
                return a
        raise KeyError(name)

    def grasp(self, arm: str) -> Grasp:
        for g in self.grasps:
            if g.arm == arm:
                return g
        raise KeyError(arm)

    @property
    def arm_names(self) -> list[str]:
        return [a.name for a in self.arms]

    @property
    def object_rotates(self) -> bool:
        """False when every grasp is a point grasp at the centre of mass: the
        object (a sphere held at its centre) is then a point mass whose spin is
        free and unactuated, and its pose is its position only."""
        return not all(g.type == "point" and np.allclose(g.pose[:3, 3], 0.0)
                       for g in self.grasps)

    @property
    def object_dof(self) -> int:
        """Dimension of the object's controlled pose (planar: 3 or 2)."""
        if self.planar:
            return 3 if self.object_rotates else 2
        return 6 if self.object_rotates else 3


@dataclasses.dataclass(frozen=True)
class Config:
    """Every system and scenario of a configuration directory."""
    systems: dict[str, System]
    scenarios: dict[str, Scenario]

    def system_of(self, scenario: str) -> System:
        return self.systems[self.scenarios[scenario].system]


POSE_KEYS = ("x", "y", "z", "roll", "pitch", "yaw")


def pose_matrix(x: float = 0.0, y: float = 0.0, z: float = 0.0,
                roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """4x4 pose: translation (x, y, z) m, rotation Rz(yaw) Ry(pitch) Rx(roll)
    (rad, fixed axes: URDF's rpy convention)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    T = np.eye(4)
    T[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                 [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                 [-sp, cp * sr, cp * cr]]
    T[:3, 3] = x, y, z
    return T


def planar_pose(x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """4x4 pose of a planar frame: translation (x, y, 0) m, rotation yaw (rad) about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = x, y
    return T
