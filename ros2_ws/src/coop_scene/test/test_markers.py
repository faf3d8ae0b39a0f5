"""The scene's markers against the forward kinematics of the joints they draw."""
import pathlib

import numpy as np
import pinocchio as pin
import pytest
from std_msgs.msg import Header
from visualization_msgs.msg import Marker

from coop_dynamics.model import build_chain, tool_pose
from coop_dynamics.loading import load_config
from coop_scene.geometry import object_of
from coop_scene.markers import FORCE_SCALE, scene

CONFIG = load_config(pathlib.Path(__file__).resolve().parents[4] / "config")


def _axis_z(o) -> np.ndarray:
    return pin.Quaternion(o.w, o.x, o.y, o.z).toRotationMatrix()[:, 2]


def _p(p) -> np.ndarray:
    return np.array([p.x, p.y, p.z])


@pytest.mark.parametrize("system", sorted(CONFIG.systems))
def test_markers_are_where_the_kinematics_puts_the_arms(system):
    chain = build_chain(CONFIG.systems[system])
    rng = np.random.default_rng(3)
    Q = [rng.uniform(-1.0, 1.0, am.n) for am in chain.arms]
    wrenches = [(np.array([3.0, -2.0, 1.0, 0, 0, 0]), np.array([0.0, 5.0, 0.0, 0, 0, 0])) for _ in chain.arms]
    arr = scene(chain, Q, Header(frame_id="world"), "t", 1.0, path=np.zeros((3, 3)), wrenches=wrenches)
    assert arr.markers[0].action == Marker.DELETEALL
    by_ns = {}
    for m in arr.markers[1:]:
        by_ns.setdefault(m.ns, []).append(m)
    for am, q in zip(chain.arms, Q):
        pin.forwardKinematics(am.model, am.data, q)
        joints = [am.data.oMi[j].translation for j in range(1, am.model.njoints)]
        tool = tool_pose(am, q)[:3, 3]
        ends = joints + [tool]
        cyl = [m for m in by_ns[f"t/{am.spec.name}"] if m.type == Marker.CYLINDER]
        segs = [(a, b) for a, b in zip(ends[:-1], ends[1:]) if np.linalg.norm(b - a) > 1e-9]
        assert len(cyl) == len(segs)
        for m, (a, b) in zip(cyl, segs):
            c, z, h = _p(m.pose.position), _axis_z(m.pose.orientation), m.scale.z
            np.testing.assert_allclose(c - z * h / 2, a, atol=1e-9)
            np.testing.assert_allclose(c + z * h / 2, b, atol=1e-9)
        spheres = [m for m in by_ns[f"t/{am.spec.name}"] if m.type == Marker.SPHERE_LIST][0]
        np.testing.assert_allclose([_p(p) for p in spheres.points], joints, atol=1e-9)
    obj = by_ns["t/object"][0]
    X = object_of(chain, Q)
    np.testing.assert_allclose(_p(obj.pose.position), X[:3, 3], atol=1e-9)
    R = pin.Quaternion(obj.pose.orientation.w, obj.pose.orientation.x, obj.pose.orientation.y,
                       obj.pose.orientation.z).toRotationMatrix()
    np.testing.assert_allclose(R, X[:3, :3], atol=1e-9)
    shape = chain.system.object.shape
    if shape and shape[0] == "box":
        assert (obj.type, obj.scale.x, obj.scale.y, obj.scale.z) == (Marker.CUBE, *shape[1])
    arrows = [m for m in by_ns["t/wrench"] if m.type == Marker.ARROW]
    assert len(arrows) == 2 * len(chain.arms)
    tool0 = tool_pose(chain.arms[0], Q[0])[:3, 3]
    np.testing.assert_allclose(_p(arrows[0].points[0]), tool0, atol=1e-9)
    np.testing.assert_allclose(_p(arrows[0].points[1]) - tool0, FORCE_SCALE * np.array([3.0, -2.0, 1.0]), atol=1e-12)
    ids = [(m.ns, m.id) for m in arr.markers[1:]]
    assert len(ids) == len(set(ids))                          # every marker its own (ns, id)


def test_obstacles_are_drawn_where_and_as_large_as_configured():
    """The UR5 pair's table and ur5_over_barrier's barrier: one marker each,
    at the obstacle's pose with its size (box side lengths)."""
    chain = build_chain(CONFIG.systems["two_ur5"])
    obstacles = chain.system.environment + CONFIG.scenarios["ur5_over_barrier"].environment
    Q = [np.array(am.spec.posture) for am in chain.arms]
    ms = [m for m in scene(chain, Q, Header(frame_id="world"), obstacles=obstacles).markers
          if m.ns == "live/obstacles"]
    assert [m.text for m in ms] == ["table", "barrier"]
    for m, o in zip(ms, obstacles):
        assert m.type == Marker.CUBE
        assert np.allclose(_p(m.pose.position), o.pose[:3, 3], atol=1e-12)
        assert np.allclose([m.scale.x, m.scale.y, m.scale.z], o.shape[1], atol=1e-12)
