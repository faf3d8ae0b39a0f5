"""The search over trajectory shapes (the outer problem of method.md sec. 4-5).

Every shape has its own best T in closed form (``timescale``), so the search
is over knot values only, and every shape it evaluates is a valid plan: the
best one so far is always at hand (budgets and cancellation return it).

The criterion of a shape is a max over grid samples and joints: not smooth.
The search therefore works on the epigraph: the variables are the knot values
and T, the objective is F(T) (T itself for minimum time), and every
(sample, joint) limit is a smooth inequality in (knots, T):

    1 - (q' / (qd_max T))^2 >= 0,   1 -+ q'' / (qdd_max T^2) >= 0,
    1 -+ (H / T^2 + G) >= 0          (dynamic mode).

SLSQP solves it from several starts (a global phase ranks the thesis's own
initial shapes, the straight object path and seeded random perturbations of
them by their closed-form cost; the best few are polished). The Jacobian in
the knot values is by forward differences (one grid evaluation per knot
coordinate), exact in T. Deterministic for a given seed as long as the wall
time budget does not bind.
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable

import numpy as np
from scipy.optimize import minimize

from . import criteria
from .spline import basis, dense_grid
from .timescale import Timing, time_scale


@dataclasses.dataclass
class Progress:
    """Reported after each optimiser iteration (for the action's feedback)."""
    iteration: int
    evaluations: int
    best_T: float
    best_cost: float
    elapsed: float


@dataclasses.dataclass
class Options:
    """What to plan and with which budget.

    criterion, mu, alpha: the criterion (``criteria.NAMES``) and its weights;
    torque_limits: dynamic mode; knots: interior knots K; per_segment: search
    grid intervals per knot segment; random_candidates / starts: size of the
    global phase and number of polished starts; max_iterations: SLSQP
    iterations over all starts; max_seconds: wall-time budget; seed: random
    seed; zero_end_acceleration: also clamp the end accelerations."""
    criterion: str = "min_time"
    mu: float = 0.5
    alpha: float = 0.5
    torque_limits: bool = True
    knots: int = 4
    per_segment: int = 8
    random_candidates: int = 12
    starts: int = 3
    max_iterations: int = 200
    max_seconds: float = 30.0
    seed: int = 0
    zero_end_acceleration: bool = False


@dataclasses.dataclass
class Result:
    """The best shape found: knot values (K, d), its timing on the search
    grid, and the search statistics."""
    knots: np.ndarray
    timing: Timing
    iterations: int
    evaluations: int
    feasible_evaluations: int
    starts: int
    elapsed: float
    stop_reason: str


class _Stop(Exception):
    def __init__(self, reason: str):
        self.reason = reason


class Search:
    """One search: the problem (``problem.ClosedChainProblem`` or anything
    with the same ``start, goal, dim, lower, upper, qd_max, qdd_max,
    joint_names, samples, straight, joint_interpolations``), the options and
    an optional progress callback that returns False to cancel."""

    def __init__(self, problem, options: Options, progress: Callable[[Progress], bool] | None = None):
        self.p, self.o, self.progress = problem, options, progress
        self.lam = dense_grid(options.knots, options.per_segment)
        self.basis = basis(options.knots, self.lam, options.zero_end_acceleration)
        self.need_dynamics = options.torque_limits or options.criterion != "min_time"
        self.span = np.where(np.isfinite(problem.upper - problem.lower), problem.upper - problem.lower, 1.0)
        self.acc_cols = np.flatnonzero(np.isfinite(problem.qdd_max))
        self.t0 = time.monotonic()
        self.iterations = self.evaluations = self.feasible = 0
        self.best: tuple[float, np.ndarray, Timing] | None = None
        self._cache: dict[bytes, tuple] = {}
        self.first_reason = ""      # why the first infeasible shape failed (for error messages)

    # -- one shape ------------------------------------------------------------
    def knots_of(self, x: np.ndarray) -> np.ndarray:
        """Knot values (K, d) of a scaled decision vector."""
        return (self.p.lower + x.reshape(-1, self.p.dim) * self.span)

    def scaled(self, knots: np.ndarray) -> np.ndarray:
        return ((np.asarray(knots) - self.p.lower) / self.span).ravel()

    def shape(self, knots: np.ndarray, lam: np.ndarray | None = None):
        """JointSamples of the shape through ``knots`` on grid lam (the search
        grid by default; raises ShapeError)."""
        B = self.basis if lam is None else basis(self.o.knots, lam, self.o.zero_end_acceleration)
        y = np.vstack([self.p.start, knots, self.p.goal])
        return self.p.samples(self.lam if lam is None else lam, B[0] @ y, B[1] @ y, B[2] @ y,
                              dynamic=self.need_dynamics)

    def timing(self, s) -> Timing:
        o = self.o
        return time_scale(s, self.p.qd_max, self.p.qdd_max, o.criterion, o.mu, o.alpha,
                          o.torque_limits, self.p.joint_names)

    def evaluate(self, x: np.ndarray):
        """(samples or None, timing or None) of a scaled decision vector; the
        best feasible shape is kept. Cached on x."""
        key = x.tobytes()
        if key in self._cache:
            return self._cache[key]
        self._check_budget()
        self.evaluations += 1
        from .problem import ShapeError
        try:
            s = self.shape(self.knots_of(x))
        except ShapeError as e:
            self.first_reason = self.first_reason or str(e)
            out = (None, None)
        else:
            t = self.timing(s)
            if not t.feasible:
                self.first_reason = self.first_reason or t.reason
            elif t.feasible:
                self.feasible += 1
                if self.best is None or t.cost < self.best[0]:
                    self.best = (t.cost, x.copy(), t)
            out = (s, t)
        if len(self._cache) > 256:
            self._cache.clear()
        self._cache[key] = out
        return out

    def _check_budget(self):
        if time.monotonic() - self.t0 > self.o.max_seconds:
            raise _Stop("max_seconds")

    # -- epigraph -------------------------------------------------------------
    def _ab(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Every limit of a shape as A / T^2 + B <= 1 (flattened arrays):
        squared velocity ratios, +- acceleration ratios, +- normalised torques."""
        if getattr(s, "_ab", None) is None:
            p = self.p
            a = s.Qpp[:, self.acc_cols] / p.qdd_max[self.acc_cols]
            A = [((s.Qp / p.qd_max) ** 2).ravel(), a.ravel(), -a.ravel()]
            B = [np.zeros(s.Qp.size), np.zeros(a.size), np.zeros(a.size)]
            if self.o.torque_limits:
                A += [s.H.ravel(), -s.H.ravel()]
                B += [s.G.ravel(), -s.G.ravel()]
            s._ab = (np.concatenate(A), np.concatenate(B))
        return s._ab

    def _g(self, s, T: float) -> np.ndarray:
        """Constraint values (all >= 0 when feasible) of a shape at T."""
        A, B = self._ab(s)
        return 1.0 - A / (T * T) - B

    def _dg_dT(self, s, T: float) -> np.ndarray:
        return 2.0 * self._ab(s)[0] / T ** 3

    def _cost(self, s, T: float) -> float:
        o = self.o
        if o.criterion == "min_time":
            return T
        P = s.Qp / self.p.qd_max if o.criterion == "time_torque_power" else None
        S = criteria.coefficients(o.criterion, s.lam, s.H, s.G, P, o.mu, o.alpha)
        return criteria.value(o.criterion, S, T)

    def _fd(self, x: np.ndarray, fun: Callable, base: np.ndarray, h: float = 1e-6) -> np.ndarray:
        """Forward-difference Jacobian (m, len(x)) of fun(samples) at x."""
        cols = []
        for i in range(len(x)):
            xi = x.copy()
            step = h if x[i] + h <= 1.0 else -h
            xi[i] += step
            s, _ = self.evaluate(xi)
            cols.append(np.zeros_like(base) if s is None else (fun(s) - base) / step)
        return np.stack(cols, axis=-1)

    def polish(self, x0: np.ndarray, T0: float, max_iter: int) -> bool:
        """SLSQP on the epigraph from (x0, T0); True if it converged."""
        n = len(x0)
        scale = T0

        def split(z):
            return z[:n], z[n] * scale

        def g(z):
            x, T = split(z)
            s, _ = self.evaluate(x)
            return self._g(s, T) if s is not None else np.full(self._m, -1.0)

        def dg(z):
            x, T = split(z)
            s, _ = self.evaluate(x)
            if s is None:
                return np.zeros((self._m, n + 1))
            base = self._g(s, T)
            Jx = self._fd(x, lambda si: self._g(si, T), base)
            return np.hstack([Jx, (self._dg_dT(s, T) * scale)[:, None]])

        def f(z):
            x, T = split(z)
            s, _ = self.evaluate(x)
            return self._cost(s, T) / scale if s is not None else 1e3

        def df(z):
            x, T = split(z)
            s, _ = self.evaluate(x)
            if self.o.criterion == "min_time" or s is None:
                return np.concatenate([np.zeros(n), [1.0]])
            base = np.array([self._cost(s, T)])
            Jx = self._fd(x, lambda si: np.array([self._cost(si, T)]), base)[0] / scale
            h = 1e-7 * T
            dT = (self._cost(s, T + h) - base[0]) / h
            return np.concatenate([Jx, [dT]])

        def callback(z):
            self.iterations += 1
            if self.progress is not None:
                b = self.best
                ok = self.progress(Progress(self.iterations, self.evaluations,
                                            b[2].T if b else math.nan, b[0] if b else math.inf,
                                            time.monotonic() - self.t0))
                if ok is False:
                    raise _Stop("cancelled")
            if self.iterations >= self.o.max_iterations:
                raise _Stop("max_iterations")

        s0, _ = self.evaluate(x0)
        self._m = len(self._g(s0, T0))
        bounds = [(0.0, 1.0)] * n + [(1e-3 / scale, 1e3 / scale)]
        res = minimize(f, np.concatenate([x0, [1.0]]), jac=df, method="SLSQP", bounds=bounds,
                       constraints=[{"type": "ineq", "fun": g, "jac": dg}], callback=callback,
                       options={"maxiter": max_iter, "ftol": 1e-9})
        return bool(res.success)

    # -- the whole search -----------------------------------------------------
    def candidates(self) -> list[np.ndarray]:
        """Initial shapes (scaled): the straight path, each arm's joint-space
        interpolation, and seeded random perturbations of them."""
        K, p = self.o.knots, self.p
        base = [p.straight(K)]
        try:
            base += p.joint_interpolations(K)
        except Exception:          # an endpoint an arm cannot interpolate from
            pass
        rng = np.random.default_rng(self.o.seed)
        amp = np.maximum(np.abs(p.goal - p.start), 0.05) * 0.3
        out = [self.scaled(b) for b in base]
        for i in range(self.o.random_candidates):
            b = base[i % len(base)]
            out.append(self.scaled(b + rng.normal(size=b.shape) * amp))
        return [np.clip(x, 0.0, 1.0) for x in out]

    def run(self) -> Result:
        stop, converged = "converged", False
        starts = 0
        try:
            ranked = []
            for x in self.candidates():
                _, t = self.evaluate(x)
                if t is not None and t.feasible:
                    ranked.append((t.cost, x, t.T))
            ranked.sort(key=lambda r: r[0])
            chosen = ranked[:self.o.starts]
            for i, (_, x, T) in enumerate(chosen):
                starts += 1
                left = self.o.max_iterations - self.iterations
                converged |= self.polish(x, T, max(1, left // (len(chosen) - i)))
        except _Stop as e:
            stop = e.reason
        if stop == "converged" and not converged and self.best is not None:
            stop = "max_iterations" if self.iterations >= self.o.max_iterations else "converged"
        if self.best is None:
            return Result(np.empty((0, self.p.dim)), None, self.iterations, self.evaluations,
                          self.feasible, starts, time.monotonic() - self.t0, stop)
        _, x, t = self.best
        return Result(self.knots_of(x), t, self.iterations, self.evaluations, self.feasible, starts,
                      time.monotonic() - self.t0, stop)
