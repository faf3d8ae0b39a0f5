"""The scene as visualization_msgs/MarkerArray (what Foxglove's 3D panel and
RViz draw), in the fixed frame ``world``: per arm its links (cylinders from
joint to joint and to the tool point) and joints (spheres), the object (its
box or sphere, else a small cube), the grasp points, optionally the object's
path (a line strip) and the grasp wrenches' force parts as arrows
(manipulating and internal parts in two colours, ``FORCE_SCALE`` m per N,
with their magnitude as text). Each array starts with a DELETEALL, so a
viewer shows exactly the latest one. Marker namespaces: ``<prefix>/<arm>``,
``<prefix>/object``, ``<prefix>/path``, ``<prefix>/wrench``."""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from coop_planner.messages import pose_msg

from .geometry import arm_points, link_radius, object_of

FORCE_SCALE = 0.005          # m of arrow per N
COLOURS = {"arm": (0.55, 0.6, 0.7), "joint": (0.3, 0.32, 0.4), "object": (0.9, 0.5, 0.2),
           "grasp": (0.2, 0.7, 0.3), "path": (0.2, 0.5, 0.9), "manipulating": (0.1, 0.6, 0.1),
           "internal": (0.85, 0.1, 0.1), "obstacle": (0.45, 0.45, 0.45)}
OBSTACLE_MARKERS = {"box": Marker.CUBE, "cylinder": Marker.CYLINDER, "sphere": Marker.SPHERE}


def _colour(name: str, alpha: float) -> ColorRGBA:
    r, g, b = COLOURS[name]
    return ColorRGBA(r=r, g=g, b=b, a=alpha)


def _point(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _segment_pose(a: np.ndarray, b: np.ndarray) -> Pose:
    """Pose of a cylinder from a to b: centre at the midpoint, z axis along b - a."""
    d = b - a
    z = d / np.linalg.norm(d)
    q = pin_quaternion_from_z(z)
    return Pose(position=_point((a + b) / 2), orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))


def pin_quaternion_from_z(z: np.ndarray) -> tuple:
    """(x, y, z, w) of the shortest rotation taking the z axis to the unit vector z."""
    c = float(z[2])
    if c < -1.0 + 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    axis = np.cross([0.0, 0.0, 1.0], z)
    w = 1.0 + c
    q = np.array([axis[0], axis[1], axis[2], w])
    return tuple(float(v) for v in q / np.linalg.norm(q))


class Builder:
    """Markers of one scene; ``add`` numbers them within their namespace."""

    def __init__(self, header: Header, prefix: str, alpha: float):
        self.header, self.prefix, self.alpha = header, prefix, alpha
        self.array = MarkerArray(markers=[Marker(header=header, action=Marker.DELETEALL)])
        self.ids: dict[str, int] = {}

    def add(self, ns: str, kind: int, **fields) -> Marker:
        ns = f"{self.prefix}/{ns}"
        self.ids[ns] = self.ids.get(ns, -1) + 1
        m = Marker(header=self.header, ns=ns, id=self.ids[ns], type=kind, action=Marker.ADD,
                   lifetime=Duration(), frame_locked=False, **fields)
        if m.pose.orientation.w == 0 and m.pose.orientation.x == 0 and m.pose.orientation.y == 0 \
                and m.pose.orientation.z == 0:
            m.pose.orientation.w = 1.0
        self.array.markers.append(m)
        return m


def scene(chain, Q: list[np.ndarray], header: Header, prefix: str = "live", alpha: float = 1.0,
          path: np.ndarray | None = None, wrenches: list[tuple[np.ndarray, np.ndarray]] | None = None,
          obstacles=()) -> MarkerArray:
    """The scene of joints ``Q`` (per arm, rad). ``path``: (M, 3) object
    positions to draw as a line; ``wrenches``: per arm (manipulating,
    internal) 6-vectors at its grasp point (N, N.m, world frame);
    ``obstacles``: ``coop_dynamics.system.Obstacle``s (planar systems: their
    solids, whose cross-section with the plane the arms avoid)."""
    b = Builder(header, prefix, alpha)
    for o in obstacles:
        kind, dims = o.shape
        size = (dims if kind == "box" else (2 * dims[0], 2 * dims[0], dims[1]) if kind == "cylinder"
                else (2 * dims[0],) * 3)
        b.add("obstacles", OBSTACLE_MARKERS[kind], pose=pose_msg(o.pose), text=o.name,
              scale=Vector3(x=float(size[0]), y=float(size[1]), z=float(size[2])), color=_colour("obstacle", 0.6))
    r = link_radius(chain)
    tools = []
    for am, q in zip(chain.arms, Q):
        pts = arm_points(am, q)
        tools.append(pts[-1])
        for p0, p1 in zip(pts[:-1], pts[1:]):
            if np.linalg.norm(p1 - p0) > 1e-9:
                b.add(am.spec.name, Marker.CYLINDER, pose=_segment_pose(p0, p1),
                      scale=Vector3(x=2 * r, y=2 * r, z=float(np.linalg.norm(p1 - p0))), color=_colour("arm", alpha))
        b.add(am.spec.name, Marker.SPHERE_LIST, scale=Vector3(x=2.4 * r, y=2.4 * r, z=2.4 * r),
              points=[_point(p) for p in pts[:-1]], color=_colour("joint", alpha))
    X = object_of(chain, Q)
    shape = chain.system.object.shape
    if shape and shape[0] == "box":
        kind, (sx, sy, sz) = Marker.CUBE, shape[1]
    elif shape:
        kind, sx = Marker.SPHERE, shape[1][0]
        sy = sz = sx
    else:
        kind, sx = Marker.CUBE, 4 * r
        sy = sz = sx
    b.add("object", kind, pose=pose_msg(X), scale=Vector3(x=sx, y=sy, z=sz), color=_colour("object", alpha))
    b.add("object", Marker.SPHERE_LIST, scale=Vector3(x=1.6 * r, y=1.6 * r, z=1.6 * r),
          points=[_point(p) for p in tools], color=_colour("grasp", alpha))
    if path is not None and len(path) > 1:
        b.add("path", Marker.LINE_STRIP, scale=Vector3(x=0.3 * r), points=[_point(p) for p in path],
              color=_colour("path", alpha))
    if wrenches is not None:
        for p, (man, inte) in zip(tools, wrenches):
            for name, w in (("manipulating", man), ("internal", inte)):
                f = np.asarray(w[:3], dtype=float)
                if np.linalg.norm(f) < 1e-9:
                    continue
                b.add("wrench", Marker.ARROW, points=[_point(p), _point(p + FORCE_SCALE * f)],
                      scale=Vector3(x=0.4 * r, y=0.8 * r, z=0.8 * r), color=_colour(name, 1.0))
                b.add("wrench", Marker.TEXT_VIEW_FACING, pose=Pose(position=_point(p + FORCE_SCALE * f),
                                                                    orientation=Quaternion(w=1.0)),
                      scale=Vector3(z=1.5 * r), text=f"{name[0]} {np.linalg.norm(f):.1f} N",
                      color=_colour(name, 1.0))
    return b.array
