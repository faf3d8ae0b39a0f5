"""Reference for the benchmark: minimum-time direct collocation of a planar
closed chain with casadi + IPOPT, the internal forces free (the physical
limit of the task for its limits), independent of the planner's method.

Formulation (N intervals, trapezoidal collocation):
- the reference arm's joints q1 and rates qd1 are states, its accelerations
  qdd1 controls, integrated over h = T / N;
- the other arm's q2, qd2, qdd2 are algebraic variables tied to arm 1 by the
  closure at position, velocity and acceleration level at every node (so the
  two arms always hold one object);
- the grasp wrenches w are free variables at every node with G w = W_obj
  (the object's Newton-Euler equations): the load distribution is whatever
  helps most;
- joint torques Gamma_a = M_a qdd_a + h_a + J_a^T w_a from a symbolic planar
  Lagrangian (checked against pinocchio's rnea by ``check_against_pinocchio``);
- limits on |qd|, |qdd|, |Gamma| at every node (torques: dynamic mode only),
  joint ranges; start and goal poses at rest; objective T.
Initialised from the planner's plan (or any plan-like guess). Limits hold at
the nodes (not between).

Convergence (``converged``): T(N) of a grid is an upper estimate that falls as
N grows. Where only velocities are limited the optimum jumps to full speed at
the ends, which a grid can only approach within about a step: T(N) - T* ~ 1/N,
and the extrapolated limit 2 T(2N) - T(N) is reported beside the finest grid's
T. Where accelerations are bounded (acceleration or torque limits) T(N)
converges faster. ``double_integrator`` solves the textbook case with the
same transcription (``trapezoid``): the reference's own test.
"""
from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from coop_dynamics.closed_chain import inverse_dynamics


def _rot(a):
    return ca.vertcat(ca.horzcat(ca.cos(a), -ca.sin(a)), ca.horzcat(ca.sin(a), ca.cos(a)))


def _yaw(T):
    return math.atan2(T[1, 0], T[0, 0])


class PlanarArm:
    """Symbolic kinematics and dynamics of one planar arm (casadi SX)."""

    def __init__(self, spec, gravity):
        self.spec, self.n = spec, spec.n
        q, qd = ca.SX.sym("q", self.n), ca.SX.sym("qd", self.n)
        base = spec.base
        phi = _yaw(base)
        p = ca.DM(base[:2, 3])
        V, coms, omegas = 0, [], []
        for i, link in enumerate(spec.links):
            phi = phi + q[i]
            com = p + ca.mtimes(_rot(phi), ca.DM(link.com[:2]))
            coms.append(com)
            omegas.append(phi)
            V = V - link.mass * (gravity[0] * com[0] + gravity[1] * com[1])
            p = p + link.length * ca.vertcat(ca.cos(phi), ca.sin(phi))
        tool = spec.tool
        tool_p = p + ca.mtimes(_rot(phi), ca.DM(tool[:2, 3]))
        self.pose_expr = ca.vertcat(tool_p, phi + _yaw(tool))            # x, y, theta of the tool
        M = ca.SX.zeros(self.n, self.n)
        for link, com, om in zip(spec.links, coms, omegas):
            Jc = ca.jacobian(com, q)
            Jw = ca.jacobian(om, q)
            M = M + link.mass * ca.mtimes(Jc.T, Jc) + link.izz * ca.mtimes(Jw.T, Jw)
        Mqd = ca.mtimes(M, qd)
        kin = 0.5 * ca.dot(qd, Mqd)
        h = ca.mtimes(ca.jacobian(Mqd, q), qd) - ca.gradient(kin, q) + ca.gradient(V, q)
        J = ca.jacobian(self.pose_expr, q)
        drift = ca.mtimes(ca.jacobian(ca.mtimes(J, qd), q), qd)
        self.pose = ca.Function("pose", [q], [self.pose_expr])
        self.M = ca.Function("M", [q], [M])
        self.h = ca.Function("h", [q, qd], [h])
        self.J = ca.Function("J", [q], [J])
        self.drift = ca.Function("drift", [q, qd], [drift])


def check_against_pinocchio(chain, rng=np.random.default_rng(0), samples=5) -> float:
    """Largest |Gamma_symbolic - rnea| over random states (N.m)."""
    import pinocchio as pin
    err = 0.0
    for am in chain.arms:
        arm = PlanarArm(am.spec, chain.system.gravity)
        for _ in range(samples):
            q, qd, qdd = rng.uniform(-2, 2, (3, am.n))
            ref = pin.rnea(am.model, am.data, q, qd, qdd)
            sym = np.array(arm.M(q) @ qdd + arm.h(q, qd)).ravel()
            err = max(err, float(np.abs(sym - ref).max()))
    return err


