"""Planner benchmark: T and planning time per preset, criterion and mode,
against the seed thesis's T and two references computed here with the same
limits:

- T_toppra: toppra's time-optimal parameterisation of the planner's own joint
  path (velocity, acceleration and, in dynamic mode, the closed-chain torque
  limits through the same load-distribution rule): the best any time scaling
  of that path can do;
- T_collocation: direct collocation (casadi + IPOPT, ``collocation.py``) of
  the minimum-time transfer on the closed chain with the internal forces free
  (the physical limit of the task), converged: solved on the grids
  collocation.GRIDS (N = 60, 120, 240) from the planner's plan, the finest
  also from the straight object path, T per N in T_collocation_by_N; the
  reference is the finest grid's T, or, where only velocities are limited
  (T(N) - T* ~ 1/N), the extrapolated limit (collocation_reference says
  which). A solve that did not converge gives no T and no time
  (collocation_starts: converged / tried). collocation_time_s: the solve from
  the straight path on the finest grid (the collocation as a method of its own).
  Spatial presets (URDF arms): ``collocation_spatial.py``, its grids
  (N = 30, 60); collocation_min_clearance: the closest checked collision
  pair at the collocation solution's nodes (m; the collocation models no
  collision geometry, the planner keeps its scenario's clearance).

``--reuse-references``: take each row's collocation fields (T per N, statuses,
reference, its time and peak ratio) from the previous bench/results/planner.json
row of the same problem and knots instead of solving again (the reference is
the problem's, not the planner's: a rerun after a change to the planner then
takes minutes, not half an hour); such rows say ``collocation_reused: true``.

plan_time_s: median over 5 seeds, each planned by a fresh Planner prepared as a
planning node prepares its own at start-up (``Planner.prepare``: models,
compiled functions, collision models; its collision pool empty, no earlier
plan's bounds to carry); seeds_spread: (max - min) / min of their T.
Rows of a scenario's defaults also: first_plan_s, one_off_s,
first_plan_empty_cache_s (``first_plan``: the first plan after start-up,
medians over fresh processes).
Writes bench/results/planner.json. Targets (issue 4): T within 2 % of
T_collocation (minimum time), planning median <= 1 s and <= a tenth of the
collocation time, seeds_spread <= 0.5 %. collocation_peak_ratio_torque_optimal:
the peak |torque| / limit of the collocation's trajectory (started from the
planner's plan) under the planner's torque-optimal load distribution: above 1
where the optimum relies on internal forces that the linear rule does not
produce. T_linear_rule (dynamic minimum-time rows): the planner without the
planned internal wrench (``Defaults(internal_forces=False)``: limits under
the torque-optimal rule), seed 0. In dynamic mode T_toppra times the plan's
path under the torque-optimal rule (toppra needs a rule linear in the
accelerations): a plan that squeezes can be faster than it. Spatial presets (issue 8): planning
median under 10 s; issue 16: T within 2 % of their collocation reference.
"""
import json
import math
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import collocation  # noqa: E402
import collocation_spatial  # noqa: E402
from benchio import write_results  # noqa: E402
from coop_dynamics.closed_chain import inverse_dynamics  # noqa: E402
from coop_dynamics.loading import load_config  # noqa: E402
from coop_dynamics.kinematics import object_motion  # noqa: E402
from coop_dynamics.model import arm_terms  # noqa: E402
from coop_planner.planner import Defaults, Planner, PlanRequest  # noqa: E402

# a realistic acceleration limit on the seed presets' joints (rad/s^2), which have none: with none,
# the optimum needs infinite acceleration at the ends, which no real arm (nor the spline) has
ACCEL = 30.0
# (scenario or (scenario, acceleration limit of its system), request overrides)
UNIFORM4 = {"knots": 4, "knot_spacing": "uniform"}          # the thesis's knots
CASES = [
    ("demo", {}), ("demo", {"mode": "kinematic"}), ("demo", {"criterion": "time_torque"}),
    ("demo", UNIFORM4),
    ("demo", {"knots": 12, "knot_spacing": "uniform", "max_seconds": 60.0, "max_iterations": 1000}),
    ("vertical_3r_time_torque", {}),
    ("seed_example1", {}), ("seed_example1", UNIFORM4), (("seed_example1", ACCEL), {}),
    ("seed_example1_dynamic", {}), ("seed_example1_dynamic", UNIFORM4),
    ("seed_example2", {}), ("seed_example2", UNIFORM4), ("seed_example2", {"mode": "dynamic"}),
    ("seed_example3", {}), ("seed_example3", UNIFORM4), ("seed_example3", {"mode": "dynamic"}),
    ("ur5_box_lift_turn", {}), ("ur5_box_lift_turn", {"criterion": "min_time"}),
    ("baxter_box_transfer", {}), ("baxter_box_transfer", {"criterion": "min_time"}),
]
SEEDS = range(5)


