"""The method's own family at its optimum: the planner's spline family
solved by casadi + IPOPT with exact first derivatives (L-BFGS), the
internal wrench free at every sample. It separates what the planner's
search leaves (its T above this) from what the family itself costs (this
above the converged collocation of ``collocation.py``).

The family: the object coordinates c(lambda) = B(lambda) y, clamped cubic
splines through start, K interior knot values (the decision variables, in
the planner's knot box) and goal at the request's knot abscissae
(``coop_planner.spline.basis``), one time scale t = T lambda. Per sample of
a lambda grid (the planner's final grid by default: ``per_segment``
intervals per knot segment) the closed chain of ``coop_dynamics.symbolic``
(closed-form IK, q', q'', the torque-optimal split H / T^2 + G and the
torques E of the internal directions, all symbolic in c, c', c'') gives the
limits the planner keeps: |q'| <= T qd_max, |q''| <= T^2 qdd_max, in
dynamic mode |H / T^2 + G + E nu| <= 1 with nu free per sample (or, with
``squeeze="spline"``, the planner's own squeeze: clamped splines on the
knots), the elbow margin (``search.ELBOW_MARGIN``) and the joint ranges.
Variables: the knot values, u = 1 / T^2 (every limit is linear or
quadratic in it) and nu; objective: the largest u. Started from the
planner's plan (its knots, T and squeeze), a feasible point of the family.

Limits hold at the grid's samples (as the planner's final grid checks
them); ``check`` re-evaluates an optimum there by the numeric path
(pinocchio's dynamics, not the symbolic model it was solved with).
"""
from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from coop_dynamics import symbolic
from coop_dynamics.closure import fit_range, scenario_branches
from coop_planner.planner import FINAL_DENSITY, PLANNING_RULE, Defaults
from coop_planner.problem import ClosedChainProblem
from coop_planner.search import ELBOW_MARGIN
from coop_planner.spline import basis, dense_grid, knot_lambdas

# a warm start on the plan's active limits: a small initial barrier (0.1 pushed the start far inside and
# took 700 iterations back); L-BFGS: the exact Hessian reaches the same T (to 1e-9) at 2-3x the time
IPOPT = {"print_level": 0, "tol": 1e-9, "acceptable_tol": 1e-7, "max_iter": 3000, "sb": "yes",
         "mu_init": 1e-4, "hessian_approximation": "limited-memory"}


def _problem(planner, plan):
    """The plan's chain and its problem on the numeric path."""
    sc = planner.config.scenarios[plan.scenario]
    chain = planner.chain(sc.system)
    return chain, ClosedChainProblem(chain, plan.start, plan.goal, scenario_branches(chain, sc), PLANNING_RULE)