GRIDS = (60, 120, 240)
IPOPT = {"print_level": 0, "tol": 1e-8, "acceptable_tol": 1e-6, "sb": "yes"}
MAX_CPU_S = 150.0          # a solve still running then has not converged (its status says so)


def trapezoid(opti, T, N, Q, Qd, Qdd):
    """Trapezoidal collocation of q' = qd, qd' = qdd over N intervals of T / N."""
    h = T / N
    for k in range(N):
        opti.subject_to(Q[:, k + 1] - Q[:, k] == h / 2 * (Qd[:, k] + Qd[:, k + 1]))
        opti.subject_to(Qd[:, k + 1] - Qd[:, k] == h / 2 * (Qdd[:, k] + Qdd[:, k + 1]))


def at_rest(opti, Q, Qd, start, goal) -> None:
    """Start and goal at rest: the first and last nodes of Q at the joints
    start and goal (rad), of Qd zero."""
    last = Q.shape[1] - 1
    opti.subject_to(Q[:, 0] == start)
    opti.subject_to(Q[:, last] == goal)
    opti.subject_to(Qd[:, 0] == 0)
    opti.subject_to(Qd[:, last] == 0)


def run_ipopt(opti, T, max_iter: int = 3000):
    """Solve opti by IPOPT (``IPOPT``, at most max_iter iterations and
    MAX_CPU_S): (its solution, or the last iterate's values where it did
    not converge; T there, NaN if not converged; the status). IPOPT's own
    times are recorded (``opti.stats()``: t_wall_total, the solve without
    building the NLP)."""
    opti.solver("ipopt", {"print_time": False, "record_time": True},
                {**IPOPT, "max_iter": max_iter, "max_cpu_time": MAX_CPU_S})
    try:
        sol = opti.solve()
        return sol, float(sol.value(T)), "solved"
    except RuntimeError:           # not converged: no T (the status says why)
        return opti.debug, math.nan, opti.return_status()


def plan_guess(planner, plan, N: int):
    """The initial guess from a plan: per arm (Q, Qd, Qdd) at the N + 1
    nodes over [0, plan.T] and their closed-chain inverse dynamics (its
    grasp wrenches)."""
    Qg, Qdg, Qddg, _ = planner.resample(plan, np.linspace(0, plan.T, N + 1))
    return Qg, Qdg, Qddg, inverse_dynamics(planner.chain(plan.system), Qg, Qdg, Qddg)


def double_integrator(d: float, N: int, v_max: float = math.inf, a_max: float = math.inf):
    """Minimum T moving one joint by ``d`` from rest to rest under |qd| <=
    v_max, |qdd| <= a_max, transcribed like the closed chain. (T, status)."""
    opti = ca.Opti()
    T = opti.variable()
    Q, Qd, Qdd = (opti.variable(1, N + 1) for _ in range(3))
    opti.subject_to(T >= 1e-4)
    trapezoid(opti, T, N, Q, Qd, Qdd)
    if math.isfinite(v_max):
        opti.subject_to(opti.bounded(-v_max, Qd, v_max))
    if math.isfinite(a_max):
        opti.subject_to(opti.bounded(-a_max, Qdd, a_max))
    opti.subject_to(Q[0] == 0)
    opti.subject_to(Q[N] == d)
    opti.subject_to(Qd[0] == 0)
    opti.subject_to(Qd[N] == 0)
    opti.minimize(T)
    T0 = 2 * d / (v_max if math.isfinite(v_max) else math.sqrt(a_max * d))
    opti.set_initial(T, T0)
    lam = np.linspace(0, 1, N + 1)
    opti.set_initial(Q, d * (3 * lam ** 2 - 2 * lam ** 3))
    return run_ipopt(opti, T)[1:]


def velocity_only(chain, dynamic: bool) -> bool:
    """True when no limit bounds the accelerations (no acceleration limit on
    any joint, no torque limit): the optimum's error on a grid is ~ 1/N."""
    bounded = any(np.any(np.isfinite(am.spec.limits("acceleration"))) for am in chain.arms)
    return not bounded and not dynamic


