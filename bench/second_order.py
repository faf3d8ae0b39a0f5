"""What second-order information would save the planner's SQP: iterations
and T of each request with the quasi-Newton curvature it uses (BFGS) and
with the Lagrangian's Hessian in its place, taken by central differences of
the exact gradient and rows' Jacobian and made positive definite (its
eigenvalues' magnitudes, floored). The differences make a plan 7-40x
slower: this counts iterations for issue 16's next step (casadi second
derivatives); it is not a way to plan.

    python bench/second_order.py [--objective-only] [SCENARIO[:CRITERION[:MODE]] ...]

--objective-only: the objective's Hessian alone (no curvature of the rows).

Prints one row per request (README, "Second-order information").
"""
from __future__ import annotations

import pathlib
import sys

import numpy as np

from coop_dynamics.loading import load_config
from coop_planner import search, sqp
from coop_planner.planner import Planner, PlanRequest

REPO = pathlib.Path(__file__).resolve().parents[1]
DEFAULT = ["vertical_3r_time_torque", "seed_example1_around_post", "seed_example3", "demo", "seed_example1",
           "seed_example1_dynamic", "seed_example2", "seed_example3::dynamic"]


def lagrangian_hessian(df, dg, z: np.ndarray, lam: np.ndarray, floor: float = 1e-6) -> np.ndarray:
    """The Hessian of f - lam . g at z by central differences of df and
    dg's transposed product, symmetrised, eigenvalues replaced by their
    magnitudes (at least ``floor`` times the largest)."""
    n = len(z)
    H = np.zeros((n, n))

    def grad(x):
        return df(x) - (sqp._rows(dg(x)).tdot(lam) if lam.any() else 0.0)
    for i in range(n):
        h = 1e-6 * max(1.0, abs(z[i]))
        zp, zm = z.copy(), z.copy()
        zp[i] += h
        zm[i] -= h
        H[:, i] = (grad(zp) - grad(zm)) / (2 * h)
    w, V = np.linalg.eigh(0.5 * (H + H.T))
    w = np.maximum(np.abs(w), floor * max(1.0, np.abs(w).max()))
    return (V * w) @ V.T


OBJECTIVE_ONLY = [False]


def minimize_with(hessian):
    """``sqp.minimize`` with ``hessian(z, lam, df, dg)`` (n, n), positive
    definite, at every iterate in place of BFGS (lam: the last QP's
    multipliers, zero at the start)."""
    def minimize(f, df, g, dg, z0, lb, ub, callback=None, max_iter=100, ftol=1e-9, keep=None, B0=None):
        z = np.clip(np.asarray(z0, float), lb, ub)
        fz, gz, dfz, J = f(z), g(z), df(z), sqp._rows(dg(z))
        rho, dual, lam = np.zeros(len(gz)), None, np.zeros(len(gz))
        B = hessian(z, lam, df, dg)
        for k in range(max_iter):
            lo = lb - z if keep is None else np.fmax(lb - z, (keep - 1.0) * z)
            d, lam, dual = sqp._qp(B, dfz, J, gz, lo, ub - z, dual)
            if d is None:
                return sqp.Result(z, False, k, "the QP subproblem failed")
            if abs(dfz @ d) + float(np.abs(lam * gz).sum()) < ftol and sqp._violation(gz) < ftol:
                return sqp.Result(z, True, k, "converged (the QP step)")
            rho = np.maximum(np.abs(lam), 0.5 * (rho + np.abs(lam)))
            step = sqp._line_search(f, g, z, d, fz, gz, dfz, rho, lb, ub)
            if step is None:
                return sqp.Result(z, False, k, "the line search failed")
            alpha, z_new, f_new, g_new = step
            change, moved = abs(f_new - fz), alpha * float(np.linalg.norm(d))
            z, fz, gz, dfz, J = z_new, f_new, g_new, df(z_new), sqp._rows(dg(z_new))
            B = hessian(z, lam, df, dg)
            if callback is not None:
                callback(z)
            if (change < ftol or moved < ftol) and sqp._violation(gz) < ftol:
                return sqp.Result(z, True, k + 1, "converged (f and z stopped moving)")
        return sqp.Result(z, False, max_iter, "the iteration limit")
    return minimize


minimize_with_hessian = minimize_with(
    lambda z, lam, df, dg: lagrangian_hessian(df, dg, z, 0 * lam if OBJECTIVE_ONLY[0] else lam))


def squeeze_counter():
    """Count the iterations of the squeeze polish (``Search.refine_internal``)."""
    original, count = search.Search.refine_internal, [0]

    def counted(self, *a, **k):
        i0 = self.iterations
        try:
            return original(self, *a, **k)
        finally:
            count[0] += self.iterations - i0
    search.Search.refine_internal = counted
    return count


def main(argv=None) -> int:
    args = list(argv if argv is not None else sys.argv[1:])
    OBJECTIVE_ONLY[0] = "--objective-only" in args
    specs = [a for a in args if a != "--objective-only"] or DEFAULT
    squeeze = squeeze_counter()
    bfgs = sqp.minimize
    print("| plan | iterations, BFGS -> Hessian (squeeze) | T, relative change |")
    print("| --- | --- | --- |")
    for spec in specs:
        sc, cr, mo = (spec.split(":") + ["", ""])[:3]
        req = PlanRequest(scenario=sc, criterion=cr or None, mode=mo or None)
        rows = []
        for solver in (bfgs, minimize_with_hessian):
            sqp.minimize = solver
            squeeze[0] = 0
            plan = Planner(load_config(REPO / "config")).plan(req)
            rows.append((plan.iterations, squeeze[0], plan.T))
        sqp.minimize = bfgs
        (i0, s0, t0), (i1, s1, t1) = rows
        print(f"| `{spec}` | {i0} ({s0}) -> {i1} ({s1}) | {(t1 - t0) / t0:+.1e} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
