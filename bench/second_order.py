"""What second-order information would save the planner's SQP: iterations
and T of each request with BFGS's quasi-Newton curvature (for the mixed
criteria too: ``Defaults(curvature="bfgs")``) and with the Lagrangian's
Hessian in its place (``sqp.minimize``'s ``hessian``), taken by central differences of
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
from coop_planner.planner import Defaults, Planner, PlanRequest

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


def with_hessian(minimize):
    """``sqp.minimize`` with the Lagrangian's Hessian (``lagrangian_hessian``;
    the objective's alone with --objective-only) at every iterate in place
    of BFGS (its ``hessian`` option)."""
    def solve(f, df, g, dg, z0, lb, ub, **kw):
        def hessian(z, lam):
            return lagrangian_hessian(df, dg, z, 0 * lam if OBJECTIVE_ONLY[0] else lam)
        return minimize(f, df, g, dg, z0, lb, ub, **{**kw, "hessian": hessian})
    return solve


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
    minimize_with_hessian = with_hessian(bfgs)
    print("| plan | iterations, BFGS -> Hessian (squeeze) | T, relative change |")
    print("| --- | --- | --- |")
    for spec in specs:
        sc, cr, mo = (spec.split(":") + ["", ""])[:3]
        req = PlanRequest(scenario=sc, criterion=cr or None, mode=mo or None)
        rows = []
        for solver in (bfgs, minimize_with_hessian):
            sqp.minimize = solver
            squeeze[0] = 0
            plan = Planner(load_config(REPO / "config"), Defaults(curvature="bfgs")).plan(req)
            rows.append((plan.iterations, squeeze[0], plan.T))
        sqp.minimize = bfgs
        (i0, s0, t0), (i1, s1, t1) = rows
        print(f"| `{spec}` | {i0} ({s0}) -> {i1} ({s1}) | {(t1 - t0) / t0:+.1e} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
