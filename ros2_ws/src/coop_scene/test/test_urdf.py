"""The generated robot description parses with pinocchio and has the
system's masses, inertias and kinematics (every preset, planar and URDF)."""
import pathlib

import numpy as np
import pinocchio as pin
import pytest

from coop_dynamics.model import build_chain, tool_pose
from coop_dynamics.loading import load_config
from coop_scene.urdf import robot_description

CONFIG = load_config(pathlib.Path(__file__).resolve().parents[4] / "config")


@pytest.mark.parametrize("system", sorted(CONFIG.systems))
def test_robot_description_is_the_systems_robot(system):
    chain = build_chain(CONFIG.systems[system])
    model = pin.buildModelFromXML(robot_description(chain))
    data = model.createData()
    names = [n for am in chain.arms for n in am.spec.joint_names]
    assert list(model.names)[1:] == names
    rng = np.random.default_rng(5)
    q = rng.uniform(-1.0, 1.0, model.nq)
    pin.framesForwardKinematics(model, data, q)
    i = 0
    total = 0.0
    for am in chain.arms:
        qa = q[i:i + am.n]
        i += am.n
        T = tool_pose(am, qa)
        f = model.getFrameId(f"{am.spec.name}_tool")
        np.testing.assert_allclose(data.oMf[f].homogeneous, T, atol=1e-9)
        M_suite = pin.crba(am.model, am.data, qa)
        ids = [model.getJointId(n) - 1 for n in am.spec.joint_names]
        M = pin.crba(model, data, q)
        np.testing.assert_allclose(np.triu(M[np.ix_(ids, ids)]), np.triu(M_suite), atol=1e-9)
        total += sum(am.model.inertias[j].mass for j in range(1, am.model.njoints))
    assert sum(I.mass for I in model.inertias) == pytest.approx(total, abs=1e-12)


@pytest.mark.parametrize("system", sorted(CONFIG.systems))
def test_link_transforms_compose_to_the_kinematics(system):
    """/tf's transforms, chained from world, give every tool pose (1e-9)."""
    from coop_scene.urdf import link_transforms
    chain = build_chain(CONFIG.systems[system])
    Q = [np.random.default_rng(2).uniform(-1, 1, am.n) for am in chain.arms]
    world = {"world": np.eye(4)}
    for parent, child, T in link_transforms(chain, Q):
        world[child] = world[parent] @ T
    for am, q in zip(chain.arms, Q):
        np.testing.assert_allclose(world[f"{am.spec.name}_tool"], tool_pose(am, q), atol=1e-9)
