"""The MuJoCo model (MJCF) of a cooperating-arms system, built from the
suite's own pinocchio models.

Each arm's kinematic tree is written joint by joint from its ``pin.Model``
(``coop_dynamics.model.build_arm_model``: the same reduced chain the planner
and the dynamics node use, base placement included): a body per joint, placed
by the joint's placement, carrying pinocchio's inertia of that body (mass,
centre of mass, full inertia about it), a hinge about the joint's axis with
the configured range, and a motor whose ``ctrlrange`` is the effort limit (it
saturates like a real drive). Joints the arm holds at its posture
(``Arm.hold``) are fixed there: their body is rotated by the posture angle
and has no hinge. The object is a free body with its mass and inertia, its
frame at its centre of mass. Each grasp is an equality constraint between a
site on the object at the grasp pose T_O_E and the arm's tool site: rigid =
``weld`` (force and moment), point = ``connect`` (force only). Geometry is for
viewing only: no geom collides (``contype = conaffinity = 0``) and none
contributes mass (``inertiafromgeom = false``).

Units SI, angles rad; world frame = the suite's world frame; gravity as
configured. ``mjcf(chain)`` returns the XML text: write it to a file and open
it with ``python -m mujoco.viewer --mjcf=<file>``.
"""
from __future__ import annotations

import dataclasses
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from coop_dynamics.model import Chain, joint_axis

@dataclasses.dataclass(frozen=True)
class SolverSettings:
    """MuJoCo settings of the simulated workcell. ``timestep`` s; the grasps'
    ``solref`` (time constant s, damping ratio) and ``solimp`` set how stiff
    the equality constraints are (MuJoCo constraints are soft: the defaults
    (0.02 s) let a grasp stretch by millimetres under the loads here; 2 x the
    timestep is the stiffest MuJoCo keeps stable)."""
    timestep: float = 0.001
    solref: tuple[float, float] = (0.002, 1.0)
    solimp: tuple[float, float, float] = (0.99, 0.999, 0.001)
    integrator: str = "implicitfast"
    iterations: int = 100
    tolerance: float = 1e-12


def _fmt(v) -> str:
    return " ".join(repr(float(x)) for x in np.ravel(v))


def _quat(R: np.ndarray) -> str:
    q = pin.Quaternion(np.asarray(R, dtype=float))
    return _fmt((q.w, q.x, q.y, q.z))


def _inertial(I: pin.Inertia) -> str:
    c = I.inertia
    full = (c[0, 0], c[1, 1], c[2, 2], c[0, 1], c[0, 2], c[1, 2])
    return f'<inertial pos="{_fmt(I.lever)}" mass="{I.mass!r}" fullinertia="{_fmt(full)}"/>'


def body_name(arm: str, joint: str) -> str:
    return f"{arm}/{joint}"


def tool_site(arm: str) -> str:
    return f"{arm}/tool"


def grasp_site(arm: str) -> str:
    return f"object/grasp_{arm}"


OBJECT_BODY = "object"


