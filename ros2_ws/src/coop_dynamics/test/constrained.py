"""The whole closed chain as one pinocchio model with loop-closure
constraints: what the physics tests check the suite's dynamics against by
constrained forward dynamics (test support, not the suite's hot path)."""
import numpy as np
import pinocchio as pin

from coop_dynamics.model import Chain, _se3


def closed_chain_model(chain: Chain):
    """One pinocchio model of the whole closed chain, for checks by
    constrained forward dynamics: both arms in one tree, the object fixed to
    the reference arm's last body, and the loop closed at every other arm's
    tool by a rigid (6D) or point (3D) ``RigidConstraintModel``. A point-mass
    object (``System.object_rotates`` False) gets no rotational inertia.
    Returns (model, constraint models); q and v are the arms' stacked in order."""
    model = pin.Model()
    model.gravity = pin.Motion(np.asarray(chain.system.gravity, dtype=float), np.zeros(3))
    last, tool_in_last = [], []
    for am in chain.arms:
        src = am.model
        offset = {0: 0}
        for j in range(1, src.njoints):
            jid = model.addJoint(offset[src.parents[j]], src.joints[j], src.jointPlacements[j],
                                 src.names[j])
            model.appendBodyToJoint(jid, src.inertias[j], pin.SE3.Identity())
            offset[j] = jid
        last.append(offset[src.njoints - 1])
        tool_in_last.append(src.frames[am.tool].placement)
    ref = chain.ref
    T_O_E = [_se3(T) for T in chain.grasp_offsets]
    obj = chain.system.object
    C_in_last = tool_in_last[ref] * T_O_E[ref].inverse()
    I = obj.inertia if chain.system.object_rotates else np.zeros((3, 3))
    model.appendBodyToJoint(last[ref], pin.Inertia(obj.mass, np.zeros(3), I), C_in_last)
    constraints = []
    for a, g in enumerate(chain.system.grasps):
        if a == ref:
            continue
        kind = pin.ContactType.CONTACT_6D if g.type == "rigid" else pin.ContactType.CONTACT_3D
        constraints.append(pin.RigidConstraintModel(
            kind, model, last[ref], C_in_last * T_O_E[a], last[a], tool_in_last[a],
            pin.ReferenceFrame.LOCAL))
    return model, constraints