def converged(planner, plan, guesses: dict, grids=GRIDS, torque_limits: bool | None = None,
              transcription=None) -> dict:
    """The collocation on each grid of ``grids``, started from
    ``guesses['plan']`` (the planner's plan), and on the finest grid also from
    every other start of ``guesses`` ({name: plan-like}, e.g. the straight
    path). Per grid: T of the best start that converged (None if none did),
    each start's status, and the time of the solve from
    ``guesses['straight']`` where it ran and converged. On top: ``T`` (the
    finest grid's), ``T_extrapolated`` (from the two finest grids, T(N) = T* +
    c / N: velocity-only problems), ``reference`` and ``T_reference`` (what a
    gap should be taken against), ``converged_starts`` / ``tried_starts``,
    and ``solution``: each arm's (Q, Qd, Qdd) at the finest grid's nodes.
    ``transcription``: the solve per grid and start (default this module's
    planar ``solve``; ``collocation_spatial.solve`` for URDF arms)."""
    run = transcription or solve
    chain = planner.chain(plan.system)
    dynamic = plan.mode == "dynamic" if torque_limits is None else torque_limits
    per_grid, best = [], (math.inf, None)
    for N in grids:
        starts = guesses if N == grids[-1] else {"plan": guesses["plan"]}
        statuses, Ts, times = {}, {}, {}
        for name, guess in starts.items():
            T, wall, status, traj = run(planner, guess, N=N, torque_limits=dynamic, return_solution=True)
            statuses[name] = status
            if status == "solved":
                Ts[name], times[name] = T, wall
                if N == grids[-1] and T < best[0]:
                    best = (T, traj)
        per_grid.append({"N": N, "T": min(Ts.values()) if Ts else None, "status": statuses,
                         "time_s": times.get("straight"), "T_per_start": Ts})
    finest = per_grid[-1]["T"]
    out = {"grids": per_grid, "T": finest, "T_extrapolated": None, "solution": best[1],
           "converged_starts": sum(len(g["T_per_start"]) for g in per_grid),
           "tried_starts": sum(len(g["status"]) for g in per_grid)}
    if velocity_only(chain, dynamic) and len(per_grid) >= 2 and per_grid[-2]["T"] and finest:
        n1, n2 = per_grid[-2]["N"], per_grid[-1]["N"]
        out["T_extrapolated"] = (n2 * finest - n1 * per_grid[-2]["T"]) / (n2 - n1)
    out["reference"] = ("extrapolated" if out["T_extrapolated"] is not None
                        else f"N={per_grid[-1]['N']}" if finest else None)
    out["T_reference"] = out["T_extrapolated"] if out["T_extrapolated"] is not None else finest
    return out


