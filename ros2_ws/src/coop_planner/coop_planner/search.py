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

An SQP (``sqp``: SLSQP's method with a dual active-set QP solver) solves
it from several starts (a global phase ranks the thesis's own initial
shapes, the straight object path and seeded random perturbations of them,
their knots timed evenly and rest to rest along each path, by their
closed-form cost; the best few are polished), or from one given
shape only (``run(warm)``: an earlier plan's, a replanner's warm start).
Derivatives: every
sample depends only on its own (c, c', c''), so per-sample sensitivities,
chained through the (constant) spline basis to the knot values, give them
whatever K is; exact in T. The sensitivities are exact where the problem
has them (compiled shapes: the limits' rows and the criterion's integrands
from the compiled derivatives, the clearance from the closest pairs'
witness points), else differenced on 3 d probe grids. Deterministic for a
given seed as long as the wall time budget does not bind.

In dynamic mode, where a torque limit binds, the best shape is then polished
once more with the internal wrench (the squeeze) as further variables
(``Search.refine_internal``): H and G gain its torques, T keeps its closed form.
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable

import numpy as np
from scipy.optimize import minimize

from coop_dynamics.closure import IKError

from . import criteria, limits, sqp
from .problem import DETOUR_PROFILES, ShapeError, probe_steps
from .row_jacobian import EpigraphJacobian, InternalColumns
from .spline import basis, dense_grid, knot_lambdas, rest_to_rest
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
    grid intervals per knot segment; random_candidates: seeded random
    perturbations of the base shapes, ranked only where fewer than
    ``starts`` of the base shapes hold every limit (measured: on 45
    requests, 13 presets with goals moved up to 3 cm, none ranked among the
    best two of all, and timing them was most of the ranking: a third of
    the ranking's shapes on the UR5 pair, 4-5 ms each); starts: the number of
    polished starts; max_iterations: SQP
    iterations over all starts; max_seconds: wall-time budget; seed: random
    seed; zero_end_acceleration: also clamp the end accelerations;
    knot_spacing: the knots' abscissae (``spline.SPACINGS``);
    stall_iterations / stall_rtol: a start is done when its best cost has
    improved by less than stall_rtol (relative) over its last
    stall_iterations iterations (the SQP can crawl on for a hundred iterations
    in the sixth digit where many limits are active at once);
    squeeze_settle_iterations: the squeeze polish (``refine_internal``) is
    judged by the stall test only after this many iterations (its first
    ones gain little while the SQP's quasi-Newton model learns the new
    variables: judged from the start with a window of 4, seed_example3's
    dynamic plan once stopped at 1.47 % above the optimum), then with
    stall_iterations' window like every polish. Measured against a window
    of 12 throughout (what it was), on 78 planar requests (demo,
    vertical_3r_time_torque, seed_example1_around_post,
    seed_example1_dynamic, seed_example2 and seed_example3 dynamic, each with
    12 goals moved 1-3 cm): iterations 2754 -> 2314 (the squeeze's crawl,
    one active row entering every two or three iterations, cut short:
    seed_example1_around_post 54 -> 34), costs -3.2e-3 .. +4.9e-4 (mean
    -9.9e-5), 9 % less planning time in all; the URDF presets the same
    plans (20 requests). seed_example1_dynamic's own plan, stopped 5
    iterations earlier, leaned on peaks between the search's samples and
    took the exchange step: T -1.9e-4, 1.4x its planning time;
    stall_violation: a stall counts only at an iterate whose rows are violated by at most this much
    (the largest, in units of each limit; a step that overshoots T downwards is followed by a climb back
    in which the shapes need not improve: measured on a warm start, the stall test ended it at T 3.0x its
    neighbour's optimum);
    stall_gap: nor at an iterate whose epigraph cost lies more than this fraction below both the
    start's best and the search's (``Search._heading_lower``): its shape is infeasible, but the SQP is
    still on its way to a cheaper one. On ur5_over_barrier's moved goals the iterates crossed the
    barrier at T 0.97 s, inside the search's target by under 1 mm, while the start's best shape stood
    at 1.26 s: the stall test ended the start there and the plan took 1.26 s (1.34-1.53 s on three
    goals moved 1 cm). Measured with ``CLEARANCE_TOLERANCE`` on 15 moved goals (1-3 cm): median T
    1.056 -> 1.036 s, the worst of those that plan around the barrier 1.53 -> 1.07 s (six goals
    0.7-32 % faster, three 0.04-1.9 % slower), 733 -> 727 iterations; on a goal whose detours all fail
    (3 cm) the plan stays poor, 2.65 -> 5.03 s (the best shape fails the final grid and a worse one
    is taken); the planar presets and the other URDF presets, two to five goals each, bitwise the
    same. Judged against the start's best alone (not the search's), a second start polishing towards
    a worse optimum went on too (the preset's own goal 35 -> 56 iterations, T the same). A warm
    start's polish (``run(warm)``) keeps the rule before: one that stalls high searches cold too
    (``planner.Planner.plan``), which did better (demo's goal moved 15 cm: with the gap the warm
    polish went on alone to T 0.7935 s in 60 iterations; stalling, then cold, 0.7927 s in 43);
    internal_forces: (dynamic mode) after the shape search, polish the best
    shape together with a planned internal wrench (``Search.refine_internal``);
    solver: ``SOLVERS``, "sqp" (``sqp.minimize``) or "slsqp" (scipy's SLSQP,
    the same method with its own QP solver: the benchmarks' reference);
    t_keep: the SQP's steps from a ranked (cold) start leave T at least this
    fraction of its value (``sqp.minimize``'s keep; 0: no bound, as SLSQP).
    The rows 1 - A / T^2 - B are far from linear in the knots: from a
    ranked shape's closed-form T, demo's first QP asked for T 700x lower,
    and Newton on 1 / T^2 climbs back from below 1.5x an iteration (13 of
    each start's 29). Measured with 0.2 against none: demo 56 -> 40
    iterations, seed_example2 47 -> 22, seed_example3 66 -> 31,
    seed_example1_dynamic 77 -> 67, the URDF presets 24-32 either way; T
    within -0.35 .. +0.09 % on every preset; 0.15 and 0.25 alike; 0.5 lost
    ur5_over_barrier's detour (0.8 % worse, and one of five goals moved 1-3
    cm unplanned): its good detour comes from a wild first step, which 0.2
    still allows. A warm start (one shape near its optimum) polishes
    without the bound: the same iterations, and on a goal moved 10 cm
    closer to the cold plan's T.
    join_radius: a ranked start after the first is done once it has joined
    an earlier start's optimum: an iterate nearly feasible (largest
    violation ``JOIN_VIOLATION``), within join_radius of that optimum (RMS
    of the scaled knot values, each in [0, 1]) and no better than it
    (``stall_rtol``, by either cost: ``Search._joins``); 0: never. The multi-start's ranked shapes often lie
    in one basin (demo's second start began 0.013 from the first's optimum
    and ended at its T + 1.5e-5, after 21 iterations, half of the plan's
    SQP). Measured with 0.03 against none: demo 40 -> 29 iterations,
    vertical_3r_time_torque 57 -> 37, baxter_box_transfer 31 -> 16,
    ur5_box_lift_turn 32 -> 24, the others 0-6 fewer; T the same except
    baxter_box_transfer's +1.1e-4 (relative). 0.01 saved less
    (vertical_3r_time_torque 52); 0.1 stopped seed_example3's second start
    short (+1.2e-4). A second start that goes elsewhere, or finds a better
    optimum nearby (seed_example1's, 8e-4 lower at 0.008 from the
    first's), polishes on.
    start_timings: how the initial shapes' knots sit along their paths
    (keys of ``START_TIMINGS``): the base shapes (the straight path, each
    arm's joint interpolation) under each, in this order, and the random
    perturbations of all of them. "rest_to_rest" (``spline.rest_to_rest``:
    the fractions of a motion at constant acceleration then deceleration)
    suits shapes whose acceleration or torques bind; "even" (fraction =
    lambda, the thesis's) those whose velocities bind (a rest-to-rest
    motion peaks at twice the mean speed) but not an acceleration: evenly
    placed, the clamped ends must reach the middle's speed within one
    segment, and demo's initial shapes had closed-form T 10-32x its
    optimum's. The ranking takes the better of each. Measured against
    "even" alone: demo 29 -> 14 iterations, seed_example1_dynamic 46 -> 26,
    seed_example1 21 -> 33 (its even start came down to the optimum in one
    bounded step); on goals moved up to 3 cm 20 % fewer iterations on six
    planar presets, 10 % on the UR5 pair's and Baxter's box transfers,
    costs -0.4 .. +0.23 % per goal (mean +2.9e-5 planar, -1.1e-3 URDF).
    "rest_to_rest" alone lost seed_example3 with 4 uniform knots 1.6 %
    (its evenly timed joint interpolation ranked first at 1.63 s, against
    2.26 s rest to rest). The detours (``detour_candidates``) stay even:
    rest to rest they lost ur5_over_barrier's good detour (+0.8 %).
    curvature: the SQP's model of the objective's curvature (``CURVATURES``):
    "gauss_newton" (the mixed criteria's residuals, ``Search.cost_hessian``;
    BFGS for minimum time, whose objective is T) or "bfgs" (always)."""
    criterion: str = "min_time"
    mu: float = 0.5
    alpha: float = 0.5
    torque_limits: bool = True
    knots: int = 4
    per_segment: int = 4
    random_candidates: int = 12
    starts: int = 2
    max_iterations: int = 200
    max_seconds: float = 10.0
    seed: int = 0
    zero_end_acceleration: bool = False
    knot_spacing: str = "uniform"
    stall_iterations: int = 4
    stall_rtol: float = 1e-4
    squeeze_settle_iterations: int = 12
    stall_violation: float = 1.0
    stall_gap: float = 0.01
    internal_forces: bool = True
    solver: str = "sqp"
    t_keep: float = 0.2
    join_radius: float = 0.03
    start_timings: tuple = ("rest_to_rest", "even")
    curvature: str = "gauss_newton"


SOLVERS = ("sqp", "slsqp")
CURVATURES = ("gauss_newton", "bfgs")


@dataclasses.dataclass
class Result:
    """The best shape found: knot values (K, d), its planned internal
    wrench (``Search.nu_of``; None: the linear rule's), its timing on the
    search grid, alternatives ((knots, internal) pairs: the other starts'
    best shapes, then the next best ones) and their costs on the search
    grid, and the search statistics."""
    knots: np.ndarray
    internal: np.ndarray | None
    timing: Timing
    alternatives: list
    alternative_costs: list
    n_start_bests: int
    iterations: int
    evaluations: int
    feasible_evaluations: int
    starts: int
    elapsed: float
    stop_reason: str


class _Stop(Exception):
    def __init__(self, reason: str):
        self.reason = reason


class _Stalled(Exception):
    """The start being polished no longer improves: it has converged."""


# the largest row violation (units of each limit) at which an iterate may join an earlier start's optimum
# (``Search._joins``): nearly feasible, so that its epigraph cost is close to its shape's closed-form one
JOIN_VIOLATION = 1e-3
# m: a sample this much inside the search's target (the clearance plus its padding) still counts as clear.
# The SQP converges onto a target row to about a micrometre (ur5_over_barrier's box over the barrier: its
# iterates settled 1.3 um inside); at 1e-6 they were judged infeasible and the start ended at an earlier,
# slower shape (with ``Options.stall_gap``, two goals moved 1 cm: 1.37 and 1.05 s, against 1.03 s at 1e-5
# both). The final grid checks the clearance itself, which the padding (``problem.CLEARANCE_PADDING``,
# 100 um) keeps apart from this.
CLEARANCE_TOLERANCE = 1e-5
# m: the same from a warm shape (``Search.run(warm)``: an earlier plan's, or the best one polished again
# under a wider padding). It starts at a final-grid optimum, and at 1e-5 its polish went on into
# search-grid shapes that dip between the samples (ur5_over_barrier's repeated request 5 -> 20
# iterations, the same T); in the padded rounds of cold searches 1e-6 also did better (two of 15 moved
# goals 1.9 % and 0.2 % faster, the others the same).
WARM_CLEARANCE_TOLERANCE = 1e-6
ELBOW_MARGIN = math.radians(2.0)   # rad: shapes keep every elbow this far from straight / folded
# the path fraction at lambda of the initial shapes' knots (``Options.start_timings``): None, evenly spaced
# (the thesis's), or ``spline.rest_to_rest``
START_TIMINGS = {"even": None, "rest_to_rest": rest_to_rest}
NU_BOX = 4.0      # bound on the scaled internal-wrench values (1 ~ a full torque limit's worth)
# The SQP's first curvature of the scaled internal-wrench values (the shape's and T's: 1, the identity).
# The rows are linear in them (H + E nu_H, G + E nu_G), the Lagrangian has little curvature there, and the
# identity held their steps short: the squeeze polish crawled on for 20-30 iterations. Measured on the
# three squeezing presets (seed_example1_dynamic, seed_example2 and seed_example3 dynamic) and five goals
# moved up to 3 cm each: 1046 -> 827 iterations, costs -1.0e-3 .. +5.7e-4 per goal (mean -2.1e-4);
# 0.3: 961, up to +1.3e-3; 0.03: 752, up to +2.0e-3 (mean +5.7e-5).
NU_CURVATURE = 0.1
MISS_BAND = 2e-3  # m: where no shape clears, the cheapest of those missing by at most this more than the closest
                  # start the polish (``near_misses``)


class Search:
    """One search: the problem (``problem.ClosedChainProblem`` or anything
    with the same ``start, goal, dim, lower, upper, qd_max, qdd_max,
    joint_names, samples, straight, joint_interpolations``), the options and
    an optional progress callback that returns False to cancel."""

    def __init__(self, problem, options: Options, progress: Callable[[Progress], bool] | None = None):
        self.p, self.o, self.progress = problem, options, progress
        self._grid(dense_grid(options.knots, options.per_segment, options.knot_spacing))
        self.criterion = criteria.of(options.criterion, options.mu, options.alpha)
        if options.solver not in SOLVERS:
            raise ValueError(f"unknown solver {options.solver!r}; solvers: {', '.join(SOLVERS)}")
        if not 0.0 <= options.t_keep < 1.0:
            raise ValueError(f"t_keep = {options.t_keep!r}; accepted: 0 <= t_keep < 1 (0: no bound)")
        if not options.start_timings or not set(options.start_timings) <= set(START_TIMINGS):
            raise ValueError(f"start_timings = {options.start_timings!r}; accepted: one or more of "
                             f"{', '.join(START_TIMINGS)}")
        if options.curvature not in CURVATURES:
            raise ValueError(f"unknown curvature {options.curvature!r}; accepted: {', '.join(CURVATURES)}")
        if not 0.0 <= options.join_radius < math.inf:
            raise ValueError(f"join_radius = {options.join_radius!r}; accepted: a finite value >= 0 (0: never join)")
        self.need_dynamics = options.torque_limits or self.criterion.uses_torques
        self.span = np.where(np.isfinite(problem.upper - problem.lower), problem.upper - problem.lower, 1.0)
        self.limits = limits.of(problem, options.torque_limits, ELBOW_MARGIN)
        self.elbow = next(lim for lim in self.limits if lim.name == "elbow")
        self.torque = next((lim for lim in self.limits if lim.name == "torque"), None)
        self.t0 = time.monotonic()
        self.iterations = self.evaluations = self.feasible = 0
        self.best: tuple[float, np.ndarray, Timing] | None = None
        self._cache: dict[bytes, tuple] = {}
        self.first_reason = ""      # why the first infeasible shape failed (for error messages)
        self.misses: list[tuple] = []   # the shapes closest to clear (``_keep_miss``; ``closest_miss``)
        self.top: list[tuple[float, np.ndarray]] = []
        self._start_best = None                  # best shape of the start being polished
        self.start_bests: list[tuple[float, np.ndarray]] = []
        self.n_knot = options.knots * problem.dim
        self.nu_parts = 0           # internal-wrench splines in x: 0, 1 (H) or 2 (H and G)
        self.nu_scale = np.ones(2)
        self.started = 0            # starts polished so far (a refine_on continues the count)
        self.clear_tolerance = CLEARANCE_TOLERANCE     # m (``run`` sets it: WARM_CLEARANCE_TOLERANCE from a warm shape)
        self.warm_missed = None     # why a warm start's shape had no timing (``run(warm)`` then searched afresh)

    def _grid(self, lam: np.ndarray) -> None:
        """Search on the lambda grid lam: its spline basis and weights."""
        o = self.o
        self.lam = lam
        self.basis = basis(o.knots, lam, o.zero_end_acceleration, o.knot_spacing)
        self.Bi = np.stack([B[:, 1:-1] for B in self.basis])    # (3, N, K): d(c, c', c'')/d knots
        self.Bk = np.ascontiguousarray(self.Bi.transpose(1, 2, 0))     # (N, K, 3): the same per sample
        self.w = criteria.trapezoid_weights(lam)

    # -- one shape ------------------------------------------------------------
    def knots_of(self, x: np.ndarray) -> np.ndarray:
        """Knot values (K, d) of a scaled decision vector."""
        return (self.p.lower + x[:self.n_knot].reshape(-1, self.p.dim) * self.span)

    def nu_of(self, x: np.ndarray) -> np.ndarray | None:
        """The planned internal wrench of a decision vector: (2, K + 2, n_int)
        spline values in lambda (on the knots' abscissae, ends included) of
        its coefficients nu_H (N s^2: the part that scales with 1 / T^2) and
        nu_G (N: the part that does not), in ``ld.internal_directions``
        units at the start pose; None for a shape alone."""
        if len(x) == self.n_knot:
            return None
        nu = np.zeros((2, self.o.knots + 2, self.p.n_internal))
        nu[:self.nu_parts] = x[self.n_knot:].reshape(self.nu_parts, self.o.knots + 2, -1)
        return nu * self.nu_scale[:, None, None]

    def scaled(self, knots: np.ndarray) -> np.ndarray:
        return ((np.asarray(knots) - self.p.lower) / self.span).ravel()

    def shape(self, knots: np.ndarray, lam: np.ndarray | None = None, internal: np.ndarray | None = None,
              clearance: bool = True, known=None):
        """JointSamples of the shape through ``knots`` on grid lam (the search
        grid by default; raises ShapeError), its torques with the planned
        internal wrench ``internal`` (``nu_of``) if given; without its
        clearance if not ``clearance`` (the motion only); ``known``: this
        shape's samples on a coarser grid, whose per-sample values it reuses
        (``ClosedChainProblem.samples``)."""
        B = self.basis if lam is None else basis(self.o.knots, lam, self.o.zero_end_acceleration,
                                                 self.o.knot_spacing)
        y = np.vstack([self.p.start, knots, self.p.goal])
        coords = (B[0] @ y, B[1] @ y, B[2] @ y)
        extra = {} if clearance else {"clearance": False}      # problems without geometry take no such flags
        if known is not None:
            extra["known"] = known
        s = self.p.samples(self.lam if lam is None else lam, *coords, dynamic=self.need_dynamics,
                           internal=internal is not None, **extra)
        s.coords = coords
        return self._squeeze(s, internal)

    def _nu_basis(self, lam: np.ndarray) -> np.ndarray:
        """(N, K + 2) values of the internal-wrench splines' basis on lam:
        clamped cubic splines on the knots' abscissae, like the shape's."""
        if lam is self.lam:
            return self.basis[0]
        return basis(self.o.knots, lam, spacing=self.o.knot_spacing)[0]

    def _squeeze(self, s, internal):
        """The samples with the torques of the planned internal wrench added:
        H + E nu_H(lambda), G + E nu_G(lambda) (in place)."""
        if internal is None or s.H is None:
            return s
        v = np.einsum("nk,pki->pni", self._nu_basis(s.lam), internal)
        s.H = s.H + np.einsum("nji,ni->nj", s.E, v[0])
        s.G = s.G + np.einsum("nji,ni->nj", s.E, v[1])
        s.cache["internal"] = internal
        s.cache["internal_values"] = v          # (2, N, n_int): nu_H, nu_G at the samples
        return s

    def timing(self, s) -> Timing:
        return time_scale(s, self.limits, self.criterion, self.p.joint_names)

    def evaluate(self, x: np.ndarray):
        """(samples or None, timing or None) of a scaled decision vector; the
        best feasible shape is kept. Cached on x."""
        key = x.tobytes()
        if key not in self._cache:
            self._store(key, self._judge(x, *self._motion(x)))
        return self._cache[key]

    def _motion(self, x: np.ndarray, clearance: bool = True):
        """(samples, timing) of x before its clearance is judged, (None,
        None) where it has no samples (the reason kept); ``clearance``:
        measure it with the samples (``_judge`` then judges it)."""
        self._check_budget()
        self.evaluations += 1
        try:
            s = self.shape(self.knots_of(x), internal=self.nu_of(x), clearance=clearance)
        except ShapeError as e:
            self.first_reason = self.first_reason or str(e)
            return None, None
        return s, self._timed(s)

    def _timed(self, s) -> Timing:
        """The timing of samples s, infeasible where an elbow leaves its margin."""
        t = self.timing(s)
        if t.S is not None:
            s.cache["S"] = t.S            # the closed-form T already integrated them
        if t.feasible and not self.elbow.holds(s):
            t = dataclasses.replace(t, feasible=False, reason=self.elbow.reason)
        return t

    def _short(self, s) -> tuple[int, float]:
        """(sample, m) of s's closest pair and how far it is inside the search's target."""
        k = int(np.argmin(s.clearance))
        return k, self.p.target - s.clearance[k]

    def base_cost(self, below: float) -> float:
        """The cost on the search grid of the cheapest base shape (the
        straight path and each arm's joint interpolation in every start
        timing: ``candidates(random=False)``) that holds the limits and the
        clearance, where one costs less than ``below``; else inf. Its
        clearance is measured only for shapes cheaper than ``below``,
        cheapest first; no budget, no search records (a check of a warm
        polish's end: ``planner.Planner.plan``)."""
        timed = []
        for x in self.candidates(random=False):
            try:
                s = self.shape(self.knots_of(x), clearance=False)
            except ShapeError:
                continue
            t = self._timed(s)
            if t.feasible and t.cost < below:
                timed.append((t.cost, s))
        for cost, s in sorted(timed, key=lambda r: r[0]):
            if getattr(self.p, "collision", None) is not None:
                self.p.measure_clearance(s)
                if self._short(s)[1] > self.clear_tolerance:
                    continue
            return cost
        return math.inf

    def _judge(self, x: np.ndarray, s, t):
        """(s, t) with the clearance judged (s's measured clearance) and the
        search's records kept: the best shape, the near-bests, the start's
        best, the first reason a shape failed."""
        if s is None:
            return None, None
        t = self._clear(s, x, t)
        if not t.feasible:
            self.first_reason = self.first_reason or t.reason
        else:
            self.feasible += 1
            if self.best is None or t.cost < self.best[0]:
                self.best = (t.cost, x.copy(), t)
            self._keep(t.cost, x)
            if self._start_best is None or t.cost < self._start_best[0]:
                self._start_best = (t.cost, x.copy())
        return s, t

    def _store(self, key: bytes, out) -> None:
        if len(self._cache) > 256:
            self._cache.clear()
        self._cache[key] = out

    def _clear(self, s, x: np.ndarray, t: Timing) -> Timing:
        """The timing, infeasible where a checked pair comes closer than the
        clearance (plus the search's padding) at a grid sample; T stays (a
        start for the polish, which can push the shape clear). The shape
        that misses by the least is kept (``closest_miss``) for the error."""
        if s.clearance is None:
            return t
        p = self.p
        k, short = self._short(s)
        if short <= self.clear_tolerance:
            return t
        where = f"at lambda {s.lam[k]:.3f} (object at {_xyz(s.X[k])}): {p.gap(int(s.pair[k]), s.clearance[k])}"
        if t.feasible:
            self._keep_miss(short, t, x, where)
            return dataclasses.replace(t, feasible=False, reason="collision " + where)
        return t

    def _keep_miss(self, short: float, t: Timing, x: np.ndarray, where: str, size: int = 32) -> None:
        """The ``size`` shapes (at least) that hold every limit but the
        clearance and miss it by the least: (m short, cost, x, T, where)
        (``near_misses``, ``closest_miss``)."""
        self.misses.append((short, t.cost, x.copy(), t.T, where))
        if len(self.misses) > 2 * size:
            self.misses.sort(key=lambda r: r[0])            # stable: of equal misses the first kept first
            del self.misses[size:]

    @property
    def closest_miss(self) -> tuple | None:
        """(m short, x, T, where) of the first shape that misses the
        clearance by the least (collisions; None: none missed)."""
        if not self.misses:
            return None
        short, _, x, T, where = min(self.misses, key=lambda r: r[0])
        return short, x, T, where

    def near_misses(self) -> list:
        """The starts of a search that no shape cleared: of the shapes that
        miss the clearance by at most MISS_BAND more than the closest one,
        the ``Options.starts`` cheapest, as (inf, x, T) (infeasible starts,
        which the polish pushes clear)."""
        if not self.misses:
            return []
        closest = self.closest_miss[0]
        near = sorted((r for r in self.misses if r[0] <= closest + MISS_BAND), key=lambda r: r[1])
        return [(math.inf, x, T) for _, _, x, T, _ in near[:self.o.starts]]

    def _keep(self, cost: float, x: np.ndarray, size: int = 8) -> None:
        """The ``size`` best feasible shapes, distinct in cost (fallbacks for
        the final grid, should the best fail between search samples)."""
        if any(abs(c - cost) <= 1e-9 * max(1.0, abs(cost)) for c, _ in self.top):
            return
        self.top.append((cost, x.copy()))
        self.top.sort(key=lambda r: r[0])
        del self.top[size:]

    def _check_budget(self):
        if time.monotonic() - self.t0 > self.o.max_seconds:
            raise _Stop("max_seconds")

    # -- epigraph -------------------------------------------------------------
    def _ab(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Every limit of a shape as A / T^2 + B <= 1: two (N, M) arrays, the
        rows of ``self.limits`` side by side (each limit's columns in
        s.cache["columns"] by its name)."""
        if "ab" not in s.cache:
            A, B, columns = [], [], {}
            for limit in self.limits:
                rows = limit.rows(s)
                if rows is not None:
                    at = sum(a.shape[1] for a in A)
                    columns[limit.name] = slice(at, at + rows[0].shape[1])
                    A.append(rows[0])
                    B.append(rows[1])
            s.cache["ab"] = (np.hstack(A), np.hstack(B))
            s.cache["columns"] = columns
        return s.cache["ab"]

    def _g(self, s, T: float) -> np.ndarray:
        """Constraint values (all >= 0 when feasible) of a shape at T, sample-major."""
        A, B = self._ab(s)
        return (1.0 - A / (T * T) - B).ravel()

    def _dg_dT(self, s, T: float) -> np.ndarray:
        return (2.0 * self._ab(s)[0] / T ** 3).ravel()

    def _P(self, s):
        """Normalised joint rates q' / qd_max (the power criterion's weights), else None."""
        return s.Qp / self.p.qd_max if self.criterion.uses_rates else None

    def _dens(self, s) -> np.ndarray:
        """Per-sample integrands (N, len(S)) of the criterion's S coefficients."""
        return self.criterion.integrands(s.H, s.G, self._P(s))[1]

    def _S(self, s) -> np.ndarray:
        """The criterion's S coefficients of a shape (cached on it)."""
        if "S" not in s.cache:
            s.cache["S"] = self.criterion.coefficients(s.lam, s.H, s.G, self._P(s))
        return s.cache["S"]

    def _cost(self, s, T: float) -> float:
        if not self.criterion.uses_torques:
            return T                                   # F = T
        return self.criterion.value(self._S(s), T)

    # -- derivatives: every sample depends only on its own (c, c', c'') ---------
    def _perturbations(self, s, orders=(0, 1, 2)) -> list:
        """The shape with one of c, c', c'' (order o in ``orders``) moved in
        one coordinate at every sample at once: 3 d grid evaluations, whatever
        K is. Samples are independent (IK, rates and load distribution are
        per sample), so each gives every sample's sensitivity to its own
        local variable. Evaluated stacked (``problem.probe_samples``: the
        moves of c in one call, those of c' and c'', which keep the IK, in
        another; each group once per shape); a group that fails (a probe
        beyond the workspace) is redone probe by probe, each forward, else
        backward."""
        got = s.cache.setdefault("pert", {})
        steps = {(o, c): float(h) for o in range(3) for c, h in enumerate(probe_steps(s.coords[o]))}
        groups = [[k for k in steps if k[0] == 0], [k for k in steps if k[0] > 0]]
        for group in groups:
            if group[0] in got or not any(k[0] in orders for k in group):
                continue
            if hasattr(self.p, "probe_samples"):
                self._check_budget()
                self.evaluations += len(group)
                try:
                    probes = self.p.probe_samples(s, [self._moved(s, o, c, steps[o, c]) for o, c in group],
                                                  dynamic=self.need_dynamics, internal=s.E is not None)
                except ShapeError:
                    pass
                else:
                    got.update((k, (steps[k], self._squeeze(sp, s.cache.get("internal"))))
                               for k, sp in zip(group, probes))
                    continue
            for o, c in group:
                got[o, c] = self._probe(s, o, c, steps[o, c])
        return [(o, c, got[o, c]) for o, c in steps if o in orders]

    @staticmethod
    def _moved(s, o: int, c: int, step: float) -> list:
        cs = [a.copy() for a in s.coords]
        cs[o][:, c] += step
        return cs

    def _probe(self, s, o: int, c: int, h: float):
        """(step, samples) of one probe, forward else backward; None if both fail."""
        for step in (h, -h):
            self._check_budget()
            self.evaluations += 1
            try:
                sp = self.p.samples(s.lam, *self._moved(s, o, c, step), dynamic=self.need_dynamics, near=s,
                                    internal=s.E is not None)
                return step, self._squeeze(sp, s.cache.get("internal"))
            except ShapeError:
                continue
        return None

    def _local(self, s, fun) -> np.ndarray:
        """d fun / d(local variables): (3, d, N, ...) for fun(samples) (N, ...)."""
        base = fun(s)
        D = np.zeros((3, self.p.dim) + base.shape)
        for o, c, got in self._perturbations(s):
            if got is not None:
                step, sp = got
                D[o, c] = (fun(sp) - base) / step
        return D

    def constraint_jacobian(self, x: np.ndarray, T: float):
        """d g / d (x, T) at a shape, dense (None if it is not evaluable):
        ``constraint_operator``'s matrix."""
        J = self.constraint_operator(x, T)
        return None if J is None else J.dense()

    def constraint_operator(self, x: np.ndarray, T: float, t_scale: float = 1.0):
        """d g / d (x, T / t_scale) at a shape as an operator
        (``row_jacobian.EpigraphJacobian``: the SQP forms only the rows it
        reads), None if the shape is not evaluable."""
        s, _ = self.evaluate(x)
        if s is None:
            return None
        exact = self._row_derivatives(s)
        if exact is not None:
            dA, dB = exact
        else:
            dA = self._local(s, lambda si: self._ab(si)[0]).transpose(2, 3, 0, 1)
            dB = self._local(s, lambda si: self._ab(si)[1]).transpose(2, 3, 0, 1)
        L = dA / (-T * T)
        L -= dB
        internal = self._internal_columns(s, T) if len(x) > self.n_knot else None
        return EpigraphJacobian(L, self.Bk, self.span, self._dg_dT(s, T) * t_scale, internal)

    def _row_derivatives(self, s):
        """d A, d B / d(local variables): (N, M, 3, d) each, in ``_ab``'s
        column order, from each limit's ``derivative`` on the shape's exact
        derivatives (``problem.derivatives``; the torques' with the planned
        internal wrench's part, which ``_squeeze`` adds; the clearance's
        ``_clearance_derivative``, where a sample is near enough for its
        row to move). None where the shape has no derivatives or a limit
        cannot say: then the rows are differenced on every probe
        (``_local``)."""
        ds = self._exact(s)
        if ds is None or not all(hasattr(limit, "derivative") for limit in self.limits):
            return None
        self._ab(s)                                    # the column order (s.cache["columns"])
        dA, dB = [], []
        for limit in self.limits:
            if limit.name in s.cache["columns"]:
                a, b = limit.derivative(s, ds)
                dA.append(a)
                dB.append(b)
        N, d = len(s.lam), self.p.dim
        local = lambda parts: np.concatenate(parts, axis=1).reshape(N, -1, 3, d)
        return local(dA), local(dB)

    def _exact(self, s) -> dict | None:
        """The shape's exact derivatives per sample in its local variables
        (``problem.derivatives``), H and G with the planned internal wrench's
        part (which ``_squeeze`` adds), the clearance's as a function
        (``_clearance_derivative``, called only where a limit needs it);
        None where the shape has none (cached on it)."""
        if "exact" not in s.cache:
            ds = self.p.derivatives(s) if hasattr(self.p, "derivatives") else None
            if ds is not None:
                v, E = s.cache.get("internal_values"), ds.pop("E")      # E: only for the squeeze's part
                if v is not None:
                    ds["H"] = ds["H"] + np.einsum("njiz,ni->njz", E, v[0])
                    ds["G"] = ds["G"] + np.einsum("njiz,ni->njz", E, v[1])
                if s.clearance is not None:
                    ds["clearance"] = lambda: self._clearance_derivative(s)
            s.cache["exact"] = ds
        return s.cache["exact"]

    def _clearance_derivative(self, s) -> np.ndarray:
        """(N, 3 d): d clearance / d(local variables): the problem's exact one
        (``problem.clearance_derivative``) where it has one, else
        differenced on the probes that move c (those of c' and c'' leave it)."""
        exact = self.p.clearance_derivative(s) if hasattr(self.p, "clearance_derivative") else None
        if exact is not None:
            return exact
        out = np.zeros((len(s.lam), 3 * self.p.dim))
        for _, c, got in self._perturbations(s, orders=(0,)):
            if got is not None:
                step, sp = got
                out[:, c] = (sp.clearance - s.clearance) / step
        return out

    def _internal_columns(self, s, T: float) -> InternalColumns:
        """d g / d (scaled internal-wrench values): the +-H and +-G columns of
        ``_ab`` move by +-E(lambda) times the splines' basis, exactly
        (``limits.Torque``'s rows: +H first, then -H)."""
        factor = np.array([1.0 / (T * T), 1.0])[:self.nu_parts]
        return InternalColumns(s.E, self._nu_basis(s.lam), s.cache["columns"]["torque"].start,
                               -factor * self.nu_scale[:self.nu_parts])

    def cost_gradient(self, x: np.ndarray, T: float):
        """d F / d (x, T) at a shape (None if it is not evaluable)."""
        s, _ = self.evaluate(x)
        if s is None:
            return None
        n = len(x)
        if not self.criterion.uses_torques:                               # F = T
            return np.concatenate([np.zeros(n), [1.0]])
        D = self._dens_derivative(s)                                      # (3, d, N, nS)
        dS = np.einsum("ockt,k,oki->tic", D, self.w, self.Bi) * self.span   # (nS, K, d)
        S = self._S(s)
        e = np.array(self.criterion.exponents, dtype=float)
        grads = [np.tensordot(T ** e, dS, axes=1).ravel()]
        if n > self.n_knot:
            grads.append(np.tensordot(T ** e, self._dS_dnu(s), axes=1).ravel())
        return np.concatenate(grads + [[float(np.sum(S * e * T ** (e - 1)))]])

    def _dens_derivative(self, s) -> np.ndarray:
        """d (per-sample integrands) / d(local variables): (3, d, N, nS),
        exact from the shape's derivatives (``_exact``,
        ``Criterion.integrand_derivatives``), else differenced on probes."""
        ds = self._exact(s)
        if ds is None:
            return self._local(s, self._dens)
        P = self._P(s)
        dP = ds["Qp"] / self.p.qd_max[None, :, None] if P is not None else None
        D = self.criterion.integrand_derivatives(s.H, s.G, P, ds["H"], ds["G"], dP)      # (N, nS, 3 d)
        N, nS, _ = D.shape
        return D.reshape(N, nS, 3, self.p.dim).transpose(2, 3, 0, 1)

    def cost_hessian(self, x: np.ndarray, T: float, t_scale: float = 1.0) -> np.ndarray | None:
        """The Gauss-Newton Hessian (n + 1, n + 1) of F / t_scale in (x, T /
        t_scale) at a shape: int J'J of the criterion's residuals
        (``residual_jacobian``); None where it has none (the SQP then keeps
        BFGS)."""
        got = self.residual_jacobian(x, T, t_scale)
        if got is None:
            return None
        J = got[1]
        M = J.reshape(-1, J.shape[2])                                   # (N R, n + 1), sample-major
        return M.T @ (M * np.repeat(self.w / t_scale, J.shape[1])[:, None])

    def residual_jacobian(self, x: np.ndarray, T: float, t_scale: float = 1.0) -> tuple | None:
        """(r (N, R), J = d r / d (x, T / t_scale) (N, R, n + 1)) of the
        criterion's residuals (``Criterion.residuals``: F = mu T + 1/2 sum_n
        w_n |r_n|^2) at a shape, through the spline basis and the
        internal-wrench splines' where x has them; None where the criterion
        is no sum of squares (minimum time) or the shape has no exact
        derivatives."""
        if not self.criterion.uses_torques:                  # F = T
            return None
        s, _ = self.evaluate(x)
        ds = self._exact(s) if s is not None else None
        if ds is None:
            return None
        P = self._P(s)
        dP = ds["Qp"] / self.p.qd_max[None, :, None] if P is not None else None
        got = self.criterion.residuals(s.H, s.G, P, T, ds["H"], ds["G"], dP)
        if got is None:
            return None
        r, dr, dr_dT = got                                                # (N, R), (N, R, 3 d), (N, R)
        N, R = r.shape
        dr = dr.reshape(N, R, 3, self.p.dim)
        columns = [np.einsum("nroc,onk,c->nrkc", dr, self.Bi, self.span).reshape(N, R, -1)]
        if len(x) > self.n_knot:
            columns.append(self._residual_nu(s, T))
        columns.append(dr_dT[:, :, None] * t_scale)
        return r, np.concatenate(columns, axis=2)

    def _residual_nu(self, s, T: float) -> np.ndarray:
        """d r / d (scaled internal-wrench values): (N, R, parts (K + 2) n_int).
        H and G move by E times the splines' basis (``_squeeze``), P not."""
        dE = np.einsum("nji,nk->njki", s.E, self._nu_basis(s.lam)).reshape(*s.E.shape[:2], -1)
        zero, P = np.zeros_like(dE), self._P(s)
        parts = [(dE, zero), (zero, dE)][:self.nu_parts]
        return np.concatenate([self.criterion.residuals(s.H, s.G, P, T, dH, dG, None)[1] * scale
                               for (dH, dG), scale in zip(parts, self.nu_scale)], axis=2)

    def _dS_dnu(self, s) -> np.ndarray:
        """d S / d (scaled internal-wrench values): (nS, parts, K + 2, n_int).
        The integrands are quadratic in (H, G): central differences per joint
        column are exact to rounding."""
        P = self._P(s)
        out = []
        for part in range(self.nu_parts):
            dD = []
            for j in range(s.H.shape[1]):
                val = []
                for h in (1e-4, -1e-4):
                    H, G = s.H.copy(), s.G.copy()
                    (H if part == 0 else G)[:, j] += h
                    val.append(self.criterion.integrands(H, G, P)[1])
                dD.append((val[0] - val[1]) / 2e-4)                      # (N, nS)
            dD = np.stack(dD, axis=1)                                    # (N, n, nS)
            out.append(np.einsum("njt,nji,nk,n->tki", dD, s.E, self._nu_basis(s.lam), self.w)
                       * self.nu_scale[part])
        return np.stack(out, axis=1)

    def polish(self, x0: np.ndarray, T0: float, max_iter: int, t_keep: float = 0.0,
               optima: list | None = None, gap: float | None = None, settle: int = 0) -> bool:
        """The SQP (``sqp.minimize``) on the epigraph from (x0, T0); True if it converged. settle:
        the iterations before the stall test (``Options.stall_iterations``' window) may end it
        (``Options.squeeze_settle_iterations``); t_keep: the least
        fraction of T a step leaves (``Options.t_keep``; 0: no bound); optima: earlier starts' best
        (cost, x) pairs this start stops at once it has joined one (``_joins``; None: none); gap:
        ``Options.stall_gap`` by default (inf: a stall counts however cheap the iterate)."""
        gap = self.o.stall_gap if gap is None else gap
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
            J = self.constraint_operator(x, T, t_scale=scale)
            if J is None:
                return np.zeros((self._m, n + 1))
            return J.dense() if self.o.solver == "slsqp" else J

        def f(z):
            x, T = split(z)
            s, _ = self.evaluate(x)
            return self._cost(s, T) / scale if s is not None else 1e3

        def df(z):
            x, T = split(z)
            grad = self.cost_gradient(x, T)
            if grad is None:
                return np.concatenate([np.zeros(n), [1.0]])
            return np.concatenate([grad[:-1] / scale, grad[-1:]])

        def hessian(z, lam):                      # the criterion's alone: no curvature of the rows
            x, T = split(z)
            return self.cost_hessian(x, T, t_scale=scale)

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
            history.append(self._start_best[0] if self._start_best is not None else math.inf)
            w = self.o.stall_iterations
            if len(history) > max(w, settle) and history[-1 - w] - history[-1] <= self.o.stall_rtol * abs(history[-1]) \
                    and _worst_violation(g(z)) <= self.o.stall_violation and not self._heading_lower(f(z) * scale, gap):
                raise _Stalled()
            if optima and self._joins(z[:n], f(z) * scale, g(z), optima):
                raise _Stalled()

        history: list[float] = []
        s0, _ = self.evaluate(x0)
        self._m = len(self._g(s0, T0))
        box = np.array([(0.0, 1.0)] * self.n_knot + [(-NU_BOX, NU_BOX)] * (n - self.n_knot)
                       + [(1e-3 / scale, 1e3 / scale)])
        z0 = np.concatenate([x0, [1.0]])
        try:
            if self.o.solver == "slsqp":
                return bool(minimize(f, z0, jac=df, method="SLSQP", bounds=box, callback=callback,
                                     constraints=[{"type": "ineq", "fun": g, "jac": dg}],
                                     options={"maxiter": max_iter, "ftol": 1e-9}).success)
            keep = np.full(len(z0), np.nan)
            keep[-1] = t_keep
            B0 = np.eye(n + 1)
            B0[self.n_knot:n, self.n_knot:n] *= NU_CURVATURE
            return sqp.minimize(f, df, g, dg, z0, box[:, 0], box[:, 1], callback=callback, max_iter=max_iter,
                                ftol=1e-9, keep=keep, B0=B0,
                                hessian=hessian if self.o.curvature == "gauss_newton" else None).success
        except _Stalled:
            return True

    def _heading_lower(self, cost: float, gap: float) -> bool:
        """Whether an iterate's epigraph cost lies more than the fraction
        ``gap`` (``Options.stall_gap``) below both the start's best shape's
        and the search's: then the start has not stalled."""
        best = min(self._start_best[0] if self._start_best is not None else math.inf,
                   self.best[0] if self.best is not None else math.inf)
        return cost < best * (1.0 - gap)

    def _joins(self, x: np.ndarray, cost: float, rows: np.ndarray, optima: list) -> bool:
        """Whether an iterate (scaled x, its epigraph cost and rows at the
        iterate's T) has reached an earlier start's optimum ((cost, x)
        pairs): nearly feasible (JOIN_VIOLATION), within
        ``Options.join_radius`` of it (RMS of the scaled knot values) and no
        better than it (within ``stall_rtol``) by either cost, the
        iterate's or its shape's at its closed-form T (the lower of the
        two: for minimum time the iterate's, for mixed criteria where the
        iterate's T is off the shape's best the shape's). Polishing on would
        only converge to that optimum again."""
        if not (self.o.join_radius > 0 and optima and _worst_violation(rows) <= JOIN_VIOLATION):
            return False
        _, t = self.evaluate(x)
        if t is None or not t.feasible:
            return False
        cost, k = min(cost, t.cost), self.n_knot
        return any(np.sqrt(np.mean((x[:k] - xo[:k]) ** 2)) <= self.o.join_radius
                   and cost >= co * (1 - self.o.stall_rtol) for co, xo in optima)

    # -- the whole search -----------------------------------------------------
    def candidates(self, random: bool = True) -> list[np.ndarray]:
        """Initial shapes (scaled): the straight path and each arm's
        joint-space interpolation, each under every one of
        ``Options.start_timings``, and (if ``random``) seeded random
        perturbations of them."""
        K, p, base = self.o.knots, self.p, []
        for timing in self.o.start_timings:
            fractions = self._start_fractions(timing)
            base.append(p.straight(K, fractions))
            try:
                base += p.joint_interpolations(K, fractions)
            except IKError:            # an endpoint an arm cannot interpolate from
                pass
        rng = np.random.default_rng(self.o.seed)
        amp = np.maximum(np.abs(p.goal - p.start), 0.05) * 0.3
        out = [self.scaled(b) for b in base]
        for i in range(self.o.random_candidates if random else 0):
            b = base[i % len(base)]
            out.append(self.scaled(b + rng.normal(size=b.shape) * amp))
        return [np.clip(x, 0.0, 1.0) for x in out]

    def detour_candidates(self, profile: str = "sine") -> list[np.ndarray]:
        """Shapes around an obstacle (scaled): the straight path bowed
        sideways or lifted along each translation axis, both ways, by two
        amplitudes in the bow's ``profile`` (``problem.detours``), and
        seeded perturbations of them (a seed per profile)."""
        rng = np.random.default_rng(self.o.seed + 1 + list(DETOUR_PROFILES).index(profile))
        base = self.p.detours(self.o.knots, profile=profile)
        amp = np.maximum(np.abs(self.p.goal - self.p.start), 0.05) * 0.1
        out = [self.scaled(b) for b in base]
        out += [self.scaled(b + rng.normal(size=b.shape) * amp) for b in base]
        return [np.clip(x, 0.0, 1.0) for x in out]

    def _start_fractions(self, timing: str) -> np.ndarray | None:
        """The path fractions (K,) of initial shapes' knots under ``timing`` (``START_TIMINGS``; None: even)."""
        law = START_TIMINGS[timing]
        return None if law is None else law(knot_lambdas(self.o.knots, self.o.knot_spacing)[1:-1])

    def _warm(self, knots: np.ndarray) -> list:
        """The one start of a warm search: (cost, x, T), T from its closed form
        even where it misses the clearance (the polish pushes it clear)."""
        x = self.scaled(knots)
        _, t = self.evaluate(x)
        if t is None or not math.isfinite(t.T):          # not even a timing: search afresh
            why = (t.reason if t is not None else self.first_reason) or "no timing"
            self.warm_missed = f"its shape has no timing here ({why}), searched cold"
            return self._rank_cold()
        return [(t.cost if t.feasible else math.inf, x, t.T)]

    def _rank_cold(self) -> list:
        """``_rank`` of the base shapes, and of all the initial shapes
        where fewer than ``Options.starts`` of those hold (the same ranking
        as of all at once, but for a perturbation better than the base
        shapes, which the measurements in ``Options`` never met; on that
        rare path the base shapes not judged in full are timed again)."""
        ranked = self._rank(self.candidates(random=False))
        return ranked if len(ranked) >= self.o.starts else self._rank(self.candidates())

    def _rank(self, xs) -> list:
        """The shapes of xs that hold every limit and the clearance, as
        (cost, x, T), cheapest first: the first ``Options.starts`` of them
        (all where fewer hold). The clearance, the costly check, is measured
        in cost order and only until that many hold it: the same shapes in
        the same order as measuring every one (the clearance makes a shape
        infeasible, never cheaper). Measuring all, `demo`'s ranking measured
        14 of its 15 shapes, half the ranking's time; the polish then paid
        part of that back, its clearances carrying fewer bounds from the
        collision pool (``CollisionModel.clearance``): side by side `demo`
        1.00-1.02x, Baxter 1.10-1.13x."""
        geometry = getattr(self.p, "collision", None) is not None
        timed = []
        for x in xs:
            key = x.tobytes()
            s, t = self._cache[key] if key in self._cache else self._motion(x, clearance=not geometry)
            if t is not None and not t.feasible:
                self.first_reason = self.first_reason or t.reason
            elif t is not None:
                timed.append((t.cost, x, s, t))
        timed.sort(key=lambda r: r[0])
        ranked = []
        for _, x, s, t in timed:
            if len(ranked) >= self.o.starts:
                break
            key = x.tobytes()
            if key in self._cache:                     # judged already (earlier, or a duplicate of xs)
                _, t = self._cache[key]
            else:
                if geometry:
                    self.p.measure_clearance(s)
                self._store(key, self._judge(x, s, t))
                _, t = self._cache[key]
            if t.feasible:
                ranked.append((t.cost, x, t.T))
        return ranked

    def run(self, warm: np.ndarray | None = None, internal: np.ndarray | None = None) -> Result:
        """Search from the initial shapes, or only from ``warm`` (knot values
        (K, d): a shape to polish again, e.g. under a wider clearance, or an
        earlier plan's); ``internal``: the planned internal wrench
        (``nu_of``'s form) the squeeze polish starts from (default none)."""
        stop, converged = "converged", False
        self.clear_tolerance = CLEARANCE_TOLERANCE if warm is None else WARM_CLEARANCE_TOLERANCE
        try:
            ranked = self._warm(warm) if warm is not None else self._rank_cold()
            for profile in DETOUR_PROFILES:          # blocked: try around the obstacles, one profile after another
                if ranked or self.closest_miss is None:
                    break
                ranked = self._rank(self.detour_candidates(profile))
            if not ranked and self.closest_miss is not None:        # still blocked: push the nearest misses clear
                ranked = self.near_misses()
            chosen = ranked[:self.o.starts]
            warm_start = warm is not None and not self.warm_missed
            t_keep = 0.0 if warm_start else self.o.t_keep
            for i, (cost, x, T) in enumerate(chosen):
                self.started += 1
                left = self.o.max_iterations - self.iterations
                # the stall window judges a warm start from its own shape (an earlier optimum), a ranked
                # start from its first better shape (its first iterations climb back; judged from its
                # own, one of ur5_over_barrier's moved goals stalled at 2.73 s against 1.07 s)
                self._start_best = (cost, x.copy()) if warm_start and math.isfinite(cost) else None
                try:
                    converged |= self.polish(x, T, max(1, left // (len(chosen) - i)), t_keep=t_keep,
                                             optima=list(self.start_bests), gap=math.inf if warm_start else None)
                finally:
                    if self._start_best is not None:
                        self.start_bests.append(self._start_best)
            if self.o.internal_forces and self.o.torque_limits and self.best is not None \
                    and self.iterations < self.o.max_iterations \
                    and self._torque_active(self.best[1], self.best[2].T):
                converged &= self.refine_internal(internal)
        except _Stop as e:
            stop = e.reason
        if stop == "converged" and not converged and self.best is not None:
            stop = "max_iterations" if self.iterations >= self.o.max_iterations else "converged"
        return self._result(stop)

    def decision(self, knots: np.ndarray, internal: np.ndarray | None) -> np.ndarray:
        """The scaled decision vector of knot values (K, d) and a planned
        internal wrench (``nu_of``'s form, None: none): nu_of's inverse."""
        return self._with_internal(self.scaled(knots), internal)

    def _with_internal(self, x: np.ndarray, internal: np.ndarray | None) -> np.ndarray:
        """The scaled shape x with a planned internal wrench's scaled values appended."""
        if internal is None or not self.nu_parts:
            return x
        return np.concatenate([x, (internal / self.nu_scale[:, None, None])[:self.nu_parts].ravel()])

    def refine_on(self, lam_extra: np.ndarray, knots: np.ndarray, internal: np.ndarray | None) -> Result:
        """Polish the shape (knots, internal) again on the search grid with
        the samples lam_extra added: where the final grid found limits
        peaking between the search's samples, which the search's optimum
        leans on (an exchange step: a grid's optimum is the problem's only
        where its samples hold the binding peaks), or a pair dipping below
        the clearance (the shape then starts infeasible there, from its
        closed-form T: the polish pushes it clear). A warm continuation of
        this search: its budgets, counters and starts carry on."""
        x = self.decision(knots, internal)
        self._grid(np.union1d(self.lam, lam_extra))
        self._cache.clear()
        self.best, self.top, self.start_bests, self._start_best = None, [], [], None
        stop = "converged"
        try:
            _, t = self.evaluate(x)
            if t is None or not math.isfinite(t.T):
                return self._result("converged")
            left = max(1, self.o.max_iterations - self.iterations)
            if not self.polish(x, t.T, left):
                stop = "max_iterations" if self.iterations >= self.o.max_iterations else "converged"
        except _Stop as e:
            stop = e.reason
        return self._result(stop)

    def _result(self, stop: str) -> Result:
        """The search's Result from its best shape."""
        starts = self.started
        if self.best is None:
            return Result(np.empty((0, self.p.dim)), None, None, [], [], 0, self.iterations, self.evaluations,
                          self.feasible, starts, time.monotonic() - self.t0, stop)
        _, x, t = self.best
        # the other starts' best shapes first (the search grid can rank two
        # optima the other way round from the final grid), then near-bests
        others = sorted((r for r in self.start_bests if r[1].tobytes() != x.tobytes()), key=lambda r: r[0])
        rest = others + self.top[1:]
        alternatives = [(self.knots_of(xa), self.nu_of(xa)) for _, xa in rest]
        costs = [c for c, _ in rest]
        return Result(self.knots_of(x), self.nu_of(x), t, alternatives, costs, len(others), self.iterations,
                      self.evaluations, self.feasible, starts, time.monotonic() - self.t0, stop)

    def _torque_active(self, x: np.ndarray, T: float, near: float = 0.99) -> bool:
        """Whether a torque limit is nearly active (|psi| >= near) at T: only
        then can internal wrenches shorten T."""
        s, _ = self.evaluate(x)
        return bool(self.torque.ratios(s, T).max() >= near)

    def refine_internal(self, internal: np.ndarray | None = None) -> bool:
        """Polish the best shape together with a planned internal wrench
        (dynamic mode): the grasp wrenches become w_rule + N(lambda) nu(lambda)
        with N the internal directions (``ld.internal_basis``) and
        nu = nu_H / T^2 + nu_G clamped cubic splines on the knots' abscissae,
        whose values join the decision variables. The closed chain is
        redundantly actuated: squeezing the object moves torque from the
        joints at their limits to joints with margin, which the linear rule
        (the least torque at every instant) never does. Torques stay
        psi = H' / T^2 + G' (H' = H + E nu_H, G' = G + E nu_G), so T keeps its
        closed form; derivatives in nu are exact. nu_G only where gravity loads
        the joints. Starts from nu = 0 (the linear rule's plan, which it can
        only improve: the best shape stays the search's unless beaten), or
        from ``internal`` (``nu_of``'s form: a warm start's), with the
        iterations the shape search left of max_iterations. True if it
        converged."""
        _, x0, t0 = self.best
        s, _ = self.evaluate(x0)
        self.nu_parts = 2 if np.abs(s.G).max() > 0.0 else 1
        x = np.concatenate([x0, np.zeros(self.nu_parts * (self.o.knots + 2) * self.p.n_internal)])
        s, _ = self.evaluate(x)                                  # nu = 0: the same shape, with E
        sigma = 1.0 / max(float(np.abs(s.E).max()), 1e-12)       # a unit moves psi by <= 1
        self.nu_scale = np.array([t0.T ** 2 * sigma, sigma])
        if internal is not None:
            x = self._with_internal(x0, internal)
        self._start_best = None
        return self.polish(x, t0.T, self.o.max_iterations - self.iterations, settle=self.o.squeeze_settle_iterations)


def _worst_violation(g: np.ndarray) -> float:
    """The largest violation of the rows g >= 0 (0 where all hold; ``sqp._violation`` is their sum)."""
    return float(max(0.0, -float(np.min(g)))) if len(g) else 0.0


def _xyz(X: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in X[:3, 3]) + ") m"
