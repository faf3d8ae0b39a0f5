"""Issue 16's next step, measured: the shape polish with a Gauss-Newton
Hessian of the time_torque cost in place of BFGS. The cost is
mu T + (1-mu)/2 sum_n w_n |r_n|^2 with r = G T^(1/2) + H T^(-3/2) per
sample (the torque split), so J_r^T J_r comes from the per-sample first
derivatives of H and G the search already has (``Search._exact``), through
the spline basis; no curvature of the rows. Polishes with the squeeze's
variables, and other criteria, keep BFGS. Not landed: it plans each request
five times both ways and prints T, cost, iterations and the median time.

    python bench/gauss_newton.py SCENARIO[:CRITERION[:MODE]]

Measured (README, "Second-order information"): the planar time_torque rows
1.9-4.1x fewer iterations and 1.8-2.4x faster at the same cost (within 2e-5),
``ur5_box_lift_turn`` cost +1.5e-3.
"""
import pathlib
import sys
import time

import numpy as np
from coop_dynamics.loading import load_config
from coop_planner.planner import Planner, PlanRequest
from coop_planner import sqp, search as S, criteria
from second_order import minimize_with

CUR = [None]          # (the Search polishing, its T scale): the polish the solver runs for
_polish = S.Search.polish


def polish(self, x0, T0, *a, **k):
    CUR[0] = (self, T0)
    return _polish(self, x0, T0, *a, **k)


S.Search.polish = polish


def gn_hessian(z):
    """The Gauss-Newton Hessian of the polish's objective F / scale in z =
    (scaled knots, T / scale), floored positive definite; None where the
    polish has the squeeze's variables or another criterion."""
    se, scale = CUR[0]
    n = len(z) - 1
    x, T = z[:n], z[n] * scale
    s, _ = se.evaluate(x)
    ds = se._exact(s) if s is not None else None
    if ds is None or n != se.n_knot or not isinstance(se.criterion, criteria.TimeTorque):
        return None
    mu, d = se.criterion.mu, se.p.dim
    H, G = s.H, s.G                                                   # (N, nj)
    dH, dG = ds["H"], ds["G"]                                         # (N, nj, 3 d)
    dr = dG * T ** 0.5 + dH * T ** -1.5                                # (N, nj, 3d)
    dr = dr.reshape(*dr.shape[:2], 3, d)                              # o, c
    Jx = np.einsum("njoc,onk,c->njkc", dr, se.Bi, se.span).reshape(dr.shape[0], dr.shape[1], -1)   # (N, nj, n)
    JT = 0.5 * G * T ** -0.5 - 1.5 * H * T ** -2.5                    # (N, nj)
    J = np.concatenate([Jx, JT[:, :, None] * scale], axis=2)          # d r / d z
    Hz = (1 - mu) * np.einsum("n,nja,njb->ab", se.w, J, J) / scale     # f = F / scale
    w, V = np.linalg.eigh(Hz)
    w = np.maximum(w, 1e-6 * max(1.0, w.max()))
    return (V * w) @ V.T

orig = sqp.minimize
_gauss_newton = minimize_with(lambda z, lam, df, dg: gn_hessian(z))


def minimize_gn(f, df, g, dg, z0, lb, ub, **kw):
    """Gauss-Newton where ``gn_hessian`` has one at z0, else BFGS (``sqp.minimize``)."""
    solver = orig if gn_hessian(np.asarray(z0, float)) is None else _gauss_newton
    return solver(f, df, g, dg, z0, lb, ub, **kw)


spec = sys.argv[1]
sc, cr, mo = (spec.split(":") + ["", ""])[:3]
req = PlanRequest(scenario=sc, criterion=cr or None, mode=mo or None)
for name, fn in (("bfgs", orig), ("gn", minimize_gn)):
    sqp.minimize = fn
    pl = Planner(load_config(pathlib.Path(__file__).resolve().parents[1] / "config"))
    pl.plan(req)
    ts = []
    for _ in range(5):
        t0 = time.perf_counter(); p = pl.plan(req); ts.append(time.perf_counter() - t0)
    print(name, spec, "T", round(p.T, 7), "cost", round(p.cost, 7), "iterations", p.iterations, "median t", round(sorted(ts)[2], 3), flush=True)