def solve(planner, plan, N: int = GRIDS[-1], torque_limits: bool | None = None, max_iter: int = 3000,
          return_solution: bool = False, ipopt: dict | None = None):
    """Minimum T by collocation for a plan's scenario (start, goal, branches
    from the plan). Returns (T, wall time s, IPOPT status), and with
    ``return_solution`` also each arm's (Q, Qd, Qdd) at the nodes. The wall
    time includes building the NLP; ``ipopt`` (a dict, if given) receives
    IPOPT's own: ``t_wall_total`` (s) and ``iter_count``."""
    t0 = time.perf_counter()
    chain = planner.chain(plan.system)
    system = chain.system
    dynamic = plan.mode == "dynamic" if torque_limits is None else torque_limits
    ref = chain.ref
    other = 1 - ref
    arms = [PlanarArm(am.spec, system.gravity) for am in chain.arms]
    rows = [list(r) for r in chain.grasp_rows]                  # 0, 1 (, 5 = theta)
    prow = [[{0: 0, 1: 1, 5: 2}[r] for r in rr] for rr in rows]  # rows of (x, y, theta)
    rotates = system.object_rotates
    obj = system.object
    offs = [np.array([g.pose[0, 3], g.pose[1, 3], _yaw(g.pose)]) for g in system.grasps]
    g_vec = np.asarray(system.gravity)[:2]

    def object_of(p1):
        """Object (x, y, theta) from the reference arm's tool pose."""
        th = p1[2] - offs[ref][2] if rotates else 0
        c = p1[:2] - ca.mtimes(_rot(th), ca.DM(offs[ref][:2]))
        return ca.vertcat(c, th)

    def grasp_of(c, a):
        th = c[2] + offs[a][2]
        return ca.vertcat(c[:2] + ca.mtimes(_rot(c[2]), ca.DM(offs[a][:2])), th)

    n1, n2 = chain.arms[ref].n, chain.arms[other].n
    # symbolic object motion from arm ref
    q, qd, qdd = ca.SX.sym("q", n1), ca.SX.sym("qd", n1), ca.SX.sym("qdd", n1)
    c = object_of(arms[ref].pose(q))
    Jc = ca.jacobian(c, q)
    cdot = ca.mtimes(Jc, qd)
    cdd = ca.mtimes(Jc, qdd) + ca.mtimes(ca.jacobian(cdot, q), qd)
    target = grasp_of(c, other)
    Jt = ca.jacobian(target, q)
    tdot = ca.mtimes(Jt, qd)
    tdd = ca.mtimes(Jt, qdd) + ca.mtimes(ca.jacobian(tdot, q), qd)
    obj_fn = ca.Function("obj", [q, qd, qdd], [c, cdot, cdd])
    tgt_fn = ca.Function("tgt", [q, qd, qdd], [target, tdot, tdd])

    opti = ca.Opti()
    T = opti.variable()
    Q1, Qd1, Qdd1 = (opti.variable(n1, N + 1) for _ in range(3))
    Q2, Qd2, Qdd2 = (opti.variable(n2, N + 1) for _ in range(3))
    m = sum(len(r) for r in rows)
    Wv = opti.variable(m, N + 1)
    opti.subject_to(T >= 1e-3)
    trapezoid(opti, T, N, Q1, Qd1, Qdd1)
    Qs_var = {ref: (Q1, Qd1, Qdd1), other: (Q2, Qd2, Qdd2)}
    lims = {a: {f: am.spec.limits(f) for f in ("lower", "upper", "velocity", "acceleration", "effort")}
            for a, am in enumerate(chain.arms)}
    for k in range(N + 1):
        cc, cd, ccd = obj_fn(Q1[:, k], Qd1[:, k], Qdd1[:, k])
        tp, tv, ta = tgt_fn(Q1[:, k], Qd1[:, k], Qdd1[:, k])
        r2 = prow[other]
        p2 = arms[other].pose(Q2[:, k])
        J2 = arms[other].J(Q2[:, k])
        opti.subject_to(p2[r2] == tp[r2])
        opti.subject_to(ca.mtimes(J2, Qd2[:, k])[r2] == tv[r2])
        opti.subject_to((ca.mtimes(J2, Qdd2[:, k]) + arms[other].drift(Q2[:, k], Qd2[:, k]))[r2] == ta[r2])
        # object equations: sum of grasp wrenches = required wrench about C
        F = obj.mass * (ccd[:2] - ca.DM(g_vec))
        fsum, nsum, col = 0, 0, 0
        for a in range(2):
            ga = grasp_of(cc, a)
            f = Wv[col:col + 2, k]
            nsum = nsum + (ga[0] - cc[0]) * f[1] - (ga[1] - cc[1]) * f[0]
            if len(rows[a]) == 3:
                nsum = nsum + Wv[col + 2, k]
            fsum = fsum + f
            col += len(rows[a])
        opti.subject_to(fsum == F)
        if rotates:
            opti.subject_to(nsum == float(obj.inertia[2, 2]) * ccd[2])
        col = 0
        for a in range(2):
            Qa, Qda, Qdda = (v[:, k] for v in Qs_var[a])
            L = lims[a]
            opti.subject_to(opti.bounded(L["lower"], Qa, L["upper"]))
            opti.subject_to(opti.bounded(-L["velocity"], Qda, L["velocity"]))
            acc = L["acceleration"]
            if np.all(np.isfinite(acc)):
                opti.subject_to(opti.bounded(-acc, Qdda, acc))
            if dynamic:
                Ja = arms[a].J(Qa)[prow[a], :]
                wa = Wv[col:col + len(rows[a]), k]
                tau = ca.mtimes(arms[a].M(Qa), Qdda) + arms[a].h(Qa, Qda) + ca.mtimes(Ja.T, wa)
                opti.subject_to(opti.bounded(-L["effort"], tau, L["effort"]))
            col += len(rows[a])
    at_rest(opti, Q1, Qd1, plan.Q[ref][0], plan.Q[ref][-1])      # the plan's endpoints
    opti.minimize(T)
    Qg, Qdg, Qddg, dyn = plan_guess(planner, plan, N)            # initial guess: the planner's plan
    opti.set_initial(T, plan.T)
    for a in range(2):
        for var, val in zip(Qs_var[a], (Qg[a], Qdg[a], Qddg[a])):
            opti.set_initial(var, val.T)
    wg = np.hstack([dyn.wrench[a][:, rows[a]] for a in range(2)])
    opti.set_initial(Wv, wg.T)
    sol, T_opt, status = run_ipopt(opti, T, max_iter)
    elapsed = time.perf_counter() - t0
    if ipopt is not None:
        ipopt.update({k: opti.stats()[k] for k in ("t_wall_total", "iter_count")})
    if not return_solution:
        return T_opt, elapsed, status
    # per arm (system order) the joint trajectories at the N + 1 nodes: (Q, Qd, Qdd), each (N + 1, n)
    traj = [tuple(np.array(sol.value(v)).reshape(v.shape[0], -1).T for v in Qs_var[a]) for a in range(2)]
    return T_opt, elapsed, status, traj
