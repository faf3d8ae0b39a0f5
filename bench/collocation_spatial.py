"""Reference for the benchmark's spatial rows: minimum-time direct
collocation of a spatial closed chain (two URDF arms, rigid grasps) with
casadi + IPOPT, the internal wrenches free, independent of the planner's
method. The spatial counterpart of ``collocation.py`` (same transcription
and convergence rule, its own grids: ``collocation.converged(...,
grids=GRIDS, transcription=solve)``).

Model (``SpatialArm``): each arm's kinematics and recursive Newton-Euler
dynamics written in casadi from its pinocchio model (joint placements,
revolute axes, link inertias, gravity; the locked joints of the URDF
reduction are in the placements already); ``check_against_pinocchio`` holds
the tool pose, the tool Jacobian (LOCAL_WORLD_ALIGNED), its drift and the
torques to pinocchio's (rnea) to 1e-10.

Formulation (N intervals, trapezoidal collocation, ``collocation.trapezoid``):
- the reference arm's free joints q1, qd1 are states, qdd1 controls;
- the other arm's free joints q2, qd2, qdd2 are algebraic, tied to arm 1 by
  the closure at position (tool position, and the rotation's skew part:
  3 + 3 equations), velocity and acceleration level at every node (the
  grasp Jacobians are square: 6 free joints, rigid grasps);
- held joints (``hold:`` in the system file) stay at their posture;
- the grasp wrenches w (force and moment at each tool point, world frame,
  applied on the object) are free with the object's Newton-Euler equations
  about its centre of mass: the load distribution is whatever helps most;
- joint torques Gamma_a = rnea_a(q, qd, qdd) + J_a^T w_a (every joint, held
  ones too), limits on |qd|, |qdd|, |Gamma| (torques: dynamic mode) and the
  joint ranges at every node; start and goal at rest (the plan's joints);
  objective T. Collision geometry is not modelled: the optimum is a
  relaxation of the planner's problem (a lower bound of its optimum);
  the benchmark measures the clearance of its motion
  (``bench_planner.solution_clearance``).
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np

import collocation
from coop_dynamics.model import joint_axis


# Grids: the torque- and acceleration-limited spatial optimum converges fast
# (T(N) - T* ~ 1/N^2): N = 30 -> 60 lowers T by 0.08 % on both presets and
# N = 60 -> 120 by 0.02 % on the UR5 pair (31 s a solve; Baxter's N = 120
# takes minutes): the finest grid N = 60 is the reference.
GRIDS = (30, 60)


def _rotation(axis: np.ndarray, q):
    """Rotation matrix (casadi) by angle q about a unit axis (Rodrigues)."""
    k = ca.DM(axis)
    K = ca.vertcat(ca.horzcat(0, -k[2], k[1]), ca.horzcat(k[2], 0, -k[0]), ca.horzcat(-k[1], k[0], 0))
    return ca.DM.eye(3) + ca.sin(q) * K + (1 - ca.cos(q)) * ca.mtimes(K, K)


def _vee_skew(R):
    """The skew part of R as a 3-vector: zero iff R is a rotation by 0 (or pi)."""
    return 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])


class SpatialArm:
    """Symbolic kinematics and dynamics of one arm (casadi SX) from its
    pinocchio model, by recursions over its joints (world coordinates):

    motion(q, qd, qdd) -> (p (3,), R (3, 3), V (6,), A (6,)): the tool
    frame's position and rotation, its twist (linear velocity of the tool
    origin, angular velocity) and classical acceleration, world axes
    (pinocchio's LOCAL_WORLD_ALIGNED; J = dV/dqd, drift = A at qdd = 0);
    rnea(q, qd, qdd) -> (n,) N.m, gravity included."""

    def __init__(self, am):
        self.am, self.n = am, am.n
        q, qd, qdd = (ca.SX.sym(s, self.n) for s in ("q", "qd", "qdd"))
        m, f = am.model, am.model.frames[am.tool]
        self.R, self.p, self.z = self._placements(m, q)
        w, dw, v, a = self._forward(m, qd, qdd, ca.DM.zeros(3))
        j = f.parentJoint
        R = ca.mtimes(self.R[j], ca.DM(f.placement.rotation))
        d = ca.mtimes(self.R[j], ca.DM(f.placement.translation))
        V = ca.vertcat(v[j] + ca.cross(w[j], d), w[j])
        A = ca.vertcat(a[j] + ca.cross(dw[j], d) + ca.cross(w[j], ca.cross(w[j], d)), dw[j])
        self.motion = ca.Function("motion", [q, qd, qdd], [self.p[j] + d, R, V, A])
        self.J = ca.Function("J", [q], [ca.jacobian(V, qd)])
        self.rnea = ca.Function("rnea", [q, qd, qdd], [self._rnea(m, qd, qdd)])

    def _placements(self, m, q):
        """Per joint j: world rotation R[j] and origin p[j] of its frame, and
        its axis z[j] (world)."""
        R, p, z = {0: ca.DM.eye(3)}, {0: ca.DM.zeros(3)}, {}
        for j in range(1, m.njoints):
            lam, Mj = m.parents[j], m.jointPlacements[j]
            Rj = ca.mtimes(R[lam], ca.DM(Mj.rotation))
            p[j] = p[lam] + ca.mtimes(R[lam], ca.DM(Mj.translation))
            axis = joint_axis(m.joints[j])
            z[j] = ca.mtimes(Rj, ca.DM(axis))
            R[j] = ca.mtimes(Rj, _rotation(axis, q[m.joints[j].idx_v]))
        return R, p, z

    def _forward(self, m, qd, qdd, base_acc):
        """Forward pass: per joint the angular velocity w and acceleration dw
        of its body, the velocity v and acceleration a of its origin (on the
        axis), the base accelerating at ``base_acc`` (-g for dynamics)."""
        w, dw, v, a = {0: ca.DM.zeros(3)}, {0: ca.DM.zeros(3)}, {0: ca.DM.zeros(3)}, {0: base_acc}
        for j in range(1, m.njoints):
            lam, k = m.parents[j], m.joints[j].idx_v
            d = self.p[j] - self.p[lam]
            v[j] = v[lam] + ca.cross(w[lam], d)
            a[j] = a[lam] + ca.cross(dw[lam], d) + ca.cross(w[lam], ca.cross(w[lam], d))
            w[j] = w[lam] + self.z[j] * qd[k]
            dw[j] = dw[lam] + self.z[j] * qdd[k] + ca.cross(w[lam], self.z[j] * qd[k])
        return w, dw, v, a

    def _rnea(self, m, qd, qdd):
        """Recursive Newton-Euler: the forward pass with gravity as the base's
        acceleration -g, each body's force and moment about its COM, the
        backward pass of forces f and moments n about each joint origin;
        tau_j = z_j . n_j (+ the rotor's armature)."""
        w, dw, _, a = self._forward(m, qd, qdd, -ca.DM(np.asarray(m.gravity.linear)))
        f, n = {}, {}
        tau = ca.SX.zeros(self.n)
        for j in range(m.njoints - 1, 0, -1):
            I, R = m.inertias[j], self.R[j]
            r = ca.mtimes(R, ca.DM(I.lever))                                 # origin -> COM
            Iw = ca.mtimes(ca.mtimes(R, ca.DM(I.inertia)), R.T)              # about the COM, world axes
            F = I.mass * (a[j] + ca.cross(dw[j], r) + ca.cross(w[j], ca.cross(w[j], r)))
            f[j] = F
            n[j] = ca.mtimes(Iw, dw[j]) + ca.cross(w[j], ca.mtimes(Iw, w[j])) + ca.cross(r, F)
            for c in range(j + 1, m.njoints):                                # children, done already
                if m.parents[c] == j:
                    f[j] = f[j] + f[c]
                    n[j] = n[j] + n[c] + ca.cross(self.p[c] - self.p[j], f[c])
            k = m.joints[j].idx_v
            tau[k] = ca.dot(self.z[j], n[j]) + m.armature[k] * qdd[k]
        return tau


def check_against_pinocchio(chain, rng=np.random.default_rng(0), samples=5) -> dict:
    """Largest differences to pinocchio over random states: tool position (m),
    rotation (entries), Jacobian, drift and rnea torques (N.m)."""
    import pinocchio as pin
    from coop_dynamics.model import LWA
    err = dict.fromkeys(("position", "rotation", "jacobian", "drift", "torque"), 0.0)
    for am in chain.arms:
        arm, m, d = SpatialArm(am), am.model, am.data
        for _ in range(samples):
            q, qd, qdd = rng.uniform(-2, 2, (3, am.n))
            pin.forwardKinematics(m, d, q, qd, np.zeros(am.n))
            pin.computeJointJacobians(m, d, q)
            pin.updateFramePlacements(m, d)
            ref = {"position": d.oMf[am.tool].translation, "rotation": d.oMf[am.tool].rotation,
                   "jacobian": pin.getFrameJacobian(m, d, am.tool, LWA),
                   "drift": pin.getFrameClassicalAcceleration(m, d, am.tool, LWA).vector,
                   "torque": pin.rnea(m, d, q, qd, qdd)}
            p, R, _, A = arm.motion(q, qd, np.zeros(am.n))
            sym = {"position": p, "rotation": R, "jacobian": arm.J(q), "drift": A,
                   "torque": arm.rnea(q, qd, qdd)}
            for k in err:
                err[k] = max(err[k], float(np.abs(np.array(sym[k]).reshape(np.shape(ref[k])) - ref[k]).max()))
    return err


def node_function(chain, arms, held_values):
    """One node of the transcription as an SX function of the free joints of
    both arms (q, qd, qdd of the reference arm, then of the other) and the
    stacked grasp wrenches w (12,): the closure residuals (18,), the object's
    Newton-Euler residual (6,) and every joint's torque (per arm, n_a)."""
    system, ref = chain.system, chain.ref
    other = 1 - ref
    order = (ref, other)
    free = [np.flatnonzero(~am.spec.held) for am in chain.arms]
    sym = {}
    full = {}
    for a in order:
        n, k = chain.arms[a].n, len(free[a])
        sym[a] = [ca.SX.sym(f"{s}{a}", k) for s in ("q", "qd", "qdd")]
        q_full, qd_full, qdd_full = ca.SX(ca.DM(held_values[a])), ca.SX.zeros(n), ca.SX.zeros(n)
        for i, col in enumerate(free[a]):
            q_full[col], qd_full[col], qdd_full[col] = sym[a][0][i], sym[a][1][i], sym[a][2][i]
        full[a] = (q_full, qd_full, qdd_full)
    w = ca.SX.sym("w", 12)
    kin = {a: arms[a].motion(*full[a]) for a in order}             # p, R, V, A of each tool
    T_OE = chain.grasp_offsets
    p1, R1, V1, A1 = kin[ref]
    Ro = ca.mtimes(R1, ca.DM(T_OE[ref][:3, :3]).T)                  # the object's orientation
    wo, dwo = V1[3:], A1[3:]

    def carried(r):
        """Velocity and acceleration of the object's point p1 + r (world)."""
        return V1[:3] + ca.cross(wo, r), A1[:3] + ca.cross(dwo, r) + ca.cross(wo, ca.cross(wo, r))

    r_c = -ca.mtimes(Ro, ca.DM(T_OE[ref][:3, 3]))                   # tool 1 -> centre of mass C
    po = p1 + r_c
    r_t = r_c + ca.mtimes(Ro, ca.DM(T_OE[other][:3, 3]))            # tool 1 -> the other tool's target
    (vt, at), (_, ao) = carried(r_t), carried(r_c)
    Rt = ca.mtimes(Ro, ca.DM(T_OE[other][:3, :3]))
    p2, R2, V2, A2 = kin[other]
    closure = ca.vertcat(p2 - (p1 + r_t), _vee_skew(ca.mtimes(Rt.T, R2)), V2 - ca.vertcat(vt, wo),
                         A2 - ca.vertcat(at, dwo))
    # the object's Newton-Euler equations about C, grasp wrenches w_a = (f_a, n_a) at the tool points
    obj = system.object
    Iw = ca.mtimes(ca.mtimes(Ro, ca.DM(obj.inertia)), Ro.T)
    force = obj.mass * (ao - ca.DM(np.asarray(system.gravity)))
    moment = ca.mtimes(Iw, dwo) + ca.cross(wo, ca.mtimes(Iw, wo))
    wa = {ref: w[:6], other: w[6:]}
    fsum = wa[ref][:3] + wa[other][:3]
    nsum = sum((wa[a][3:] + ca.cross(kin[a][0] - po, wa[a][:3]) for a in order), ca.DM.zeros(3))
    newton = ca.vertcat(fsum - force, nsum - moment)
    taus = [arms[a].rnea(*full[a]) + ca.mtimes(arms[a].J(full[a][0]).T, wa[a]) for a in (0, 1)]
    inputs = sym[ref] + sym[other] + [w]
    return ca.Function("node", inputs, [closure, newton, taus[0], taus[1]]), free


def solve(planner, plan, N: int = GRIDS[-1], torque_limits: bool | None = None,
          max_iter: int = 3000, return_solution: bool = False):
    """Minimum T by collocation for a spatial plan's scenario (start, goal and
    the other arm's IK branch from the plan). Returns (T, wall time s, IPOPT
    status), with ``return_solution`` also each arm's (Q, Qd, Qdd) at the
    nodes (system order, every joint)."""
    t0 = time.perf_counter()
    chain = planner.chain(plan.system)
    if chain.system.planar or any(g.type != "rigid" for g in chain.system.grasps):
        raise ValueError("collocation_spatial models spatial chains with two rigid grasps")
    dynamic = plan.mode == "dynamic" if torque_limits is None else torque_limits
    ref, other = chain.ref, 1 - chain.ref
    arms = [SpatialArm(am) for am in chain.arms]
    held_values = [np.asarray(plan.Q[a][0], dtype=float) for a in (0, 1)]
    node, free = node_function(chain, arms, held_values)
    nodes = node.map(N + 1)

    opti = ca.Opti()
    T = opti.variable()
    var = {a: [opti.variable(len(free[a]), N + 1) for _ in range(3)] for a in (ref, other)}
    W = opti.variable(12, N + 1)
    opti.subject_to(T >= 1e-3)
    collocation.trapezoid(opti, T, N, *var[ref])
    closure, newton, tau0, tau1 = nodes(*var[ref], *var[other], W)
    opti.subject_to(ca.vec(closure) == 0)
    opti.subject_to(ca.vec(newton) == 0)
    for a, tau in ((0, tau0), (1, tau1)):
        spec, f = chain.arms[a].spec, free[a]
        Q, Qd, Qdd = var[a]
        opti.subject_to(opti.bounded(spec.limits("lower")[f, None], Q, spec.limits("upper")[f, None]))
        v = spec.limits("velocity")[f, None]
        opti.subject_to(opti.bounded(-v, Qd, v))
        acc = spec.limits("acceleration")[f, None]
        if np.all(np.isfinite(acc)):
            opti.subject_to(opti.bounded(-acc, Qdd, acc))
        if dynamic:
            eff = spec.limits("effort")[:, None]
            opti.subject_to(opti.bounded(-eff, tau, eff))
    Q1, Qd1, _ = var[ref]
    collocation.at_rest(opti, Q1, Qd1, plan.Q[ref][0][free[ref]], plan.Q[ref][-1][free[ref]])
    opti.minimize(T)
    Qg, Qdg, Qddg, dyn = collocation.plan_guess(planner, plan, N)    # the plan (or a plan-like guess)
    opti.set_initial(T, plan.T)
    for a in (0, 1):
        for v, val in zip(var[a], (Qg[a], Qdg[a], Qddg[a])):
            opti.set_initial(v, val[:, free[a]].T)
    opti.set_initial(W, np.hstack([dyn.wrench[ref], dyn.wrench[other]]).T)
    sol, T_opt, status = collocation.run_ipopt(opti, T, max_iter)
    elapsed = time.perf_counter() - t0
    if not return_solution:
        return T_opt, elapsed, status
    traj = []
    for a in (0, 1):                # every joint, held ones at their posture and at rest
        n = chain.arms[a].n
        out = [np.tile(held_values[a], (N + 1, 1)), np.zeros((N + 1, n)), np.zeros((N + 1, n))]
        for o, v in zip(out, var[a]):
            o[:, free[a]] = np.array(sol.value(v)).reshape(len(free[a]), -1).T
        traj.append(tuple(out))
    return T_opt, elapsed, status, traj