def with_acceleration_limit(config, system: str, a: float):
    """The configuration with every joint of ``system`` limited to |qdd| <= a."""
    import dataclasses
    sy = config.systems[system]
    arms = tuple(dataclasses.replace(arm, joints=tuple(dataclasses.replace(j, acceleration=a) for j in arm.joints))
                 for arm in sy.arms)
    return dataclasses.replace(config, systems={**config.systems, system: dataclasses.replace(sy, arms=arms)})


def toppra_T(planner, plan, dynamic: bool) -> float:
    """toppra on the plan's joint path (both arms stacked), same limits."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint
    ta.setup_logging("WARNING")
    chain = planner.chain(plan.system)
    lam = np.linspace(0.0, 1.0, 801)
    Q, _, _, _ = planner.resample(plan, lam * plan.T)
    Q = np.hstack(Q)
    # by joint-space arc length: the planner's shape starts and ends at rest
    # (dq/dlambda = 0), a degenerate path parameter for toppra
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
    path = ta.SplineInterpolator(s / s[-1], Q)
    qd = np.concatenate([am.spec.limits("velocity") for am in chain.arms])
    qdd = np.concatenate([am.spec.limits("acceleration") for am in chain.arms])
    qdd = np.where(np.isfinite(qdd), qdd, 1e6)
    cons = [constraint.JointVelocityConstraint(np.stack([-qd, qd], axis=1)),
            constraint.JointAccelerationConstraint(np.stack([-qdd, qdd], axis=1), discretization_scheme=0)]
    if dynamic:
        split = np.cumsum([am.n for am in chain.arms])[:-1]

        def inv_dyn(q, v, a):
            d = inverse_dynamics(chain, [x[None] for x in np.split(q, split)], [x[None] for x in np.split(v, split)],
                                 [x[None] for x in np.split(a, split)])
            return np.concatenate([r[0] for r in d.ratio])
        n = len(qd)
        cons.append(constraint.SecondOrderConstraint.joint_torque_constraint(
            inv_dyn, np.stack([-np.ones(n), np.ones(n)], axis=1), np.zeros(n), discretization_scheme=0))
    # collocation discretisation on 401 grid points (coarser grids are visibly conservative)
    inst = algo.TOPPRA(cons, path, gridpoints=np.linspace(0, 1, 401), parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0, 0)
    return float(traj.duration) if traj is not None else float("nan")


def straight_guess(planner, plan):
    """The plan with its shape replaced by the straight object path (knots on
    the line from start to goal) and that shape's own closed-form T."""
    import dataclasses
    from coop_planner.search import Options, Search
    from coop_planner.problem import ClosedChainProblem
    from coop_dynamics.closure import scenario_branches
    chain = planner.chain(plan.system)
    sc = planner.config.scenarios[plan.scenario]
    problem = ClosedChainProblem(chain, plan.start, plan.goal, scenario_branches(chain, sc))
    search = Search(problem, Options(knots=plan.knots, torque_limits=plan.mode == "dynamic",
                                     knot_spacing=plan.knot_spacing))
    knots = problem.straight(plan.knots)
    try:
        t = search.timing(search.shape(knots))
    except ValueError:            # the straight path leaves the workspace: the joint-space one
        knots = problem.joint_interpolations(plan.knots)[0]
        t = search.timing(search.shape(knots))
    return dataclasses.replace(plan, knot_values=knots, T=t.T if t.feasible else plan.T * 2)


def solution_clearance(planner, plan, traj) -> float | None:
    """The smallest signed distance (m) over the scenario's checked collision
    pairs at a collocation solution's nodes (per arm (Q, Qd, Qdd), each
    (N + 1, n_a)): the collocation models no collision geometry, so its
    optimum may pass closer than the planner's clearance (or through a
    body). None where the scenario checks no pair."""
    collision = planner.collision(planner.config.scenarios[plan.scenario])
    if collision is None:
        return None
    chain = planner.chain(plan.system)
    Q, Qd, Qdd = traj[chain.ref]
    X, _, _ = object_motion(chain, arm_terms(chain.arms[chain.ref], Q, Qd, Qdd), Qd, Qdd)
    d, _ = collision.clearance([a[0] for a in traj], X, math.inf)
    return float(d.min())