def _arm_xml(chain: Chain, a: int, radius: float) -> list[str]:
    am = chain.arms[a]
    arm, m = am.spec, am.model
    held = dict(zip(arm.joint_names, arm.held))
    posture = dict(zip(arm.joint_names, arm.posture or [0.0] * arm.n))
    children = {j: [] for j in range(m.njoints)}
    for j in range(1, m.njoints):
        children[m.parents[j]].append(j)
    lines = []

    def body(j: int, depth: int):
        ind = "  " * depth
        name = m.names[j]
        P = m.jointPlacements[j]
        R = P.rotation
        axis = joint_axis(m.joints[j])
        if held[name]:
            R = R @ pin.AngleAxis(posture[name], axis).matrix()
        lines.append(f'{ind}<body name={quoteattr(body_name(arm.name, name))} pos="{_fmt(P.translation)}" '
                     f'quat="{_quat(R)}">')
        lines.append(f"{ind}  {_inertial(m.inertias[j])}")
        if not held[name]:
            jl = arm.joints[arm.joint_names.index(name)]
            lines.append(f'{ind}  <joint name={quoteattr(name)} type="hinge" axis="{_fmt(axis)}" '
                         f'range="{jl.lower!r} {jl.upper!r}" limited="true"/>')
        ends = [m.jointPlacements[c].translation for c in children[j]]
        ends += [f.placement.translation for f in m.frames
                 if f.parentJoint == j and f.name == f"{arm.name}_tool"]
        for e in ends:
            if np.linalg.norm(e) > 1e-6:
                lines.append(f'{ind}  <geom type="capsule" fromto="0 0 0 {_fmt(e)}" size="{radius!r}" '
                             f'rgba="0.55 0.6 0.7 1"/>')
        tool = m.frames[am.tool]
        if tool.parentJoint == j:
            lines.append(f'{ind}  <site name={quoteattr(tool_site(arm.name))} pos="{_fmt(tool.placement.translation)}" '
                         f'quat="{_quat(tool.placement.rotation)}" size="{radius * 0.6!r}"/>')
        for c in children[j]:
            body(c, depth + 1)
        lines.append(f"{ind}</body>")

    for j in children[0]:
        body(j, 2)
    return lines


def actuated(chain: Chain) -> list[tuple[int, int, str]]:
    """(arm index, joint index in the arm, joint name) of every simulated
    hinge, in model order: the arms' joints that are not held."""
    return [(a, i, j.name) for a, am in enumerate(chain.arms)
            for i, j in enumerate(am.spec.joints) if not am.spec.held[i]]


def mjcf(chain: Chain, settings: SolverSettings = SolverSettings()) -> str:
    """The MJCF text of the system (see the module's docstring)."""
    system = chain.system
    reach = max(am.reach for am in chain.arms)
    radius = max(0.01, 0.03 * reach)
    obj = system.object
    I = obj.inertia
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    s = settings
    out = [f"<mujoco model={quoteattr(system.name)}>",
           '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
           f'  <option timestep="{s.timestep!r}" gravity="{_fmt(system.gravity)}" integrator="{s.integrator}" '
           f'iterations="{s.iterations}" tolerance="{s.tolerance!r}" jacobian="dense" cone="elliptic"/>',
           '  <default><geom contype="0" conaffinity="0" group="1"/>'
           f'<equality solref="{_fmt(s.solref)}" solimp="{_fmt(s.solimp)}"/></default>',
           "  <worldbody>",
           '    <light pos="0 0 3" dir="0 0 -1" directional="true"/>']
    for a in range(len(chain.arms)):
        out += _arm_xml(chain, a, radius)
    out.append(f'    <body name="{OBJECT_BODY}">')
    out.append('      <freejoint name="object"/>')
    out.append(f'      <inertial pos="0 0 0" mass="{obj.mass!r}" fullinertia="{_fmt(full)}"/>')
    out.append(f'      <geom type="sphere" size="{radius * 1.5!r}" rgba="0.9 0.5 0.2 1"/>')
    for g in system.grasps:
        out.append(f'      <site name={quoteattr(grasp_site(g.arm))} pos="{_fmt(g.pose[:3, 3])}" '
                   f'quat="{_quat(g.pose[:3, :3])}" size="{radius * 0.5!r}"/>')
    out.append("    </body>")
    out.append("  </worldbody>")
    out.append("  <equality>")
    for g in system.grasps:
        kind = "weld" if g.type == "rigid" else "connect"
        out.append(f'    <{kind} name={quoteattr("grasp_" + g.arm)} site1={quoteattr(grasp_site(g.arm))} '
                   f'site2={quoteattr(tool_site(g.arm))}/>')
    out.append("  </equality>")
    out.append("  <actuator>")
    for a, i, name in actuated(chain):
        e = chain.arms[a].spec.joints[i].effort
        out.append(f'    <motor name={quoteattr(name)} joint={quoteattr(name)} gear="1" ctrlrange="{-e!r} {e!r}"/>')
    out.append("  </actuator>")
    out.append("</mujoco>")
    return "\n".join(out) + "\n"
