"""A variant applied: the configuration it plans on and the request it makes.

Keys (see the study schema): ``start.<c>`` / ``goal.<c>`` replace one
component (x, y, z m; roll, pitch, yaw rad, URDF's fixed-axis convention) of
the scenario's object start / goal pose; ``object.mass`` sets the object's
mass (kg) and scales its inertia with it (the same shape, denser);
``arms.<arm>.base.<x|y|z>`` moves an arm's base (m, world frame);
``arms.<arm>.joints.<joint>.<effort|velocity|acceleration>`` sets a limit;
``mu`` / ``alpha`` the criterion's weights.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from coop_dynamics.closure import endpoint_pose
from coop_dynamics.model import build_chain
from coop_dynamics.system import Config, ConfigError, pose_matrix
from coop_planner.planner import PlanRequest

POSE = ("x", "y", "z", "roll", "pitch", "yaw")


def _components(T: np.ndarray) -> dict:
    roll, pitch, yaw = pin.rpy.matrixToRpy(np.asarray(T[:3, :3]))
    return dict(zip(POSE, (*map(float, T[:3, 3]), float(roll), float(pitch), float(yaw))))


def _pose_tuple(T: np.ndarray):
    q = pin.Quaternion(np.asarray(T[:3, :3]))
    return (tuple(map(float, T[:3, 3])), (q.x, q.y, q.z, q.w))


def check_keys(keys, config: Config, scenario: str, source: str) -> None:
    """ConfigError naming the key when a study's key names an arm or joint
    the scenario's system does not have, or the scenario is unknown."""
    if scenario not in config.scenarios:
        raise ConfigError(f"{source}: study.scenario: unknown scenario {scenario!r}; known: "
                          f"{', '.join(sorted(config.scenarios))}")
    system = config.system_of(scenario)
    for key in keys:
        parts = key.split(".")
        if parts[0] != "arms":
            continue
        if parts[1] not in system.arm_names:
            raise ConfigError(f"{source}: study: {key}: no arm {parts[1]!r} in {system.name} (arms "
                              f"{', '.join(system.arm_names)})")
        if parts[2] == "joints" and parts[3] not in system.arm(parts[1]).joint_names:
            raise ConfigError(f"{source}: study: {key}: no joint {parts[3]!r} in arm {parts[1]} (joints "
                              f"{', '.join(system.arm(parts[1]).joint_names)})")


def _system(system, values: dict):
    """The system with a variant's system keys applied."""
    obj = system.object
    if "object.mass" in values:
        m = values["object.mass"]
        obj = dataclasses.replace(obj, mass=m, inertia=obj.inertia * (m / obj.mass))
    arms = []
    for arm in system.arms:
        base, joints = np.array(arm.base), list(arm.joints)
        for c, axis in zip("xyz", range(3)):
            if f"arms.{arm.name}.base.{c}" in values:
                base[axis, 3] = values[f"arms.{arm.name}.base.{c}"]
        for i, j in enumerate(joints):
            for field in ("effort", "velocity", "acceleration"):
                key = f"arms.{arm.name}.joints.{j.name}.{field}"
                if key in values:
                    joints[i] = dataclasses.replace(joints[i], **{field: values[key]})
        arms.append(dataclasses.replace(arm, base=base, joints=tuple(joints)))
    return dataclasses.replace(system, object=obj, arms=tuple(arms))


def applied(config: Config, base: dict, values: dict) -> tuple[Config, PlanRequest]:
    """(configuration, request) of one variant: ``base`` the study's shared
    request settings, ``values`` the variant's."""
    sc = config.scenarios[base["scenario"]]
    system = config.systems[sc.system]
    if any(k.startswith(("object.", "arms.")) for k in values):
        system = _system(system, values)
        config = Config({**config.systems, sc.system: system}, config.scenarios)
    start = goal = None
    if any(k.startswith(("start.", "goal.")) for k in values):
        chain = build_chain(system)
        ends = {}
        for end, endpoint in (("start", sc.start), ("goal", sc.goal)):
            c = _components(endpoint_pose(chain, endpoint))
            c.update({k.split(".")[1]: v for k, v in values.items() if k.startswith(end + ".")})
            ends[end] = _pose_tuple(pose_matrix(**c))
        start, goal = ends["start"], ends["goal"]
    req = PlanRequest(scenario=base["scenario"], start=start, goal=goal, criterion=base.get("criterion"),
                      mode=base.get("mode"), mu=values.get("mu"), alpha=values.get("alpha"),
                      max_iterations=base.get("max_iterations"), max_seconds=base.get("max_seconds"),
                      seed=base.get("seed", 0))
    return config, req
