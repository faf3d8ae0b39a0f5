"""A small sequential quadratic programming (SQP) solver for the search's
epigraph: few variables (tens), many smooth inequality rows (hundreds to a few
thousand), exact first derivatives.

    minimise f(z)   subject to   g(z) >= 0,   lb <= z <= ub.

The method is Kraft's SLSQP (the algorithm of scipy's ``SLSQP``): a damped
BFGS approximation of the Lagrangian's Hessian (or the caller's own
curvature, ``hessian``: e.g. a least-squares objective's Gauss-Newton
matrix), one QP per iteration on the
linearised rows, an L1 merit function with SLSQP's penalty update and its
backtracking line search. What differs is the QP solver: DAQP (a dual
active-set solver for small dense QPs), whose iterations grow with the rows
that become active, not with all of them; SLSQP's least-squares QP transforms
every row on every iteration. Rows far from active sit out of a QP until its
step would violate them (``_qp``: the same step). A linearisation with no
feasible point is solved with its rows soft (DAQP's soft constraints), as
SLSQP relaxes it. The rows' Jacobian is a dense array or any operator with
``Rows``' methods: the solver reads it only through them (the few rows
near active, J d, J' lam), so a caller with thousands of structured rows
need not form the matrix (``row_jacobian``).

Pure numpy and daqp; knows nothing of the planner (tests: plain problems with
known optima).
"""
from __future__ import annotations

import dataclasses
from typing import Callable

import daqp
import numpy as np

INF = 1e30                      # DAQP's "no bound"
ARMIJO = 0.1                    # SLSQP's sufficient decrease of the merit function
MIN_STEP = 0.1                  # a backtracking step shrinks by at most this factor at once
LINE_SEARCH_TRIALS = 10
ROUNDING = 1e-14                # merit changes below this (relative) are rounding: a step that close to a
                                # solution is accepted (its slope is too small to show a decrease)
SCREEN = 0.5                    # rows with g above this sit out a QP until its step would violate them (``_qp``)
DEFINITE_FLOOR = 1e-6          # a caller's curvature: eigenvalues at least this fraction of the largest
QP_OPTIMAL = (1, 2)             # DAQP's exit flags of an optimal (2: soft constraints violated) solution


