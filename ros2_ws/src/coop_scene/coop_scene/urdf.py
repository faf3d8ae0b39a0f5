"""The workcell's robot description (URDF) for viewers: both arms in one
tree, generated from the suite's own pinocchio models (like the MuJoCo
model), so planar and URDF arms alike: a ``world`` root, per joint a link
with pinocchio's inertia of its body and a revolute joint with its axis,
placement and limits (held joints included: they are the robot's), a fixed
``<arm>_tool`` link at the tool frame, and cylinders from joint to joint as
visuals. The joints keep the suite's names, so a robot_state_publisher fed
``/joint_states`` can pose it."""
from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from coop_dynamics.model import Chain, joint_axis

from .geometry import link_radius


def _f(v) -> str:
    return " ".join(repr(float(x)) for x in np.ravel(v))


def _origin(M: pin.SE3) -> str:
    return f'<origin xyz="{_f(M.translation)}" rpy="{_f(pin.rpy.matrixToRpy(M.rotation))}"/>'


def _visual(to: np.ndarray, r: float) -> str:
    L = float(np.linalg.norm(to))
    if L < 1e-9:
        return ""
    z = to / L
    axis = np.cross([0.0, 0.0, 1.0], z)
    s = float(np.linalg.norm(axis))
    R = np.eye(3) if s < 1e-12 else pin.AngleAxis(float(np.arctan2(s, z[2])), axis / s).matrix()
    M = pin.SE3(R, to / 2)
    return (f'<visual>{_origin(M)}<geometry><cylinder radius="{float(r)!r}" length="{L!r}"/></geometry></visual>')


def robot_description(chain: Chain) -> str:
    """URDF text of the chain's two arms (see the module's docstring)."""
    r = link_radius(chain)
    out = ['<?xml version="1.0"?>', f"<robot name={quoteattr(chain.system.name)}>", '  <link name="world"/>']
    for am in chain.arms:
        m, arm = am.model, am.spec
        limits = {j.name: j for j in arm.joints}
        children = {j: [c for c in range(1, m.njoints) if m.parents[c] == j] for j in range(m.njoints)}
        for j in range(1, m.njoints):
            name = m.names[j]
            link = f"{name}_link"
            I = m.inertias[j]
            c = I.inertia
            ends = [m.jointPlacements[k].translation for k in children[j]]
            if m.frames[am.tool].parentJoint == j:
                ends.append(m.frames[am.tool].placement.translation)
            visuals = "".join(_visual(e, r) for e in ends)
            tensor = " ".join(f'{k}="{float(c[a, b])!r}"' for k, (a, b) in
                              (("ixx", (0, 0)), ("ixy", (0, 1)), ("ixz", (0, 2)), ("iyy", (1, 1)), ("iyz", (1, 2)),
                               ("izz", (2, 2))))
            out.append(f"  <link name={quoteattr(link)}><inertial><origin xyz=\"{_f(I.lever)}\" rpy=\"0 0 0\"/>"
                       f"<mass value=\"{float(I.mass)!r}\"/><inertia {tensor}/></inertial>{visuals}</link>")
            parent = "world" if m.parents[j] == 0 else f"{m.names[m.parents[j]]}_link"
            lim = limits[name]
            out.append(f"  <joint name={quoteattr(name)} type=\"revolute\"><parent link={quoteattr(parent)}/>"
                       f"<child link={quoteattr(link)}/>{_origin(m.jointPlacements[j])}<axis xyz=\"{_f(joint_axis(m.joints[j]))}\"/>"
                       f"<limit lower=\"{float(lim.lower)!r}\" upper=\"{float(lim.upper)!r}\" "
                       f"effort=\"{float(lim.effort)!r}\" velocity=\"{float(lim.velocity)!r}\"/></joint>")
        tool = m.frames[am.tool]
        out.append(f"  <link name={quoteattr(arm.name + '_tool')}/>")
        out.append(f"  <joint name={quoteattr(arm.name + '_tool_joint')} type=\"fixed\">"
                   f"<parent link={quoteattr(m.names[tool.parentJoint] + '_link')}/>"
                   f"<child link={quoteattr(arm.name + '_tool')}/>{_origin(tool.placement)}</joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def link_transforms(chain: Chain, Q: list[np.ndarray]) -> list[tuple[str, str, np.ndarray]]:
    """(parent link, child link, T_parent_child 4x4) of every joint of the
    robot description at joints Q (per arm, rad): what /tf carries for a
    viewer's RobotModel display (the tool links' fixed joints included)."""
    out = []
    for am, q in zip(chain.arms, Q):
        m = am.model
        for j in range(1, m.njoints):
            parent = "world" if m.parents[j] == 0 else f"{m.names[m.parents[j]]}_link"
            R = pin.AngleAxis(float(q[j - 1]), joint_axis(m.joints[j])).matrix()
            T = m.jointPlacements[j].homogeneous @ pin.SE3(R, np.zeros(3)).homogeneous
            out.append((parent, f"{m.names[j]}_link", T))
        tool = m.frames[am.tool]
        out.append((f"{m.names[tool.parentJoint]}_link", f"{am.spec.name}_tool", tool.placement.homogeneous))
    return out