def optimum(planner, plan, per_segment: int = Defaults.per_segment * FINAL_DENSITY,
            knots: int | None = None, squeeze: str = "free") -> dict:
    """The family's minimum T for the plan's scenario, mode and knot
    spacing, with ``knots`` interior knots (the plan's by default; others
    start from the plan's path resampled at their abscissae). ``squeeze``:
    "free" (nu per sample) or "spline" (the planner's: nu_H u + nu_G, clamped
    cubic splines on the knots' abscissae, from nu = 0). Returns T,
    the IPOPT status, the solve's wall time, the knot values, the grid."""
    chain, p = _problem(planner, plan)
    K = plan.knots if knots is None else knots
    dynamic = plan.mode == "dynamic"
    lam = dense_grid(K, per_segment, plan.knot_spacing)
    B = [ca.DM(b) for b in basis(K, lam, spacing=plan.knot_spacing)]
    N, d = len(lam), p.dim
    f = symbolic.chain_function(symbolic.structure(chain, PLANNING_RULE))
    zs, br, n0, pp = (ca.SX.sym(n, f.size1_in(i)) for i, n in enumerate(("z", "b", "n0", "p")))
    outs = f(z=zs, branches=br, N0=n0, p=pp)
    names = ("q", "qp", "qpp", "H", "G", "E", "elbow")
    g = ca.Function("g", [zs, br, n0, pp], [outs[k] for k in names]).map(N, "serial")

    X = ca.SX.sym("knots", K, d)
    s = ca.SX.sym("s")                        # u = 1 / T^2 = s u0: every limit is linear or quadratic in it
    u0 = 1.0 / plan.T ** 2
    u = s * u0
    y = ca.vertcat(ca.DM(p.start).T, X, ca.DM(p.goal).T)
    Z = ca.horzcat(B[0] @ y, B[1] @ y, B[2] @ y).T                           # (3 d, N)
    branches, N0, numbers = (np.array(p.branches, float), p.N0.ravel(order="F"), symbolic.numbers(chain))
    q, qp, qpp, H, G, E, elbow = g(Z, branches, N0, numbers)
    n = q.shape[0]
    n_int = p.n_internal
    rows, lb, ub = [], [], []

    def limit(expr, lo, hi):
        rows.append(ca.vec(expr))
        lb.append(np.broadcast_to(lo, expr.shape).ravel(order="F"))
        ub.append(np.broadcast_to(hi, expr.shape).ravel(order="F"))
    limit((qp / p.qd_max[:, None]) ** 2 * u, -np.inf, 1.0)                   # |q'| / T <= qd_max
    finite = np.flatnonzero(np.isfinite(p.qdd_max)).tolist()
    if finite:                                                               # |q''| / T^2 <= qdd_max
        limit(qpp[finite, :] / p.qdd_max[finite, None] * u, -1.0, 1.0)
    limit((elbow / math.cos(ELBOW_MARGIN)) ** 2, -np.inf, 1.0)
    lo, hi = (np.concatenate([am.spec.limits(k) for am in chain.arms]) for k in ("lower", "upper"))
    knots0 = plan.knot_values if K == plan.knots else _resampled(planner, plan, K, p)
    z0 = _coords(B, p, knots0)
    at_start = g(z0, branches, N0, numbers)
    q_atan = np.array(at_start[0])                                                # (n, N), in (-pi, pi]
    q_fit = np.hstack([fit_range(am, q_atan[sl].T) for am, sl in zip(chain.arms, p.arm_slices)]).T
    shift = q_fit - q_atan             # the start's turns per sample (closure.fit_range), kept through the solve
    ranged = np.flatnonzero(np.isfinite(lo) & np.isfinite(hi)).tolist()
    if ranged:
        limit(q[ranged, :] + shift[ranged], lo[ranged, None], hi[ranged, None])
    variables, x0 = [ca.vec(X), s], [np.asarray(knots0).ravel(order="F"), [1.0]]
    lbx = [np.tile(p.lower, (K, 1)).ravel(order="F"), [1e-6]]
    ubx = [np.tile(p.upper, (K, 1)).ravel(order="F"), [1e6]]
    sigma = 1.0
    if dynamic:
        E0 = np.array(at_start[5])
        sigma = 1.0 / max(float(np.abs(E0).max()), 1e-12)     # nu = sigma nu_s: a unit moves psi by <= 1
        if squeeze == "free":                                  # nu_s: (n_int, N), one per sample
            nu_s = ca.SX.sym("nu", n_int, N)
            free, start = ca.vec(nu_s), _planned_squeeze(plan, lam, u0, n_int).T.ravel(order="F") / sigma
        else:                           # the planner's: nu = nu_H u + nu_G, clamped splines on the knots
            parts = ca.SX.sym("nu_parts", K + 2, 2 * n_int)
            nu_s = (ca.mtimes(B[0], parts[:, :n_int]) * u + ca.mtimes(B[0], parts[:, n_int:])).T
            free, start = ca.vec(parts), np.zeros((K + 2) * 2 * n_int)
        psi = H * u + G                                        # E per sample: n x n_int, column-major
        for j in range(n_int):
            psi = psi + sigma * E[j * n:(j + 1) * n, :] * ca.repmat(nu_s[j, :], n, 1)
        limit(psi, -1.0, 1.0)
        variables.append(free)
        x0.append(start)
        lbx.append(np.full(free.numel(), -np.inf))
        ubx.append(np.full(free.numel(), np.inf))
    w = ca.vertcat(*variables)
    nu_of = ca.Function("nu_of", [w], [sigma * nu_s if dynamic else ca.DM()])
    solver = ca.nlpsol("family", "ipopt", {"x": w, "f": -s, "g": ca.vertcat(*rows)}, {"ipopt": IPOPT, "print_time": False})
    t0 = time.perf_counter()
    sol = solver(x0=np.concatenate(x0), lbx=np.concatenate(lbx), ubx=np.concatenate(ubx),
                 lbg=np.concatenate(lb), ubg=np.concatenate(ub))
    wall = time.perf_counter() - t0
    status = solver.stats()["return_status"]
    xs = np.array(sol["x"]).ravel()
    ok = status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    T = 1.0 / math.sqrt(xs[K * d] * u0)
    nu = np.array(nu_of(xs)).T if dynamic else None
    return {"T": T if ok else math.nan, "status": status, "time_s": wall, "knots": K, "squeeze": squeeze,
            "knot_values": xs[:K * d].reshape(d, K).T, "nu": nu, "lam": lam, "N": N,
            "iterations": solver.stats()["iter_count"]}


