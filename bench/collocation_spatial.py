"""Reference for the benchmark's spatial rows: minimum-time direct
collocation of a spatial closed chain (two URDF arms, rigid grasps) with
casadi + IPOPT, the internal wrenches free, independent of the planner's
method. The spatial counterpart of ``collocation.py`` (same transcription
and convergence rule, its own grids: ``collocation.converged(...,
grids=GRIDS, transcription=solve)``).

Model (``coop_dynamics.symbolic_spatial.SpatialArm``, the one the planner's
compiled evaluator uses): each arm's kinematics and recursive Newton-Euler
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
from coop_dynamics.symbolic_spatial import SpatialArm, vee_skew


# Grids: the torque- and acceleration-limited spatial optimum converges fast
# (T(N) - T* ~ 1/N^2): N = 30 -> 60 lowers T by 0.08 % on both presets and
# N = 60 -> 120 by 0.02 % on the UR5 pair (31 s a solve; Baxter's N = 120
# takes minutes): the finest grid N = 60 is the reference.
GRIDS = (30, 60)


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
    closure = ca.vertcat(p2 - (p1 + r_t), vee_skew(ca.mtimes(Rt.T, R2)), V2 - ca.vertcat(vt, wo),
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