def share_references(rows):
    """Rows of one problem (scenario, mode, acceleration limit: the same
    start, goal and limits, whatever the planner's knots) share the best
    collocation reference any of them found: the extrapolated limit where
    one row has it (velocity-only problems: a coarser grid of another row may
    not have converged), else the lowest finest-grid T."""
    groups = {}
    for r in rows:
        if r["T_collocation"] is not None:
            groups.setdefault((r["scenario"], r["mode"], r.get("acceleration_limit")), []).append(r)
    for group in groups.values():
        ext = [r for r in group if r["collocation_reference"] == "extrapolated"]
        best = min(ext or group, key=lambda r: r["T_collocation"])
        for r in group:
            r["T_collocation"], r["collocation_reference"] = best["T_collocation"], best["collocation_reference"]
            if r["criterion"] == "min_time":
                r["vs_collocation"] = r["T"] / r["T_collocation"] - 1
            if r["T_linear_rule"]:
                r["linear_rule_vs_collocation"] = r["T_linear_rule"] / r["T_collocation"] - 1
    return rows


FIRST_PLAN_PROCESSES = 3      # fresh processes per scenario (a first plan happens once in each)


def _first_plan_run(scenario: str, *extra: str) -> dict:
    """``first_plan.py`` in a fresh subprocess: its JSON line."""
    run = subprocess.run([sys.executable, str(ROOT / "bench" / "first_plan.py"), scenario, *extra],
                         capture_output=True, text=True, check=True)
    return json.loads(run.stdout.strip().splitlines()[-1])


def first_plan(scenario: str) -> dict:
    """first_plan_s: the first plan in a fresh process, the compiled
    functions in the disk cache (a node restart; this run has filled it),
    median over FIRST_PLAN_PROCESSES processes; one_off_s its excess over
    the same plan again in those processes (the median of their second
    plans: loading the chain and its function); first_plan_empty_cache_s:
    the same with an empty cache, once (the functions built: a new system
    or library version)."""
    runs = [_first_plan_run(scenario) for _ in range(FIRST_PLAN_PROCESSES)]
    first = statistics.median(r["first_plan_s"] for r in runs)
    with tempfile.TemporaryDirectory() as empty:
        built = _first_plan_run(scenario, "--cache", empty)
    return {"first_plan_s": first, "one_off_s": first - statistics.median(r["second_plan_s"] for r in runs),
            "first_plan_empty_cache_s": built["first_plan_s"]}


def _f(v, digits: int) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


COLLOCATION_FIELDS = ("T_collocation", "collocation_reference", "T_collocation_by_N", "T_collocation_extrapolated",
                      "collocation_starts", "collocation_converged_starts", "collocation_time_s",
                      "collocation_peak_ratio_torque_optimal", "collocation_min_clearance")


def _key(r) -> tuple:
    return (r["scenario"], r["criterion"], r["mode"], r["knots"], r["knot_spacing"], r.get("acceleration_limit"))


def previous_references() -> dict:
    """The last run's collocation fields per row key (``_key``)."""
    rows = json.loads((ROOT / "bench" / "results" / "planner.json").read_text())
    return {_key(r): {k: r.get(k) for k in COLLOCATION_FIELDS} for r in rows if r.get("T_collocation") is not None}


