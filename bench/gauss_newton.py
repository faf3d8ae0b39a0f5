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

CUR = [None]
_polish = S.Search.polish
def polish(self, x0, T0, *a, **k):
    CUR[0] = (self, T0)
    return _polish(self, x0, T0, *a, **k)
S.Search.polish = polish

def gn_hessian(z):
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
def minimize_gn(f, df, g, dg, z0, lb, ub, callback=None, max_iter=100, ftol=1e-9, keep=None, B0=None):
    if gn_hessian(np.asarray(z0, float)) is None:
        return orig(f, df, g, dg, z0, lb, ub, callback=callback, max_iter=max_iter, ftol=ftol, keep=keep, B0=B0)
    z = np.clip(np.asarray(z0, float), lb, ub)
    fz, gz, dfz, J = f(z), g(z), df(z), sqp._rows(dg(z))
    rho, dual = np.zeros(len(gz)), None
    B = gn_hessian(z)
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
        B = gn_hessian(z)
        if callback is not None:
            callback(z)
        if (change < ftol or moved < ftol) and sqp._violation(gz) < ftol:
            return sqp.Result(z, True, k + 1, "converged (f and z stopped moving)")
    return sqp.Result(z, False, max_iter, "the iteration limit")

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