class Rows:
    """A dense Jacobian (m, n) of the rows behind the interface the solver
    reads every Jacobian through: ``rows(idx)`` (those rows, dense and
    C-contiguous), ``dot(d)`` (J d, (m,)), ``tdot(lam)`` (J' lam, (n,)) and
    ``shape``. A ``dg`` may return an array (wrapped in this) or any object
    with these four."""

    def __init__(self, J: np.ndarray):
        self.J = np.asarray(J, float)
        self.shape = self.J.shape

    def rows(self, idx: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(self.J[idx])

    def dot(self, d: np.ndarray) -> np.ndarray:
        return self.J @ d

    def tdot(self, lam: np.ndarray) -> np.ndarray:
        return self.J.T @ lam


def _rows(J) -> Rows:
    """J as the solver reads it: an array wrapped in ``Rows``, an operator as it is."""
    return Rows(J) if isinstance(J, np.ndarray) else J


@dataclasses.dataclass
class Result:
    """z: the last accepted iterate; success: converged (SLSQP's test);
    iterations: accepted steps; message: why it stopped."""
    z: np.ndarray
    success: bool
    iterations: int
    message: str


def minimize(f: Callable, df: Callable, g: Callable, dg: Callable, z0: np.ndarray, lb: np.ndarray,
             ub: np.ndarray, callback: Callable | None = None, max_iter: int = 100,
             ftol: float = 1e-9, keep: np.ndarray | None = None, B0: np.ndarray | None = None,
             hessian: Callable | None = None) -> Result:
    """Minimise f subject to g >= 0 and the box [lb, ub] from z0.

    f(z) -> float, df(z) -> (n,), g(z) -> (m,), dg(z) -> (m, n) (an array
    or a ``Rows``-like operator); callback(z)
    after every accepted step (it may raise to stop the solver). ftol: the
    convergence test of SLSQP (|f change| or |step| below it, with the rows'
    violation below it). keep: per variable (positive ones) the least
    fraction of its value one step leaves it (a bound of the QP's step,
    like the box; NaN: none): a trust bound for a variable whose rows'
    linearisation holds only near it. B0: the first approximation (n, n),
    positive definite, of the Lagrangian's Hessian, and the one a restart
    returns to (the identity by default, as SLSQP). hessian(z, lam) ->
    (n, n) symmetric or None: the curvature at each iterate (lam: the
    rows' multipliers of the last QP, zero at z0) in place of BFGS's (made
    positive definite: ``_definite``), BFGS's where it gives None; a failed
    line search retries once with B0, as SLSQP's restart."""
    z = np.clip(np.asarray(z0, float), lb, ub)
    n = len(z)
    fz, gz, dfz, J = f(z), g(z), df(z), _rows(dg(z))
    B0 = np.eye(n) if B0 is None else np.asarray(B0, float)
    B = _curvature(hessian, z, np.zeros(len(gz)), lambda: B0)
    rho = np.zeros(len(gz))
    reset, dual = False, None
    for k in range(max_iter):
        lo = lb - z if keep is None else np.fmax(lb - z, (keep - 1.0) * z)     # fmax: NaN is no bound
        d, lam, dual = _qp(B, dfz, J, gz, lo, ub - z, dual)
        if d is None:
            return Result(z, False, k, "the QP subproblem failed")
        if abs(dfz @ d) + float(np.abs(lam * gz).sum()) < ftol and _violation(gz) < ftol:
            return Result(z, True, k, "converged (the QP step)")
        rho = np.maximum(np.abs(lam), 0.5 * (rho + np.abs(lam)))
        step = _line_search(f, g, z, d, fz, gz, dfz, rho, lb, ub)
        if step is None:
            if reset:
                return Result(z, False, k, "the line search failed")
            B, reset = B0, True                        # SLSQP's restart: forget the curvature once
            continue
        reset = False
        alpha, z_new, f_new, g_new = step
        df_new, J_new = df(z_new), _rows(dg(z_new))
        B = _curvature(hessian, z_new, lam,
                       lambda: _bfgs(B, alpha * d, (df_new - J_new.tdot(lam)) - (dfz - J.tdot(lam))))
        change, moved = abs(f_new - fz), alpha * float(np.linalg.norm(d))
        z, fz, gz, dfz, J = z_new, f_new, g_new, df_new, J_new
        if callback is not None:
            callback(z)
        if (change < ftol or moved < ftol) and _violation(gz) < ftol:
            return Result(z, True, k + 1, "converged (f and z stopped moving)")
    return Result(z, False, max_iter, "the iteration limit")


def _qp(B, dfz, J, gz, lo, hi, dual=None):
    """(step, multipliers of the rows >= 0, DAQP's signed multipliers of the
    box and the rows: the next QP's warm start) of min 1/2 d'Bd + df'd
    subject to J d >= -g and lo <= d <= hi, warm-started from ``dual``; rows
    soft where the linearisation has no feasible point. (None, None, None)
    if DAQP fails.

    Rows far from active (g >= SCREEN) sit out, unless the warm start has
    them active: the QP is solved on the others, and again with every row
    its step violates added, until it violates none. The QP on fewer rows
    is a relaxation of the whole one, so a step that meets every row is
    the whole QP's solution (to DAQP's tolerance). DAQP's every iteration
    checks each row it is given: seed_example3's exchange step polished on
    5304 rows, of which 40-80 were near active. J: an array or a
    ``Rows``-like operator."""
    J = _rows(J)
    m, n = J.shape
    rows = gz < SCREEN
    if dual is not None:
        rows |= dual[n:] != 0.0
    soft = False
    while True:
        idx = np.flatnonzero(rows)
        start = None if dual is None else np.concatenate([dual[:n], dual[n + idx]])
        d, lam_in, dual_in, soft = _qp_rows(B, dfz, J.rows(idx), gz[idx], lo, hi, start, soft)
        if d is None:
            return None, None, None
        out = ~rows & (J.dot(d) + gz < 0.0)
        dual = np.zeros(n + m)
        dual[:n], dual[n + idx] = dual_in[:n], dual_in[n:]
        if not out.any():
            lam = np.zeros(m)
            lam[idx] = lam_in
            return d, lam, dual
        rows |= out


def _qp_rows(B, dfz, J, gz, lo, hi, dual, soft):
    """``_qp`` on the rows given: (step, multipliers, DAQP's, soft), the
    rows soft if ``soft`` or if they have no feasible point."""
    m, n = J.shape
    upper = np.concatenate([hi, np.full(m, INF)])
    lower = np.concatenate([lo, -gz])
    A = J                                   # C-contiguous (``Rows.rows``)
    flag = None
    if not soft:
        x, _, flag, info = daqp.solve(B, dfz, A, upper, lower, dual_start=dual) if dual is not None \
            else daqp.solve(B, dfz, A, upper, lower)
    if flag not in QP_OPTIMAL:
        soft = True
        sense = np.concatenate([np.zeros(n, np.int32), np.full(m, 8, np.int32)])
        x, _, flag, info = daqp.solve(B, dfz, A, upper, lower, sense)
        if flag not in QP_OPTIMAL:
            return None, None, None, soft
    # DAQP: B d + df + [I; J]' lam = 0, a lower row active with lam <= 0
    return np.asarray(x), np.maximum(0.0, -np.asarray(info["lam"])[n:]), np.asarray(info["lam"]), soft


def _violation(gz: np.ndarray) -> float:
    """Sum of the rows' violations (SLSQP's measure)."""
    return float(np.maximum(0.0, -gz).sum())


def _merit(fz: float, gz: np.ndarray, rho: np.ndarray) -> float:
    return fz + float(rho @ np.maximum(0.0, -gz))


def _line_search(f, g, z, d, fz, gz, dfz, rho, lb, ub):
    """(alpha, z, f, g) of the first step along d that decreases the L1 merit
    function enough (Armijo), SLSQP's backtracking; None if none does."""
    phi0 = _merit(fz, gz, rho)
    slope = float(dfz @ d) - float(rho @ np.maximum(0.0, -gz))
    if slope >= 0.0:
        return None
    alpha = 1.0
    for _ in range(LINE_SEARCH_TRIALS):
        zt = np.clip(z + alpha * d, lb, ub)        # DAQP meets the box to its tolerance only
        ft, gt = f(zt), g(zt)
        phi = _merit(ft, gt, rho)
        if phi - phi0 <= ARMIJO * alpha * slope + ROUNDING * max(1.0, abs(phi0)):
            return alpha, zt, ft, gt
        # minimiser of the quadratic through phi0, slope and phi, at least MIN_STEP of alpha
        alpha *= max(MIN_STEP, 0.5 * slope * alpha / (slope * alpha - (phi - phi0)))
    return None


def _curvature(hessian: Callable | None, z: np.ndarray, lam: np.ndarray, otherwise: Callable) -> np.ndarray:
    """The caller's curvature at z with multipliers lam (``hessian``), positive definite, where it
    gives one; else ``otherwise()`` (BFGS's: computed only then)."""
    Hz = None if hessian is None else hessian(z, lam)
    return otherwise() if Hz is None else _definite(Hz)


def _definite(H: np.ndarray, floor: float = DEFINITE_FLOOR) -> np.ndarray:
    """H (symmetric) with its eigenvalues raised to at least ``floor`` times
    the largest (and at least ``floor``): positive definite for the QP."""
    w, V = np.linalg.eigh(0.5 * (H + H.T))
    w = np.maximum(w, floor * max(1.0, float(w.max())))
    return (V * w) @ V.T


def _bfgs(B: np.ndarray, s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Powell's damped BFGS update of B (keeps it positive definite)."""
    Bs = B @ s
    sBs = float(s @ Bs)
    if sBs <= 0.0:
        return B
    sy = float(s @ y)
    if sy < 0.2 * sBs:
        theta = 0.8 * sBs / (sBs - sy)
        y = theta * y + (1.0 - theta) * Bs
        sy = float(s @ y)
    return B - np.outer(Bs, Bs) / sBs + np.outer(y, y) / sy