def main(argv):
    reuse = previous_references() if "--reuse-references" in argv else None
    base_config = load_config(ROOT / "config")
    rows = []
    for scenario, kw in CASES:
        config, accel = base_config, None
        if isinstance(scenario, tuple):              # (scenario, acceleration limit on its system)
            scenario, accel = scenario
            config = with_acceleration_limit(base_config, base_config.scenarios[scenario].system, accel)
        times, Ts, plans = [], [], []
        for seed in SEEDS:
            planner = Planner(config)
            planner.prepare()
            t0 = time.perf_counter()
            plan = planner.plan(PlanRequest(scenario=scenario, seed=seed, **kw))
            times.append(time.perf_counter() - t0)
            Ts.append(plan.T)
            plans.append(plan)
        plan = plans[0]
        dynamic = plan.mode == "dynamic"
        T_top = toppra_T(planner, plan, dynamic)
        minimum = plan if plan.criterion == "min_time" else planner.plan(
            PlanRequest(scenario=scenario, criterion="min_time", **{k: v for k, v in kw.items() if k != "criterion"}))
        colloc = None
        key = (scenario, plan.criterion, plan.mode, plan.knots, plan.knot_spacing, accel)
        if reuse is not None and key in reuse:            # filled from the last run below
            T_col = col_time = colloc_peak = colloc_clear = None
        elif plan.criterion == "min_time":
            reference = collocation if planner.config.systems[plan.system].planar else collocation_spatial
            guesses = {"plan": minimum, "straight": straight_guess(planner, minimum)}
            colloc = collocation.converged(planner, minimum, guesses, grids=reference.GRIDS, torque_limits=dynamic,
                                           transcription=reference.solve)
            T_col = colloc["T_reference"]
            col_time = colloc["grids"][-1]["time_s"]
            # what the collocation optimum asks of the planner's load distribution: the peak
            # |torque| / limit of its trajectory under the torque-optimal rule (1 = it would do)
            colloc_peak = colloc_clear = None
            if colloc["solution"] is not None:
                traj, chain = colloc["solution"], planner.chain(plan.system)
                colloc_peak = inverse_dynamics(chain, *[[a[i] for a in traj] for i in range(3)]).peak_ratio
                colloc_clear = solution_clearance(planner, plan, traj)
        else:                      # time + torque rows: their minimum-time problem is another row's
            T_col = col_time = colloc_peak = colloc_clear = None
        T_lin = None
        if dynamic and plan.criterion == "min_time":       # a plan without a squeeze is the linear rule's
            T_lin = plan.T if plan.internal is None else Planner(config, Defaults(internal_forces=False)).plan(
                PlanRequest(scenario=scenario, **kw)).T
        ref = config.scenarios[scenario].reference
        grids = colloc["grids"] if colloc else []
        rows.append({"scenario": scenario, "criterion": plan.criterion, "mode": plan.mode, "knots": plan.knots,
                     "knot_spacing": plan.knot_spacing, "acceleration_limit": accel,
                     "T": plan.T, "distribution": plan.distribution, "T_linear_rule": T_lin,
                     "T_seed": ref.get("T_seed") if accel is None else None, "T_toppra": T_top,
                     "T_collocation": T_col,
                     "collocation_reference": colloc["reference"] if colloc else None,
                     "T_collocation_by_N": {str(g["N"]): g["T"] for g in grids},
                     "T_collocation_extrapolated": colloc["T_extrapolated"] if colloc else None,
                     "collocation_starts": ({str(g["N"]): g["status"] for g in grids} if colloc else None),
                     "collocation_converged_starts": (f"{colloc['converged_starts']}/{colloc['tried_starts']}"
                                                      if colloc else None),
                     "plan_time_s": statistics.median(times), "collocation_time_s": col_time,
                     "seeds_spread": (max(Ts) - min(Ts)) / min(Ts),
                     "collocation_peak_ratio_torque_optimal": colloc_peak,
                     "collocation_min_clearance": colloc_clear,
                     "vs_collocation": plan.T / T_col - 1 if plan.criterion == "min_time" and T_col else None,
                     "linear_rule_vs_collocation": T_lin / T_col - 1 if T_lin and T_col else None,
                     "vs_toppra": plan.T / T_top - 1 if plan.criterion == "min_time" else None})
        if reuse is not None and key in reuse:
            rows[-1].update(reuse[key], collocation_reused=True)
            T_c = rows[-1]["T_collocation"]
            rows[-1]["vs_collocation"] = plan.T / T_c - 1
            rows[-1]["linear_rule_vs_collocation"] = T_lin / T_c - 1 if T_lin else None
        if not kw and accel is None:                # each scenario's defaults: the first plan after start-up
            rows[-1].update(first_plan(scenario))
        r = rows[-1]
        write_results("planner", rows)           # row by row: a long run keeps what it measured
        print(f"{scenario:<24}{r['criterion']:<12}{r['mode']:<10}{r['knots']:>3}  T {r['T']:.4f}  "
              f"toppra {r['T_toppra']:.4f}  colloc {_f(r['T_collocation'], 4)} ({r['collocation_reference']}, "
              f"{r['collocation_converged_starts']} starts converged)  "
              f"plan {r['plan_time_s']:.2f} s  colloc {_f(r['collocation_time_s'], 2)} s  "
              f"spread {100 * r['seeds_spread']:.2f} %", flush=True)
    share_references(rows)
    print()
    head = (f"{'scenario':<24}{'criterion':<18}{'mode':<10}{'K':>3} {'spacing':<8}{'T':>9}{'T_lin':>9}{'T_seed':>8}"
            f"{'T_toppra':>10}{'T_colloc':>10}{'T/Tc-1':>8}{'plan s':>8}{'colloc s':>9}{'spread':>8}")
    print(head)
    for r in rows:
        seed = f"{r['T_seed']:.2f}" if r["T_seed"] is not None else "-"
        vs = f"{100 * r['vs_collocation']:.1f}%" if r["vs_collocation"] is not None else "-"
        print(f"{r['scenario']:<24}{r['criterion']:<18}{r['mode']:<10}{r['knots']:>3} {r['knot_spacing']:<8}"
              f"{r['T']:>9.4f}{_f(r['T_linear_rule'], 4):>9}{seed:>8}"
              f"{r['T_toppra']:>10.4f}{_f(r['T_collocation'], 4):>10}{vs:>8}{r['plan_time_s']:>8.2f}"
              f"{_f(r['collocation_time_s'], 2):>9}{100 * r['seeds_spread']:>7.2f}%")
    write_results("planner", rows)


if __name__ == "__main__":
    main(sys.argv)