def check(planner, plan, result) -> dict:
    """The family optimum ``result`` of ``optimum`` re-evaluated on its grid
    by the numeric path (closed-form IK, the grasp Jacobians, pinocchio's
    dynamics: ``ClosedChainProblem`` without the compiled function): the
    largest |qd| / qd_max, |qdd| / qdd_max and, with its nu, |tau| / limit
    over samples and joints (<= 1 where the solve kept its limits)."""
    chain, p = _problem(planner, plan)
    K, lam, T = result["knots"], result["lam"], result["T"]
    B = basis(K, lam, spacing=plan.knot_spacing)
    y = np.vstack([p.start, result["knot_values"], p.goal])
    dynamic = result["nu"] is not None
    s = p.samples(lam, B[0] @ y, B[1] @ y, B[2] @ y, dynamic=dynamic, internal=dynamic)
    out = {"velocity": float(np.max(np.abs(s.Qp) / T / p.qd_max)),
           "acceleration": float(np.max(np.abs(s.Qpp) / T ** 2 / p.qdd_max))}
    if dynamic:
        psi = s.H / T ** 2 + s.G + np.einsum("nji,ni->nj", s.E, result["nu"])
        out["torque"] = float(np.abs(psi).max())
    return out


def _planned_squeeze(plan, lam, u, n_int: int) -> np.ndarray:
    """The plan's internal wrench nu = nu_H u + nu_G (N, n_int) on lam (zeros
    where the plan squeezes nothing): a feasible start for the free nu."""
    if plan.internal is None:
        return np.zeros((len(lam), n_int))
    b = basis(plan.knots, lam, spacing=plan.knot_spacing)[0]
    return b @ (plan.internal[0] * u + plan.internal[1])


def _coords(B, p, knots) -> np.ndarray:
    """z = (c, c', c'') (3 d, N) of knot values (K, d)."""
    y = np.vstack([p.start, knots, p.goal])
    return np.hstack([np.array(b) @ y for b in B]).T


def _resampled(planner, plan, K: int, p) -> np.ndarray:
    """The plan's path at another knot count's abscissae (K, d): a start."""
    lam = knot_lambdas(K, plan.knot_spacing)[1:-1]
    X = planner.resample(plan, lam * plan.T)[3]
    return np.array([p.coordinates.of(x) for x in X])
