"""The planner: a request in, a sampled closed-chain plan out (no rclpy).

``Planner.plan`` validates a request (every way it can be wrong has a
``PlanningError`` code, named as in coop_msgs/PlanError), builds the
``ClosedChainProblem`` of its scenario, runs the ``Search``, fixes T on a
final grid ten times denser than the search grid, and samples the result at
the requested period (always including t = T).

Load distribution: the search ranks shapes with the torque-optimal rule
(linear: T in closed form); in dynamic mode the best shape is then polished
with a planned internal wrench (``Search.refine_internal``), so a plan's
torque limits hold for the distribution ``torque_qp`` finds (the
torque-optimal wrenches wherever those are within the limits, the nearest
ones within the limits elsewhere): the dynamics node's default rule.
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pinocchio as pin

from coop_dynamics import blas, symbolic, symbolic_spatial
from coop_dynamics.closed_chain import inverse_dynamics
from coop_dynamics.closure import closure_residual, endpoint_pose, scenario_branches
from coop_dynamics.collision import collision_model
from coop_dynamics.model import arm_terms, build_chain
from coop_dynamics.parameters import fields, parameter
from coop_dynamics.system import Config, PlanDefaults, Scenario, planar_pose

from .criteria import NAMES as CRITERIA
from .problem import CLEARANCE_PADDING, ClosedChainProblem, PlanningError, ShapeError, endpoint_coordinates
from .search import Options, Search
from .points import controller_times
from .spline import SPACINGS, basis, dense_grid, knot_lambdas, rest_to_rest
from .timescale import Timing

MODES = ("dynamic", "kinematic")
LIMITS = {"knots": (1, 12), "max_iterations": (1, 100000), "max_seconds": (0.0, 600.0),
          "sample_period": (1e-4, 1.0), "clearance": (0.0, 1.0)}     # what a request may ask
CLEARANCE_ROUNDS = 3      # polishes with a wider padding when the final grid finds a pair closer than asked
DIP_ROUNDS = 4            # polishes of a shape that dipped below the clearance between search samples, on the
                          # search grid with the dip's samples added, while it dips elsewhere (measured: with 2,
                          # ur5_over_barrier's goal moved 9 mm gave 2.16 s, dipping at one barrier crossing, then
                          # the other, then both; with 4 1.04 s; the preset's own goal the same)
# The exchange step: where the final grid's cost exceeds the search grid's by more than EXCHANGE_GAP
# (relative), the search's optimum leans on limits that peak between its samples; the chosen shape is
# polished again (``Search.refine_on``) with the final grid's samples where a limit ratio exceeds ACTIVE
# added (every THIN-th of them, and each joint's peak), EXCHANGE_ROUNDS times. Measured: seed_example2
# dynamic 1.47 % -> 0.93 % above the converged optimum (its family's own optimum: 0.91 %), seed_example3
# kinematic 2.4 % -> 1.0 %, at up to 2x the planning time where it runs (a second round or every active
# sample: T within 0.01 % of this, up to 4x the time). Planar chains only (``_exchanges``): with URDF
# arms' numeric IK the added samples made planning 3-7x slower for T within 0.1 % (ur5_box_lift_turn
# 1.7 -> 11 s); with their compiled functions now (issue 16), the URDF rows' costs 0.06-0.10 % lower
# for 0.25 -> 0.33-0.36 s on baxter_box_transfer (its 0.30 s target; ur5_box_lift_turn: 132 samples
# added to 21, 0.2 s), and with only the local maxima above ACTIVE added (10 on ur5_box_lift_turn) still
# 0.33-0.36 s on Baxter, the planar rows up to 0.15 % worse under that rule. The refinements' clusters
# around each peak put most samples there (seed_example3 dynamic: 274, 1e-7 apart at the closest); one
# per THIN unrefined intervals (the largest ratio) planned that preset 1.32x faster but seed_example3
# with 4 uniform knots 0.15 % slower (10 samples against 48); dropping those closer than 0.2 of a final-grid step changed no T and saved ~5 %.
EXCHANGE_ROUNDS = 1
EXCHANGE_GAP = 5e-4
ACTIVE = 0.98
THIN = 4
WARM_USED = "polished"    # Plan.warm of a plan whose search polished its warm start alone
MAX_TRANSFER_S = 600.0    # s: the longest transfer planned (60,000 points at the default 10 ms; a fuzzed mu of
                          # 6.7e-239 gave T = 7e59 s, whose points no array could hold)
QUATERNION_TOLERANCE = 1e-3  # |q| - 1 accepted (4-digit quaternions typed by hand); q is normalised
FINAL_DENSITY = 10        # final grid = FINAL_DENSITY x the search grid's samples per segment
PEAK_BAND = 1e-3          # the final grid refines around every local maximum of a limit ratio above 1 - this
RIDING_SAMPLES = 8        # samples a round around each of those (``_riding``)
SAME_SHAPE = 1e-6         # scaled decision values: two starts that ended this close found the same shape
                          # (measured: baxter_box_transfer's two starts 3.5e-7 apart, other presets' 2e-4 or more)
PLANNING_RULE = "torque_optimal"   # the linear rule whose H / T^2 + G split the search limits


@dataclasses.dataclass
class PlanRequest:
    """A request, as the service carries it. None = the default. Poses are
    (position (3,) m, quaternion (x, y, z, w)) of the object's centre of
    mass in the world frame."""
    scenario: str = ""
    start: tuple | None = None
    goal: tuple | None = None
    criterion: str | None = None
    mu: float | None = None
    alpha: float | None = None
    mode: str | None = None
    knots: int | None = None
    knot_spacing: str | None = None
    max_iterations: int | None = None
    max_seconds: float | None = None
    seed: int = 0
    sample_period: float | None = None
    effort: bool | None = None
    clearance: float | None = None           # m between every checked pair of collision bodies
    start_pose: np.ndarray | None = None     # 4x4 object pose: overrides start (the arms' measured state)


@dataclasses.dataclass
class Defaults:
    """What a request leaves unset: the one source of the planning node's
    parameters (``PARAMETERS``: name, description and range from each
    field's metadata; ``config/coop.params.yaml`` repeats the values, a test
    holds them equal). The search's budget and settings default to the
    search library's own (``search.Options``); random_candidates is a
    library setting only."""
    scenario: str = parameter("demo", "Scenario planned when a request names none", name="default_scenario")
    max_iterations: int = parameter(Options.max_iterations, "Search iterations when a request gives 0",
                                    LIMITS["max_iterations"], name="default_max_iterations")
    max_seconds: float = parameter(Options.max_seconds, "s: search wall-time budget when a request gives 0",
                                   (0.01, 600.0), name="default_max_seconds")
    sample_period: float = parameter(0.01, "s: output sample period when a request gives 0 (the points' "
                                     "largest spacing)", LIMITS["sample_period"])
    per_segment: int = parameter(Options.per_segment, "Search grid intervals per knot segment (the final grid "
                                 f"has {FINAL_DENSITY}x)", (2, 64), name="search_grid")
    starts: int = parameter(Options.starts, "Shapes polished by the SQP (multi-start)", (1, 16), name="search_starts")
    random_candidates: int = Options.random_candidates
    solver: str = Options.solver                        # search.SOLVERS (a library setting, like the above)
    t_keep: float = Options.t_keep                      # the SQP's bound on T's steps (a library setting)
    squeeze_settle_iterations: int = Options.squeeze_settle_iterations   # before the squeeze may stall (library)
    join_radius: float = Options.join_radius            # when a start has joined an earlier optimum (library)
    start_timings: tuple = Options.start_timings        # the initial shapes' knots along their paths (library)
    curvature: str = Options.curvature                  # the SQP's curvature of the mixed criteria where the
                                                        # exchange step runs (library; ``_exchanges``)
    internal_forces: bool = parameter(Options.internal_forces, "Dynamic mode: also plan the internal (squeeze) "
                                      "wrench, so the limits hold under the torque_qp rule (False: under "
                                      "torque_optimal)", name="plan_internal_forces")
    effort: bool = parameter(False, "Fill the points' effort with the closed-chain torques (under the plan's "
                             "load-distribution rule) unless a request asks for them", name="effort_feed_forward")
    clearance: float = parameter(0.01, "m: least distance between every checked pair of collision bodies when "
                                 "neither the request nor the scenario gives one", LIMITS["clearance"])


PARAMETERS = fields(Defaults)


@dataclasses.dataclass(frozen=True)
class Settings:
    """A request resolved against its scenario and the defaults, validated
    (``Planner.settings``): start and goal are 4x4 object poses (world
    frame); the rest as in ``PlanRequest`` and ``Defaults``. The budget's
    defaults are what a re-evaluation of a known shape needs (``resample``)."""
    scenario: Scenario
    start: np.ndarray
    goal: np.ndarray
    criterion: str
    mu: float
    alpha: float
    mode: str
    knots: int
    knot_spacing: str
    seed: int = 0
    max_iterations: int = 1
    max_seconds: float = 1.0
    sample_period: float = 0.01
    effort: bool = False
    clearance: float = 0.0


@dataclasses.dataclass
class Plan:
    """A planned transfer. t: (M,) sample times (s), t[-1] = T; per arm
    (system order) Q, Qd, Qdd: (M, n_a) rad, rad/s, rad/s^2; object: (M, 4, 4)
    poses of the object's centre of mass, world frame; timing: bounds and
    binding of T on the final grid; partial: the budget ran out or the
    search was cancelled before it converged; internal: the planned internal
    wrench (``Search.nu_of``), None where the torque-optimal rule's torques
    fit; distribution: the load-distribution rule under which the torque
    limits hold (``torque_optimal``, or ``torque_qp`` when internal is set)."""
    scenario: str
    system: str
    criterion: str
    mu: float
    alpha: float
    mode: str
    knots: int
    knot_spacing: str
    seed: int
    arm_names: list[str]
    joint_names: list[list[str]]
    t: np.ndarray
    Q: list[np.ndarray]
    Qd: list[np.ndarray]
    Qdd: list[np.ndarray]
    object: np.ndarray
    knot_values: np.ndarray
    internal: np.ndarray | None
    distribution: str
    start: np.ndarray
    goal: np.ndarray
    T: float
    cost: float
    timing: Timing
    partial: bool
    stop_reason: str
    iterations: int
    evaluations: int
    feasible_evaluations: int
    starts: int
    wall_time: float
    closure_position: float
    closure_orientation: float
    effort: list[np.ndarray] | None = None
    clearance: float = 0.0                    # m asked between every checked pair
    min_clearance: float = math.inf           # m: the closest checked pair's distance over the plan (inf: no geometry)
    closest_pair: tuple[str, str] = ("", "")  # that pair's bodies
    closest_time: float = math.nan            # s: when
    warm: str = ""                            # "": a cold search; WARM_USED: the warm start's shape alone was
                                              # polished; else why it was not used (then a cold search ran)


@dataclasses.dataclass(frozen=True)
class WarmStart:
    """What a later request needs of a plan to start its search from it
    (``Planner.plan(warm=...)``): its system, its object path (the spline's
    interior knot values (K, d) at ``knot_spacing``'s abscissae, in the
    coordinates of its own chart: ``problem.endpoint_coordinates``) and its
    endpoints (4x4, world frame), and its planned internal wrench. A few
    hundred bytes: a node keeps many."""
    system: str
    knots: int
    knot_spacing: str
    knot_values: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    internal: np.ndarray | None = None       # its planned internal wrench (``Plan.internal``), None: none

    @classmethod
    def of(cls, plan: "Plan") -> "WarmStart":
        return cls(plan.system, plan.knots, plan.knot_spacing, np.array(plan.knot_values),
                   np.array(plan.start), np.array(plan.goal),
                   None if plan.internal is None else np.array(plan.internal))

def _finite(label: str, v) -> None:
    v = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(v)):
        raise PlanningError("NON_FINITE", f"{label} contains NaN or an infinite number: {v.tolist()}; "
                            "every number must be finite")


def _in(label: str, v, lo, hi, code: str, lo_open=False, hi_open=False) -> None:
    ok = (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        interval = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        raise PlanningError(code, f"{label} = {v:g} is out of range; accepted: {interval}")


def request_endpoint(label: str, pose, planar: bool) -> np.ndarray:
    """The 4x4 pose of a (position, quaternion xyzw), or PlanningError
    NON_FINITE / BAD_QUATERNION / NOT_PLANAR (a planar system's poses have
    z = 0 and a rotation about z only)."""
    p, q = np.asarray(pose[0], float), np.asarray(pose[1], float)
    _finite(f"{label} position", p)
    _finite(f"{label} orientation", q)
    n = float(np.linalg.norm(q))
    if abs(n - 1.0) > QUATERNION_TOLERANCE:
        raise PlanningError("BAD_QUATERNION", f"{label} orientation quaternion has norm {n:.6g}; it must be "
                            f"a unit quaternion (norm 1 within {QUATERNION_TOLERANCE:g}), e.g. w = 1 for no rotation")
    q = q / n                       # typed quaternions are rounded: accept and normalise
    if not planar:
        T = np.eye(4)
        T[:3, :3] = pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()
        T[:3, 3] = p
        return T
    if abs(p[2]) > 1e-9 or math.hypot(q[0], q[1]) > 1e-9:
        raise PlanningError("NOT_PLANAR", f"{label} pose has z = {p[2]:g} m and roll/pitch part "
                            f"(qx, qy) = ({q[0]:g}, {q[1]:g}); this system is planar: z = 0 and a "
                            "rotation about z only (qx = qy = 0)")
    return planar_pose(p[0], p[1], 2.0 * math.atan2(q[2], q[3]))


class Planner:
    """Plans requests on a configuration (``coop_dynamics.system.Config``)."""

    def __init__(self, config: Config, defaults: Defaults | None = None, check_collisions: bool = True,
                 compiled: bool = True):
        self.config, self.defaults = config, defaults or Defaults()
        self.check_collisions = check_collisions      # False: ignore all geometry (benchmarks' reference)
        self.use_compiled = compiled                  # False: the numeric path only (tests' and benchmarks' reference)
        self._chains: dict = {}
        self._collisions: dict = {}

    def chain(self, system: str):
        if system not in self._chains:
            self._chains[system] = build_chain(self.config.systems[system])
        return self._chains[system]

    def compiled(self, system: str):
        """The system's compiled evaluator (``coop_dynamics.symbolic``, for
        URDF arms ``symbolic_spatial``; built or loaded from the disk cache
        on first use), None where there is none (a chain neither models, no
        C compiler, ``compiled=False``)."""
        if not self.use_compiled:
            return None
        chain = self.chain(system)
        return (symbolic if chain.system.planar else symbolic_spatial).compiled(chain, PLANNING_RULE)

    def prepare(self) -> None:
        """Build every configured system's models and compiled evaluator,
        and every scenario's collision model, now, not on its first request
        (a cold disk cache compiles the evaluators: a few seconds per planar
        system, 20-40 s per URDF arm pair; the collision models load their
        meshes: 51 ms for the UR5 pair's scenarios, 102 ms for Baxter's,
        which each scenario's first request paid before)."""
        for name in sorted(self.config.systems):
            self.chain(name)
            self.compiled(name)
        for name in sorted(self.config.scenarios):
            self.collision(self.config.scenarios[name])

    # -- request -> settings ----------------------------------------------------
    def settings(self, req: PlanRequest) -> Settings:
        """The request with every default filled in, validated (PlanningError)."""
        d = self.defaults
        name = req.scenario or d.scenario
        if name not in self.config.scenarios:
            raise PlanningError("UNKNOWN_SCENARIO", f"unknown scenario {name!r}; scenarios: "
                                f"{', '.join(sorted(self.config.scenarios))}")
        sc = self.config.scenarios[name]
        s = {"scenario": sc, "seed": int(req.seed)}          # the fields of the Settings returned
        for key in ("mu", "alpha", "max_seconds", "sample_period", "clearance"):
            v = getattr(req, key)
            if v is not None:
                _finite(key, v)
        for f in dataclasses.fields(PlanDefaults):      # the scenario's where the request leaves it unset
            v = getattr(req, f.name)
            s[f.name] = getattr(sc.plan, f.name) if v is None or v == "" else v
        s["mu"], s["alpha"], s["knots"] = float(s["mu"]), float(s["alpha"]), int(s["knots"])
        if s["criterion"] not in CRITERIA:
            raise PlanningError("BAD_CRITERION", f"unknown criterion {s['criterion']!r}; criteria: {', '.join(CRITERIA)}")
        _in("mu", s["mu"], 0.0, 1.0, "BAD_CRITERION", lo_open=True, hi_open=True)
        _in("alpha", s["alpha"], 0.0, 1.0, "BAD_CRITERION")
        if s["mode"] not in MODES:
            raise PlanningError("BAD_MODE", f"unknown mode {s['mode']!r}; modes: {', '.join(MODES)}")
        _in("knots", s["knots"], *LIMITS["knots"], "BAD_KNOTS")
        if s["knot_spacing"] not in SPACINGS:
            raise PlanningError("BAD_KNOTS", f"unknown knot spacing {s['knot_spacing']!r}; spacings: "
                                f"{', '.join(SPACINGS)}")
        s["max_iterations"] = d.max_iterations if req.max_iterations is None else int(req.max_iterations)
        _in("max_iterations", s["max_iterations"], *LIMITS["max_iterations"], "BAD_BUDGET")
        s["max_seconds"] = d.max_seconds if req.max_seconds is None else float(req.max_seconds)
        _in("max_seconds", s["max_seconds"], *LIMITS["max_seconds"], "BAD_BUDGET", lo_open=True)
        s["sample_period"] = d.sample_period if req.sample_period is None else float(req.sample_period)
        s["effort"] = d.effort if req.effort is None else bool(req.effort)
        _in("sample_period", s["sample_period"], *LIMITS["sample_period"], "BAD_SAMPLE_PERIOD")
        s["clearance"] = float(req.clearance or (d.clearance if sc.plan.clearance is None else sc.plan.clearance))
        _in("clearance", s["clearance"], *LIMITS["clearance"], "BAD_CLEARANCE")
        chain = self.chain(sc.system)
        if req.start_pose is not None:       # from the arms' state: the goal is the request's or the scenario's
            s["start"] = np.asarray(req.start_pose, dtype=float)
            s["goal"] = (endpoint_pose(chain, sc.goal) if req.goal is None
                         else request_endpoint("goal", req.goal, chain.system.planar))
            return Settings(**s)
        if (req.start is None) != (req.goal is None):
            raise PlanningError("MISSING_POSE", f"{'goal' if req.goal is None else 'start'} pose missing: give both "
                                "start and goal poses, or neither (the scenario's)")
        if req.start is None:
            s["start"], s["goal"] = endpoint_pose(chain, sc.start), endpoint_pose(chain, sc.goal)
        else:
            planar = chain.system.planar
            s["start"] = request_endpoint("start", req.start, planar)
            s["goal"] = request_endpoint("goal", req.goal, planar)
        return Settings(**s)

    # -- planning -----------------------------------------------------------------
    def plan(self, req: PlanRequest, progress=None, warm: WarmStart | None = None) -> Plan:
        """Plan a request. Raises PlanningError with the reason when the
        request is invalid or no feasible shape is found. ``warm``: an
        earlier plan of the same system to start from (a replanner's fast
        path): its object path moved to this request's endpoints
        (``warm_knots``) is the search's only start, polished to the local
        optimum nearest it, not the multi-start's best (where that shape
        has no timing here, the search runs cold; ``Plan.warm`` says which).
        BLAS runs on one thread meanwhile (``coop_dynamics.blas``)."""
        with blas.one_thread():
            return self._plan(req, progress, warm)

    def _plan(self, req: PlanRequest, progress, warm: WarmStart | None) -> Plan:
        t0 = time.monotonic()
        s = self.settings(req)
        sc = s.scenario
        chain = self.chain(sc.system)
        if warm is not None and warm.system != sc.system:
            raise PlanningError("UNKNOWN_PLAN", f"the warm start is a plan of system {warm.system!r}, this request "
                                f"plans scenario {sc.name!r} of system {sc.system!r}; accepted: a plan of the "
                                "same system")
        search = self._search(s, progress)
        problem = search.p
        problem.check_endpoints(s.mode == "dynamic")
        internal = None if warm is None else warm_internal(warm, s.knots, s.knot_spacing)
        warm = None if warm is None else warm_knots(warm, problem, s.knots, s.knot_spacing)
        warm_shape = (warm, internal)
        warm_note = "" if warm is None else WARM_USED        # Plan.warm
        for round_ in range(CLEARANCE_ROUNDS):
            res = search.run(warm, internal if round_ == 0 else None)
            if round_ == 0 and warm is not None:
                warm_note = search.warm_missed or warm_note
                if res.timing is None and search.warm_missed is None:        # the warm start led nowhere
                    warm_note = f"its polish found no feasible shape ({search.first_reason}), searched cold"
                    res = search.run()
                elif res.timing is not None and search.warm_missed is None:
                    # stuck far from the optimum (demo warm-started 15 cm from its goal, near the workspace's
                    # edge, stalled at once at 2.06 s; its base shapes start at 1.21 s, cold: 0.79 s): cold too.
                    # Measured on warm plans from goals moved 1 cm (none searched cold), two runs: 0.98-1.09x
                    # their time, seed_example2's 17 ms plans 1.15-1.17x.
                    base = search.base_cost(below=res.timing.cost)
                    if base < res.timing.cost:
                        warm_note = (f"its polish ended at cost {res.timing.cost:.4g}, above the initial shapes' "
                                     f"{base:.4g}: searched cold too")
                        res = search.run()              # the same search: its best stays the best of both
            elif round_ > 0 and res.timing is None:         # the last round's shape cannot be padded: afresh
                res = search.run()
            if res.timing is None:
                raise _no_shape(search, res)
            try:
                choice = _final_choice(search, res)
                break
            except _Closer as e:           # every candidate dips below the clearance between search samples
                if res.stop_reason == "cancelled":
                    raise PlanningError("COLLISION", str(e)) from None
                choice, again = _clear_dips(search, _Missed(res.knots, res.internal, res.timing.cost, e))
                if choice is not None:
                    res = again
                    break
                if round_ == CLEARANCE_ROUNDS - 1:
                    raise PlanningError("COLLISION", str(e)) from None
                problem.padding += e.short + 1e-3          # keep more, polishing the best shape again
                search, warm = Search(problem, search.o, progress), res.knots
        missed = choice.missed             # a better shape that dipped below the clearance between samples
        if missed is not None and res.stop_reason != "cancelled" and missed.cost < choice.final.cost:
            better, again = _clear_dips(search, missed)
            if better is not None and better.final.cost < choice.final.cost:
                res, choice = again, better
        (knots, internal), final, close, peaks = choice.shape, choice.final, choice.close, choice.peaks
        for _ in range(EXCHANGE_ROUNDS):       # the search grid missed peaks its optimum leans on
            if not (_exchanges(problem) and res.stop_reason == "converged" and len(peaks)
                    and final.cost > res.timing.cost * (1 + EXCHANGE_GAP)):
                break
            res = search.refine_on(peaks, knots, internal)
            try:
                better = _final_choice(search, res, compare=1, alternatives=False) if res.timing else None
            except PlanningError:
                better = None
            if better is None or not better.final.cost < final.cost:
                break
            (knots, internal), final, close, peaks = better.shape, better.final, better.close, better.peaks
        if warm_note == WARM_USED:         # never worse than the warm start's own shape (a repeated request)
            kept = _warm_kept(search, *warm_shape, final)
            if kept is not None:
                (knots, internal), final, close = kept.shape, kept.final, kept.close
        T = final.T
        if "closest_time" in close:
            close = dict(close, closest_time=close["closest_time"] * T)
        if T > MAX_TRANSFER_S:         # a criterion that weighs time too little: its optimum runs for ages
            raise PlanningError("BAD_CRITERION", f"the {s.criterion} optimum is T = {T:.4g} s, longer than the "
                                f"{MAX_TRANSFER_S:g} s a transfer may take: mu = {s.mu:g} weighs time too little "
                                "for this transfer; accepted: a larger mu (or min_time)")
        if s.sample_period > T:
            raise PlanningError("SAMPLE_PERIOD_TOO_LONG",
                                f"sample_period = {s.sample_period:g} s is longer than the planned "
                                f"transfer T = {T:.4f} s; accepted: at most T")
        distribution = "torque_qp" if internal is not None else problem.rule
        t = self._point_times(search, knots, T, s, distribution)
        out = search.shape(knots, t / T, clearance=False)
        Q = problem.arm_joints(out.Q)
        Qd, Qdd = problem.arm_joints(out.Qp / T), problem.arm_joints(out.Qpp / T ** 2)
        effort = (inverse_dynamics(chain, Q, Qd, Qdd, rule=distribution).tau
                  if s.effort else None)
        if close and not close["closest_pair"][0]:      # nothing within the search's margin: measure it all
            d, pair = problem.collision.clearance(Q, out.X, math.inf)
            k = int(np.argmin(d))
            close = {"min_clearance": float(d[k]), "closest_pair": problem.collision.pair_names(int(pair[k])),
                     "closest_time": float(t[k])}
        pos, rot = closure_residual(chain, [arm_terms(am, q, dynamics=False).pose
                                            for am, q in zip(chain.arms, Q)])
        return Plan(
            scenario=sc.name, system=sc.system, criterion=s.criterion, mu=s.mu, alpha=s.alpha,
            mode=s.mode, knots=s.knots, knot_spacing=s.knot_spacing, seed=s.seed,
            arm_names=chain.system.arm_names,
            joint_names=[am.spec.joint_names for am in chain.arms], t=t, Q=Q,
            Qd=Qd, Qdd=Qdd, effort=effort,
            object=out.X, knot_values=knots, internal=internal, distribution=distribution,
            start=s.start, goal=s.goal, T=T, cost=final.cost,
            timing=final, partial=res.stop_reason != "converged", stop_reason=res.stop_reason,
            iterations=res.iterations, evaluations=res.evaluations,
            feasible_evaluations=res.feasible_evaluations, starts=res.starts,
            wall_time=time.monotonic() - t0, closure_position=float(pos.max()),
            closure_orientation=float(rot.max()), clearance=s.clearance,
            warm=warm_note, **close)

    def _point_times(self, search: Search, knots, T: float, s: Settings, distribution: str) -> np.ndarray:
        """The published points' times: the fixed-period grid, the spline's
        knots, and wherever a trajectory controller's interpolation between
        them would stray from the plan (``points.controller_times``)."""
        p, chain = search.p, self.chain(s.scenario.system)
        grid = np.concatenate([sample_times(T, s.sample_period),
                               knot_lambdas(s.knots, s.knot_spacing) * T])

        def motion(t):
            out = search.shape(knots, np.clip(t / T, 0.0, 1.0), clearance=False)
            return out.Q, out.Qp / T, out.Qpp / T ** 2

        def torques(t, Q, Qd, Qdd):
            d = inverse_dynamics(chain, p.arm_joints(Q), p.arm_joints(Qd), p.arm_joints(Qdd), rule=distribution)
            return np.hstack(d.tau)
        if not s.effort:
            return controller_times(motion, grid, p.qd_max, p.qdd_max)
        effort_max = np.concatenate([am.spec.limits("effort") for am in chain.arms])
        return controller_times(motion, grid, p.qd_max, p.qdd_max, torques, effort_max)


    def collision(self, scenario):
        """The collision model of a scenario's system with its obstacles (None: no geometry)."""
        if not self.check_collisions:
            return None
        if scenario.name not in self._collisions:
            compiled = self.compiled(scenario.system)
            self._collisions[scenario.name] = collision_model(self.chain(scenario.system), scenario.environment,
                                                              getattr(compiled, "joint_poses", None))
        return self._collisions[scenario.name]

    def _search(self, s: Settings, progress=None) -> Search:
        sc, d = s.scenario, self.defaults
        chain = self.chain(sc.system)
        problem = ClosedChainProblem(chain, s.start, s.goal, scenario_branches(chain, sc), PLANNING_RULE,
                                     collision=self.collision(sc), clearance=s.clearance,
                                     compiled=self.compiled(sc.system))
        opts = Options(criterion=s.criterion, mu=s.mu, alpha=s.alpha,
                       torque_limits=s.mode == "dynamic", knots=s.knots, per_segment=d.per_segment,
                       random_candidates=d.random_candidates, starts=d.starts,
                       max_iterations=s.max_iterations, max_seconds=s.max_seconds, seed=s.seed,
                       knot_spacing=s.knot_spacing,
                       internal_forces=d.internal_forces and s.mode == "dynamic", solver=d.solver,
                       t_keep=d.t_keep, squeeze_settle_iterations=d.squeeze_settle_iterations,
                       join_radius=d.join_radius, start_timings=d.start_timings,
                       curvature=d.curvature if _exchanges(problem) else "bfgs")
        return Search(problem, opts, progress)

    def resample(self, plan: Plan, t: np.ndarray):
        """The plan's shape at other times t (s, within [0, T]): per arm Q, Qd,
        Qdd lists and object poses (M, 4, 4) (for checks on denser grids)."""
        sc = self.config.scenarios[plan.scenario]
        s = Settings(scenario=sc, start=plan.start, goal=plan.goal, criterion=plan.criterion, mu=plan.mu,
                     alpha=plan.alpha, mode=plan.mode, knots=plan.knots, knot_spacing=plan.knot_spacing,
                     seed=plan.seed)                  # the motion only: no clearance measured
        search = self._search(s)
        out = search.shape(plan.knot_values, np.asarray(t) / plan.T, clearance=False)
        p, T = search.p, plan.T
        return p.arm_joints(out.Q), p.arm_joints(out.Qp / T), p.arm_joints(out.Qpp / T ** 2), out.X


def warm_knots(warm: WarmStart, problem: ClosedChainProblem, K: int, spacing: str) -> np.ndarray:
    """Knot values (K, d) at ``spacing``'s abscissae of warm's object path
    moved to the problem's endpoints: c(lambda) + (1 - w) (start - c(0)) +
    w (goal - c(1)), w = ``spline.rest_to_rest``(lambda), each in its own
    chart (spatial rotations relative to its start's orientation), within
    the problem's knot box. With w = lambda, as before, the knots moved at
    a speed the clamped ends cannot reach: demo's goal moved 1 cm in -y
    started 10 % above the new optimum's T, against 4.5 % with w (the
    three moved goals of test_warm_start: 10, 14, 12 iterations against 6,
    13, 12)."""
    _, a, b = endpoint_coordinates(problem.planar, problem.rotates, warm.start, warm.goal)
    lam = knot_lambdas(K, spacing)[1:-1, None]
    c = basis(warm.knots, lam[:, 0], spacing=warm.knot_spacing)[0] @ np.vstack([a, warm.knot_values, b])
    w = rest_to_rest(lam)
    return np.clip(c + (1.0 - w) * (problem.start - a) + w * (problem.goal - b), problem.lower, problem.upper)


def warm_internal(warm: WarmStart, K: int, spacing: str) -> np.ndarray | None:
    """warm's planned internal wrench (``Search.nu_of``'s form: spline
    values on the knots' abscissae, ends included) at ``spacing``'s K + 2
    abscissae; None if it planned none."""
    if warm.internal is None:
        return None
    B = basis(warm.knots, knot_lambdas(K, spacing), spacing=warm.knot_spacing)[0]
    return np.einsum("nk,pki->pni", B, warm.internal)


class _Closer(PlanningError):
    """The final grid finds a checked pair closer than the clearance; short:
    by how much (m); where: the lambdas of every sample of that grid closer
    than the clearance and of their neighbours."""

    def __init__(self, message: str, short: float, where: np.ndarray | None = None):
        super().__init__("COLLISION", message)
        self.short, self.where = short, where


def _no_shape(search: Search, res) -> PlanningError:
    """The error when the search found no feasible shape at all."""
    if res.stop_reason == "cancelled":
        return PlanningError("CANCELLED", "cancelled before any feasible shape was found")
    if search.closest_miss is not None:
        short, _, _, where = search.closest_miss
        p = search.p
        kept = (f" (the search keeps {p.target:.4f} m: {p.target - p.clearance:.4f} m more than the clearance, "
                "where the final grid found pairs closer between its samples)" if p.padding > CLEARANCE_PADDING else "")
        return PlanningError("COLLISION", f"no collision-free shape found ({res.evaluations} shapes tried, the "
                             f"straight path, detours around the obstacles and their polish); the closest "
                             f"misses by {short:.4f} m {where}{kept}")
    return PlanningError("INFEASIBLE", "no feasible trajectory shape found "
                         f"({res.evaluations} shapes tried): {search.first_reason or 'unknown'}")


@dataclasses.dataclass
class _Missed:
    """A candidate shape, (knots, internal), ranked ahead of the chosen one
    (search cost ``cost``) that failed on the final grid only for a pair
    closer than the clearance between the search's samples (``closer``)."""
    knots: np.ndarray
    internal: np.ndarray | None
    cost: float
    closer: _Closer


@dataclasses.dataclass
class _Choice:
    """The shape to plan with, (knots, internal), its final timing, its
    closest approach (``Plan`` fields), its active samples
    (``_final_timing``) and the best candidate ahead of it that missed only
    its clearance (None: none did)."""
    shape: tuple
    final: Timing
    close: dict
    peaks: np.ndarray
    missed: _Missed | None = None


def _exchanges(problem) -> bool:
    """Whether the exchange step (EXCHANGE_ROUNDS) runs on a problem's
    plans: on planar chains. The search's Gauss-Newton curvature
    (``Options.curvature``) runs only there too: it converges more tightly
    onto the search grid's optimum, which without the exchange step the
    final grid alone judges. Measured on ur5_box_lift_turn (time_torque,
    BFGS -> Gauss-Newton without the exchange step): the preset 20 -> 12
    iterations, 0.23 -> 0.15 s, cost +0.15 % (its search-grid cost 0.075 %
    lower, the gap to the final grid 2.2e-4 -> 2.4e-3); on 12 goals moved 2
    cm the cost +0.037 % on average (-0.17 .. +0.41 %). With the exchange
    step on both, Gauss-Newton's cost was the lower on all 12 goals
    (-0.01 .. -0.11 %), but both took 0.35-0.37 s."""
    return problem.planar


def _final_choice(search: Search, res, compare: int | None = None, alternatives: bool = True) -> _Choice:
    """The candidates are the search result ``res``'s best shape and (if
    ``alternatives``) its alternatives. Of the first ``compare`` of them (by
    default 1 + the other starts' best shapes), the one with the best cost
    on the final grid (the search grid can rank two optima the other way
    round); if none of them holds on the final grid (a shape can touch the
    edge of the workspace, or come closer than the clearance, between
    search samples), the first of the others that does; with the first
    candidate ahead of the chosen one that missed only its clearance
    (``_Choice.missed``). Raises _Closer when the only failures are pairs
    closer than the clearance, or the best shape's is (the others may fail
    otherwise: ur5_over_barrier with its goal moved 1 cm and a longer stall
    window had one of nine fail the final grid's numeric IK, and the plan
    ended INFEASIBLE where its best shape, polished clear, plans)."""
    candidates = [(res.knots, res.internal)] + (res.alternatives if alternatives else [])
    costs = [res.timing.cost] + res.alternative_costs
    compare = 1 + res.n_start_bests if compare is None else compare
    errors, good, missed, tried = [], [], None, []
    lower = _search_cost_is_a_lower_bound(search)
    for i, cand in enumerate(candidates):
        if i >= compare and good:
            break
        x = search.decision(*cand)
        if good and i < compare and (any(len(x) == len(y) and np.abs(x - y).max() <= SAME_SHAPE for y in tried)
                                     or lower and costs[i] >= min(g.final.cost for g in good)):
            continue                        # the same shape again, or one whose final cost cannot be lower
        tried.append(x)
        try:
            good.append(_Choice(cand, *_final_timing(search, *cand)))
        except _Closer as e:
            errors.append(e)
            if missed is None and not good:
                missed = _Missed(cand[0], cand[1], costs[i], e)
        except PlanningError as e:
            errors.append(e)
    if good:
        return dataclasses.replace(min(good, key=lambda g: g.final.cost), missed=missed)
    closer = [e for e in errors if isinstance(e, _Closer)]
    if closer and (len(closer) == len(errors) or errors[0] is closer[0]):   # the best dips: polish it clear
        raise min(closer, key=lambda e: e.short)
    raise PlanningError("INFEASIBLE", f"none of the {len(candidates)} best shapes holds on the final grid; "
                        f"the best: {errors[0]}")


def _warm_kept(search: Search, knots: np.ndarray, internal: np.ndarray | None, final: Timing):
    """The warm start's own shape (knots, internal) as a _Choice where it
    holds on the final grid at a lower cost than ``final`` (the polished
    plan's), else None. The polish optimises the search grid's cost; where
    the warm start is itself a final-grid optimum (a repeated request, the
    plan of an exchange step) the polish can leave it for a search-grid
    optimum that leans on peaks between samples: seed_example3 repeated
    warm came out 1.3e-3 slower than the plan it started from. Skipped
    where its search-grid cost already bounds its final one from below
    and is no lower than ``final``'s (a moved goal's start, mostly: the
    final grid costs a planar warm plan about 9 ms, its search grid 1)."""
    if _search_cost_is_a_lower_bound(search):
        try:                                # the shape's timing alone: no budget, no search records
            t = search.timing(search.shape(knots, internal=internal, clearance=False))
        except ShapeError:
            return None
        if not t.feasible or t.cost >= final.cost:
            return None
    try:
        kept = _Choice((knots, internal), *_final_timing(search, knots, internal))
    except PlanningError:                   # _Closer included: it misses the clearance between samples
        return None
    return kept if kept.final.cost < final.cost else None


def _search_cost_is_a_lower_bound(search: Search) -> bool:
    """Whether a shape's cost on the search grid bounds its final-grid
    cost from below: for minimum time (F = T) where the final grid holds
    every search sample (T is the largest of its samples' lower bounds and
    a finer grid only adds samples). The mixed criteria's integrals change
    with the grid either way."""
    if search.criterion.uses_torques:
        return False
    lam = dense_grid(search.o.knots, search.o.per_segment * FINAL_DENSITY, search.o.knot_spacing)
    return bool(np.isclose(search.lam[:, None], lam[None, :], rtol=0, atol=1e-12).any(axis=1).all())


def _clear_dips(search: Search, missed: _Missed):
    """(choice, search result) of the shape that dipped below the clearance
    between the search's samples, polished again on the search grid with
    the dip's samples added (``Search.refine_on``, from the dipping shape:
    the polish pushes it clear), again where it then dips elsewhere, at most
    DIP_ROUNDS times; (None, None) if no round's shape holds."""
    for _ in range(DIP_ROUNDS):
        again = search.refine_on(missed.closer.where, missed.knots, missed.internal)
        if again.timing is None:
            break
        try:
            return _final_choice(search, again), again
        except _Closer as e:           # it dips elsewhere too
            missed = _Missed(again.knots, again.internal, again.timing.cost, e)
        except PlanningError:
            break
    return None, None


def _closest(search: Search, s) -> dict:
    """The shape's closest approach on grid s (``Plan`` fields); raises
    _Closer where a pair comes closer than the clearance."""
    p = search.p
    if s.clearance is None:
        return {}
    k = int(np.argmin(s.clearance))
    d = float(s.clearance[k])
    if d < p.clearance:
        dips = np.flatnonzero(s.clearance < p.clearance)
        raise _Closer(f"a pair comes closer than the clearance between the search's samples, at lambda "
                      f"{s.lam[k]:.4f}: {p.gap(int(s.pair[k]), d)}", p.clearance - d,
                      s.lam[np.unique(np.clip(np.concatenate([dips - 1, dips, dips + 1]), 0, len(s.lam) - 1))])
    if s.pair[k] < 0:
        return {"min_clearance": d, "closest_pair": ("", ""), "closest_time": math.nan}
    return {"min_clearance": d, "closest_pair": p.collision.pair_names(int(s.pair[k])),
            "closest_time": float(s.lam[k])}


def _final_timing(search: Search, knots: np.ndarray, internal: np.ndarray | None = None, rounds: int = 3,
                  near: float = 0.98) -> tuple[Timing, dict, np.ndarray]:
    """T of the chosen shape on the final grid (FINAL_DENSITY x denser than
    the search grid), refined where the limits are nearly active: around the
    sample where each joint's velocity, acceleration or torque ratio peaks at
    the current T (ratios above ``near``), 20 more samples between its
    neighbours, ``rounds`` times; so too around the clearance's closest
    approaches (``_dips``), and with RIDING_SAMPLES around every other
    local maximum within PEAK_BAND of a limit (``_riding``). The peaks
    between samples are then found to about (h / 400)^2 of the grid step
    h, so the limits and the clearance hold on any grid. Also the closest approach (``_closest``: raises
    _Closer where a pair comes closer than the clearance; closest_time as lambda) and the
    lambdas where the limits are active (``ACTIVE``; every THIN-th of them
    and each peak: the exchange step's samples, ``Search.refine_on``)."""
    lam = dense_grid(search.o.knots, search.o.per_segment * FINAL_DENSITY, search.o.knot_spacing)
    s = None
    for r in range(rounds + 1):
        try:
            s = search.shape(knots, lam, internal, known=s)     # a round reuses the last one's samples
        except ShapeError as e:
            raise PlanningError("INFEASIBLE", f"the best shape fails on the final grid: {e}") from None
        t = search.timing(s)
        if not t.feasible:
            raise PlanningError("INFEASIBLE", f"the best shape fails on the final grid: {t.reason}")
        close = _closest(search, s)
        ratios = _ratios(search, s, t.T)
        peaks = _peaks(ratios, near)
        refine = np.union1d(peaks, _dips(search, s))
        riding = np.setdiff1d(_riding(ratios), refine)
        if r == rounds or not (len(refine) or len(riding)):
            act = _active(ratios, ACTIVE)
            return t, close, np.union1d(lam[act[::THIN]], lam[peaks])
        extra = [_between(lam, k, 20) for k in refine] + [_between(lam, k, RIDING_SAMPLES) for k in riding]
        lam = np.unique(np.concatenate([lam] + extra))


def _between(lam: np.ndarray, k: int, n: int) -> np.ndarray:
    """n lambdas evenly between grid sample k's neighbours (ends excluded)."""
    return np.linspace(lam[max(k - 1, 0)], lam[min(k + 1, len(lam) - 1)], n + 2)[1:-1]


def _dips(search: Search, s, band: float = 1e-3) -> np.ndarray:
    """Grid indices where the clearance has a local minimum within ``band``
    (m) of the clearance asked: the final grid refines there as around the
    limits' peaks (between its samples a pair can come closer than any of
    them shows: ur5_over_barrier's box 52 um closer to the barrier, and on
    one search variant's plan 0.27 mm inside the clearance)."""
    d = s.clearance
    if d is None or len(d) < 3:
        return np.empty(0, int)
    k = np.flatnonzero((d[1:-1] <= d[:-2]) & (d[1:-1] <= d[2:])) + 1
    return k[d[k] < search.p.clearance + band]


def _ratios(search: Search, s, T: float) -> list[np.ndarray]:
    """Each limit's (N, n) ratio to its limit at T (those that scale with T:
    velocity, acceleration and, with torque limits, the normalised torques)."""
    return [r for r in (lim.ratios(s, T) for lim in search.limits) if r is not None]


def _active(ratios: list[np.ndarray], near: float) -> np.ndarray:
    """Grid indices where any limit ratio (``_ratios``) exceeds ``near``."""
    return np.flatnonzero(np.max([R.max(axis=1) for R in ratios], axis=0) > near)


def _peaks(ratios: list[np.ndarray], near: float) -> np.ndarray:
    """Grid indices where a joint's velocity, acceleration or torque ratio
    (``_ratios``) peaks above ``near``: one per limit and joint."""
    return np.unique([int(np.argmax(R[:, j])) for R in ratios
                      for j in np.flatnonzero(R.max(axis=0) > near)]).astype(int)


def _riding(ratios: list[np.ndarray], band: float = PEAK_BAND) -> np.ndarray:
    """Grid indices of every local maximum of a limit ratio (``_ratios``)
    within ``band`` of the limit. A plan can ride a limit at many local
    maxima, and each may rise above it between samples, not only each
    joint's largest (``_peaks``): seed_example3's dynamic plan rode one
    joint's velocity limit at 15 (0.99990-1.0), and one the largest sample
    did not mark rose to 1 + 4.1e-6 between the final grid's samples. The
    final grid refines around them with RIDING_SAMPLES samples a round:
    after 3 rounds the samples around such a peak are (2 / 9)^3 h ~ h / 90
    apart (h: the final grid's step), so what the peak rises above its
    samples falls ~1e4 times (4e-6 -> 5e-10); 20, as around the largest,
    cost that plan 30 % more time."""
    out = [np.empty(0, int)]
    for R in ratios:
        if len(R) >= 3:
            mid = R[1:-1]
            out.append(np.flatnonzero(((mid >= R[:-2]) & (mid >= R[2:]) & (mid > 1.0 - band)).any(axis=1)) + 1)
    return np.unique(np.concatenate(out)).astype(int)


def sample_times(T: float, period: float) -> np.ndarray:
    """0, period, 2 period, ... < T, and T itself (s): strictly increasing."""
    n = int(math.floor(T / period * (1 + 1e-12)))
    t = np.arange(n + 1) * period
    t = t[t < T - 1e-9 * max(T, 1.0)]
    return np.append(t, T)
