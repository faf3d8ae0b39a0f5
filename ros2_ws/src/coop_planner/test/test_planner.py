"""The planner against its promises: limits on a denser grid (checked by the
closed-chain inverse dynamics, independently of the H / T^2 + G split),
exact endpoints at rest, closure, determinism, closed-form T, and the
specific reasons of infeasible requests."""
import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from coop_dynamics.closed_chain import inverse_dynamics
from coop_dynamics.closure import closure_residual
from coop_dynamics.model import arm_terms
from coop_planner import criteria
from coop_planner.planner import FINAL_DENSITY, Defaults, Planner, PlanRequest, PlanningError

# (scenario, request overrides): every preset, both modes, all criteria
CASES = [
    ("demo", {}),
    ("demo", {"mode": "kinematic"}),
    ("vertical_3r_time_torque", {}),
    ("demo", {"criterion": "time_torque_power", "mu": 0.3, "alpha": 0.4}),
    ("seed_example1", {}),
    ("seed_example1_dynamic", {}),
    ("seed_example2", {}),
    ("seed_example2", {"criterion": "time_torque"}),   # kinematic limits, torques in the cost: no multiplier at its end
    ("seed_example3", {}),
    ("seed_example3", {"mode": "dynamic"}),     # its optimum hugs arm 1's outer reach
    ("seed_example1", {"knots": 4, "knot_spacing": "uniform"}),   # the thesis's knots
    ("ur5_box_lift_turn", {}),                  # spatial: two UR5 (URDF), 6D rigid grasps
    ("ur5_box_lift_turn", {"criterion": "min_time"}),
    ("baxter_box_transfer", {}),                # spatial: Baxter's 7-joint arms, e0 held
]
IDS = [f"{s}-{'-'.join(f'{k}={v}' for k, v in kw.items()) or 'default'}" for s, kw in CASES]


def dense_times(plan):
    """A time grid ten times denser than the planner's final grid."""
    segments = plan.knots + 1
    per_segment = Defaults().per_segment * FINAL_DENSITY * 10
    return np.linspace(0.0, plan.T, segments * per_segment + 1)


@pytest.mark.parametrize("scenario,kw", CASES, ids=IDS)
def test_limits_hold_on_a_ten_times_denser_grid(planner, plan_of, scenario, kw):
    plan = plan_of(scenario, **kw)
    chain = planner.chain(plan.system)
    t = dense_times(plan)
    Q, Qd, Qdd, _ = planner.resample(plan, t)
    tol = 1e-9
    for am, q, qd, qdd in zip(chain.arms, Q, Qd, Qdd):
        spec = am.spec
        assert np.all(q >= spec.limits("lower") - tol) and np.all(q <= spec.limits("upper") + tol)
        assert np.max(np.abs(qd) / spec.limits("velocity")) <= 1 + tol
        assert np.max(np.abs(qdd) / spec.limits("acceleration")) <= 1 + tol
    # the torques of the rule the plan states (torque_qp where it planned the
    # internal wrench: some distribution within the limits at every sample)
    dyn = inverse_dynamics(chain, Q, Qd, Qdd, rule=plan.distribution)
    if plan.mode == "dynamic":
        assert not dyn.qp_infeasible.any(), f"no distribution fits at t = {t[dyn.qp_infeasible][:5]}"
        assert dyn.peak_ratio <= 1 + tol, f"peak |torque|/limit {dyn.peak_ratio}"
    # some limit is active: the plan is not needlessly slow (minimum time) ...
    if plan.criterion == "min_time":
        peaks = [max(np.max(np.abs(qd) / am.spec.limits("velocity")),
                     np.max(np.abs(qdd) / am.spec.limits("acceleration"))) for am, qd, qdd in zip(chain.arms, Qd, Qdd)]
        if plan.mode == "dynamic":
            peaks.append(dyn.peak_ratio)
        assert max(peaks) > 1 - 1e-4


@pytest.mark.parametrize("scenario,kw", CASES, ids=IDS)
def test_endpoints_exact_at_rest_and_closure(planner, plan_of, scenario, kw):
    plan = plan_of(scenario, **kw)
    chain = planner.chain(plan.system)
    assert plan.t[0] == 0.0 and plan.t[-1] == plan.T and np.all(np.diff(plan.t) > 0)
    np.testing.assert_allclose(plan.object[0], plan.start, atol=1e-12)
    np.testing.assert_allclose(plan.object[-1], plan.goal, atol=1e-12)
    for qd in plan.Qd:
        np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-10)
    t = dense_times(plan)
    Q, _, _, X = planner.resample(plan, t)
    poses = [arm_terms(am, q, dynamics=False).pose for am, q in zip(chain.arms, Q)]
    pos, rot = closure_residual(chain, poses)
    assert pos.max() < 1e-9 and rot.max() < 1e-9
    # each tool is where the object's pose puts its grasp
    for P, T_O_E in zip(poses, chain.grasp_offsets):
        np.testing.assert_allclose(P[:, :3, 3], (X @ T_O_E)[:, :3, 3], atol=1e-9)


@pytest.mark.parametrize("scenario,kw", [c for c in CASES if c[1].get("criterion", "") or c[0].endswith("torque")])
def test_closed_form_T_is_the_minimum_of_F_over_I_ad(plan_of, scenario, kw):
    plan = plan_of(scenario, **kw)
    tm = plan.timing
    scan = np.linspace(tm.T_lo, min(tm.T_hi, 4 * tm.T_lo), 40001)
    F = np.array([criteria.of(plan.criterion, plan.mu, plan.alpha).value(tm.S, T) for T in scan])
    assert plan.cost <= F.min() + 1e-12
    assert abs(scan[np.argmin(F)] - plan.T) <= 2 * (scan[1] - scan[0])


def test_same_request_and_seed_give_a_bitwise_identical_plan(config):
    a = Planner(config).plan(PlanRequest(scenario="demo", seed=3))
    b = Planner(config).plan(PlanRequest(scenario="demo", seed=3))
    assert a.T == b.T and np.array_equal(a.knot_values, b.knot_values)
    for x, y in zip(a.Q + a.Qd + a.Qdd, b.Q + b.Qd + b.Qdd):
        assert np.array_equal(x, y)


def test_bitwise_identical_across_processes(plan_of):
    code = ("import sys; from coop_dynamics.loading import load_config; "
            "from coop_planner.planner import Planner, PlanRequest; "
            "p = Planner(load_config(sys.argv[1])).plan(PlanRequest(scenario='seed_example1')); "
            "print(p.T.hex(), *[q.tobytes().hex() for q in p.Q])")
    from conftest import CONFIG_DIR
    out = subprocess.run([sys.executable, "-c", code, str(CONFIG_DIR)], capture_output=True, text=True,
                         check=True).stdout.split()
    plan = plan_of("seed_example1")
    assert out == [plan.T.hex()] + [q.tobytes().hex() for q in plan.Q]


def test_search_converges_across_seeds(config):
    Ts = [Planner(config).plan(PlanRequest(scenario="seed_example1", seed=s)).T for s in range(3)]
    assert (max(Ts) - min(Ts)) / min(Ts) < 5e-3


def test_exchange_step_adds_the_final_grids_active_samples_and_never_loses(config, monkeypatch):
    """seed_example2 with torque limits: its search-grid optimum leans on
    torque peaks between the search's samples (final grid T 0.6 % above the
    search's); polished again with the final grid's active samples added,
    the plan is faster (measured 0.2986 -> 0.2970 s) and its limits hold on
    the final grid (its T is that grid's closed form)."""
    import coop_planner.planner as planner_module
    req = PlanRequest(scenario="seed_example2", mode="dynamic")
    with_step = Planner(config).plan(req)
    monkeypatch.setattr(planner_module, "EXCHANGE_ROUNDS", 0)
    without = Planner(config).plan(req)
    assert with_step.T < without.T * (1 - 2e-3)
    assert with_step.timing.binding in ("velocity", "acceleration", "torque")
    assert not with_step.partial


@pytest.mark.parametrize("scenario", ["seed_example1", "seed_example1_dynamic", "seed_example1_around_post"])
def test_a_candidate_is_skipped_only_where_its_final_cost_cannot_win(config, monkeypatch, scenario):
    """The final choice compares the starts' best shapes on the final grid,
    skipping the same shape twice and, for minimum time, any whose search
    cost is already above the best final cost: every candidate's final T
    is at least its search T (the final grid holds the search's samples),
    and the plan is the one comparing every candidate gives, bitwise."""
    import coop_planner.planner as planner_module
    planner = Planner(config)
    settings = planner.settings(PlanRequest(scenario=scenario))
    search = planner._search(settings)
    res = search.run()
    assert planner_module._search_cost_is_a_lower_bound(search)
    cands = [(res.knots, res.internal)] + res.alternatives[:res.n_start_bests]
    costs = [res.timing.cost] + res.alternative_costs[:res.n_start_bests]
    assert len(cands) >= 2
    for cand, cost in zip(cands, costs):
        try:
            final = planner_module._final_timing(search, *cand)[0]
        except planner_module.PlanningError:
            continue
        assert final.T >= cost * (1 - 1e-12), (final.T, cost)
    pruned = Planner(config).plan(PlanRequest(scenario=scenario))
    monkeypatch.setattr(planner_module, "_search_cost_is_a_lower_bound", lambda search: False)
    monkeypatch.setattr(planner_module, "SAME_SHAPE", -1.0)
    every = Planner(config).plan(PlanRequest(scenario=scenario))
    assert pruned.T == every.T and (pruned.knot_values == every.knot_values).all()


@pytest.mark.parametrize("scenario,criterion", [("vertical_3r_time_torque", None),
                                                ("seed_example1_dynamic", "time_torque_power")])
def test_the_gauss_newton_curvature_plans_the_mixed_criteria_as_well_in_fewer_iterations(config, scenario,
                                                                                       criterion):
    """On planar chains the SQP's curvature of a mixed criterion is its
    residuals' Gauss-Newton matrix (``Options.curvature``): the same
    optimum as BFGS's (cost within 0.05 %, measured 2e-6 and 1.7e-4), in
    far fewer iterations (measured 32 -> 11, 56 -> 35). (The default plans'
    limits on a denser grid: ``test_limits_hold_on_a_ten_times_denser_grid``.)"""
    request = PlanRequest(scenario=scenario, criterion=criterion)
    gn, bfgs = (Planner(config, Defaults(curvature=c)).plan(request) for c in ("gauss_newton", "bfgs"))
    assert gn.cost == pytest.approx(bfgs.cost, rel=5e-4)
    assert gn.iterations <= 0.7 * bfgs.iterations, (gn.iterations, bfgs.iterations)


def test_urdf_arms_keep_bfgs_whatever_the_curvature_asked(config):
    """No exchange step on URDF arms, so no Gauss-Newton curvature there (``planner._exchanges``)."""
    request = PlanRequest(scenario="ur5_box_lift_turn", max_iterations=8)
    gn, bfgs = (Planner(config, Defaults(curvature=c)).plan(request) for c in ("gauss_newton", "bfgs"))
    assert gn.T == bfgs.T and gn.iterations == bfgs.iterations


def test_the_same_shape_twice_is_compared_once(config, monkeypatch):
    """seed_example2's two starts, each polished to its end, end 3e-7 apart
    (scaled knot values): the final grid takes the first only, and the plan
    is the one comparing both gives, to the difference between the two
    (their final T 3.5e-9 apart). By default the second start stops where
    it joins the first's optimum (``Options.join_radius``), at a shape no
    better than it, which the final grid skips for another reason (its
    search cost bounds its final one): join_radius 0 keeps the two shapes
    this test is about."""
    import coop_planner.planner as planner_module
    calls = []
    final_timing = planner_module._final_timing
    monkeypatch.setattr(planner_module, "_final_timing", lambda *a, **k: calls.append(1) or final_timing(*a, **k))
    defaults = Defaults(join_radius=0.0)
    once = Planner(config, defaults).plan(PlanRequest(scenario="seed_example2"))
    n_once = len(calls)
    monkeypatch.setattr(planner_module, "SAME_SHAPE", -1.0)
    both = Planner(config, defaults).plan(PlanRequest(scenario="seed_example2"))
    assert len(calls) - n_once == n_once + 1
    assert once.T == pytest.approx(both.T, rel=1e-8)


def test_the_search_cost_bounds_only_minimum_time_on_a_grid_the_final_one_holds(config):
    planner = Planner(config)
    import coop_planner.planner as planner_module
    assert not planner_module._search_cost_is_a_lower_bound(
        planner._search(planner.settings(PlanRequest(scenario="demo", criterion="time_torque"))))
    search = planner._search(planner.settings(PlanRequest(scenario="demo")))
    assert planner_module._search_cost_is_a_lower_bound(search)
    search._grid(np.union1d(search.lam, [0.123456789]))          # an exchange step's sample between the final grid's
    assert not planner_module._search_cost_is_a_lower_bound(search)


def test_planned_internal_wrench_shortens_a_torque_bound_transfer(config, plan_of):
    """Seed example 1 with torque limits: the torque-optimal rule's best
    shape is torque bound; planning the squeeze too makes the transfer
    faster, and that plan's torques fit only with the squeeze: torque_qp
    keeps every limit on a dense grid, the torque-optimal rule exceeds one."""
    linear = Planner(config, Defaults(internal_forces=False)).plan(PlanRequest(scenario="seed_example1_dynamic"))
    squeezed = plan_of("seed_example1_dynamic")
    assert linear.distribution == "torque_optimal" and linear.internal is None
    assert squeezed.distribution == "torque_qp" and squeezed.internal is not None
    assert squeezed.T < 0.97 * linear.T                      # measured 0.5044 vs 0.5315 s
    chain = Planner(config).chain(squeezed.system)
    Q, Qd, Qdd, _ = Planner(config).resample(squeezed, np.linspace(0.0, squeezed.T, 801))
    assert inverse_dynamics(chain, Q, Qd, Qdd, rule="torque_optimal").peak_ratio > 1.05
    qp = inverse_dynamics(chain, Q, Qd, Qdd, rule="torque_qp")
    assert qp.peak_ratio <= 1 + 1e-9 and not qp.qp_infeasible.any()


def test_kinematic_and_unbound_plans_keep_the_linear_rule(plan_of):
    """Where no torque limit binds (kinematic mode), no internal wrench is
    planned: the plan is the torque-optimal rule's."""
    for scenario, kw in (("seed_example1", {}), ("demo", {"mode": "kinematic"})):
        plan = plan_of(scenario, **kw)
        assert plan.internal is None and plan.distribution == "torque_optimal"


def _with_system(config, name, **changes):
    """A copy of the configuration with system ``name`` changed."""
    systems = dict(config.systems)
    systems[name] = dataclasses.replace(systems[name], **changes)
    return dataclasses.replace(config, systems=systems)


def _code(planner, **kw):
    with pytest.raises(PlanningError) as e:
        planner.plan(PlanRequest(**kw))
    return e.value.code, str(e.value)


def test_prepare_builds_every_model_a_request_needs(config, monkeypatch):
    """After ``prepare`` (what a planning node runs at start-up) no request
    builds a model: every system's chain and every scenario's collision
    model are there (a URDF pair's meshes took 50-100 ms on its scenarios'
    first requests)."""
    import coop_planner.planner as P
    planner = Planner(config)
    planner.prepare()
    built = []
    for name in ("collision_model", "build_chain"):
        real = getattr(P, name)
        monkeypatch.setattr(P, name, lambda *a, _real=real, _name=name, **k: built.append(_name) or _real(*a, **k))
    for scenario in ("seed_example1_around_post", "ur5_box_lift_turn"):
        planner.plan(PlanRequest(scenario=scenario, max_iterations=1))
    assert built == []
    assert set(planner._collisions) == set(config.scenarios)


def test_goal_out_of_reach_is_rejected_with_its_reason(planner):
    code, msg = _code(planner, scenario="demo", start=((0.0, 0.4, 0.0), (0, 0, 0, 1)),
                      goal=((0.0, 1.5, 0.0), (0, 0, 0, 1)))
    assert code == "UNREACHABLE" and "goal" in msg and "reach" in msg


def test_start_beyond_a_joint_range_is_rejected(config):
    arm = config.systems["vertical_3r"].arms[0]
    joints = list(arm.joints)
    joints[0] = dataclasses.replace(joints[0], lower=-0.5, upper=0.5)
    arms = (dataclasses.replace(arm, joints=tuple(joints)),) + config.systems["vertical_3r"].arms[1:]
    code, msg = _code(Planner(_with_system(config, "vertical_3r", arms=arms)), scenario="demo")
    assert code == "JOINT_LIMIT" and "start" in msg and "left_joint1" in msg


def test_static_overload_is_rejected(config):
    obj = dataclasses.replace(config.systems["vertical_3r"].object, mass=60.0)
    code, msg = _code(Planner(_with_system(config, "vertical_3r", object=obj)), scenario="demo")
    assert code == "STATIC_OVERLOAD" and "start" in msg and "N.m" in msg
    # the same load is fine when the torque limits are not enforced
    Planner(_with_system(config, "vertical_3r", object=obj)).plan(PlanRequest(scenario="demo", mode="kinematic"))


@pytest.mark.parametrize("kw,code", [
    ({"scenario": "nope"}, "UNKNOWN_SCENARIO"),
    ({"mu": 1.0}, "BAD_CRITERION"),
    ({"alpha": -0.1}, "BAD_CRITERION"),
    ({"mu": math.nan}, "NON_FINITE"),
    ({"criterion": "fastest"}, "BAD_CRITERION"),
    ({"mode": "quick"}, "BAD_MODE"),
    ({"knots": 0}, "BAD_KNOTS"),
    ({"knots": 13}, "BAD_KNOTS"),
    ({"knot_spacing": "random"}, "BAD_KNOTS"),
    ({"max_iterations": 0}, "BAD_BUDGET"),
    ({"max_seconds": 0.0}, "BAD_BUDGET"),
    ({"max_seconds": math.inf}, "NON_FINITE"),
    ({"sample_period": 2.0}, "BAD_SAMPLE_PERIOD"),
    ({"sample_period": 0.9}, "SAMPLE_PERIOD_TOO_LONG"),
    ({"scenario": "seed_example1", "criterion": "time_torque_power", "mu": 6.7e-239, "max_iterations": 1},
     "BAD_CRITERION"),                 # found by the service fuzzer: T = 7e59 s, no array holds its points
    ({"start": ((0, 0.4, 0), (0, 0, 0, 2)), "goal": ((0.1, 0.5, 0), (0, 0, 0, 1))}, "BAD_QUATERNION"),
    ({"start": ((0, 0.4, 0), (0, 0, 0, 0)), "goal": ((0.1, 0.5, 0), (0, 0, 0, 1))}, "BAD_QUATERNION"),
    ({"start": ((0, 0.4, 0.1), (0, 0, 0, 1)), "goal": ((0.1, 0.5, 0), (0, 0, 0, 1))}, "NOT_PLANAR"),
    ({"start": ((0, 0.4, 0), (0.6, 0, 0, 0.8)), "goal": ((0.1, 0.5, 0), (0, 0, 0, 1))}, "NOT_PLANAR"),
    ({"start": ((0, 0.4, 0), (0, 0, 0, 1)), "goal": ((0, 0.4, 0), (0, 0, 0, 1))}, "START_EQUALS_GOAL"),
])
def test_bad_requests_have_specific_codes(planner, kw, code):
    got, msg = _code(planner, **{"scenario": "demo", **kw})
    assert got == code, msg
    assert len(msg) > 20


def test_budget_exhaustion_returns_the_best_plan_marked_partial(planner):
    plan = planner.plan(PlanRequest(scenario="demo", max_iterations=2))
    assert plan.partial and plan.stop_reason == "max_iterations"
    full = planner.plan(PlanRequest(scenario="demo"))
    assert not full.partial and full.T <= plan.T + 1e-12
    # the budget bounds the whole search, the squeeze's polish included
    for budget in (40, 70):
        plan = planner.plan(PlanRequest(scenario="seed_example1_dynamic", max_iterations=budget))
        assert plan.iterations <= budget and plan.partial == (plan.stop_reason != "converged")


def test_progress_reports_and_cancels(planner):
    seen = []

    def progress(p):
        seen.append(p)
        return len(seen) < 3
    plan = planner.plan(PlanRequest(scenario="demo"), progress=progress)
    assert len(seen) == 3 and plan.partial and plan.stop_reason == "cancelled"
    assert all(math.isfinite(p.best_T) for p in seen)
    assert [p.iteration for p in seen] == [1, 2, 3]


def test_a_hand_typed_quaternion_is_accepted_and_normalised(planner):
    """(0, 0, 0.1494, 0.9888) has norm 1.00002: users type rounded numbers."""
    plan = planner.plan(PlanRequest(scenario="demo", start=((0.0, 0.4, 0.0), (0, 0, 0, 1)),
                                    goal=((0.1, 0.55, 0.0), (0, 0, 0.1494, 0.9888)), max_iterations=3))
    yaw = math.atan2(plan.goal[1, 0], plan.goal[0, 0])
    assert abs(yaw - 2 * math.atan2(0.1494, 0.9888)) < 1e-12
    np.testing.assert_allclose(plan.goal[:3, :3] @ plan.goal[:3, :3].T, np.eye(3), atol=1e-15)


# -- spatial systems ---------------------------------------------------------------

UR5_START = ((0.0, -0.05, 0.35), (0.0, 0.0, 0.0, 1.0))


def test_unreachable_3d_goal_is_rejected_with_its_reason(planner):
    code, msg = _code(planner, scenario="ur5_box_lift_turn", start=UR5_START,
                      goal=((0.0, 0.0, 1.6), (0.0, 0.0, 0.0, 1.0)))
    assert code == "UNREACHABLE" and "goal" in msg and "beyond its reach" in msg, msg


def test_spatial_request_in_any_orientation_is_planned_exactly(planner):
    """A custom 3D goal turned about a tilted axis (quaternion typed to 4
    digits): accepted as spatial, reached exactly, held joints untouched."""
    goal = ((0.05, 0.05, 0.45), (0.0998, 0.0499, 0.0998, 0.9887))
    plan = planner.plan(PlanRequest(scenario="ur5_box_lift_turn", start=UR5_START, goal=goal,
                                    criterion="min_time"))
    q = np.array(goal[1]) / np.linalg.norm(goal[1])
    import pinocchio as pin
    R = pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()
    np.testing.assert_allclose(plan.object[-1][:3, :3], R, atol=1e-12)
    np.testing.assert_allclose(plan.object[-1][:3, 3], goal[0], atol=1e-12)
    assert plan.closure_position < 1e-9 and plan.closure_orientation < 1e-9


def test_baxter_plan_keeps_the_held_joints_at_the_posture(planner, plan_of):
    plan = plan_of("baxter_box_transfer")
    chain = planner.chain(plan.system)
    for am, Q, Qd in zip(chain.arms, plan.Q, plan.Qd):
        held = am.spec.held
        assert held.any() and np.all(Q[:, held] == np.array(am.spec.posture)[held]) and np.all(Qd[:, held] == 0)
        assert np.abs(Qd[:, ~held]).max() > 0.1          # the other joints do move


def test_a_start_without_a_goal_is_missing_pose(config):
    from coop_dynamics.closure import endpoint_pose
    from coop_dynamics.model import build_chain
    from coop_planner.planner import Planner, PlanRequest
    from coop_planner.problem import PlanningError
    planner = Planner(config)
    start = endpoint_pose(build_chain(config.system_of("demo")), config.scenarios["demo"].start)
    with pytest.raises(PlanningError) as e:
        planner.plan(PlanRequest(scenario="demo", start=start))
    assert e.value.code == "MISSING_POSE" and "goal pose missing" in str(e.value)


def test_the_final_grid_refines_every_local_maximum_near_a_limit():
    """``_riding``: every local maximum of a limit ratio within PEAK_BAND of
    the limit, not only each joint's largest (``_peaks``), since any of them
    may rise above it between samples (seed_example3's dynamic plan rode a
    velocity limit at 15 local maxima; one its largest sample did not mark
    rose to 1 + 4.1e-6 on a ten times denser grid). Maxima farther below
    are left to ``_peaks``, which marks each joint's largest."""
    from coop_planner import planner as planner_module
    lam = np.linspace(0.0, 1.0, 201)
    riding = 1.0 - 2e-5 * (1.0 - np.cos(12 * np.pi * lam)) ** 2      # maxima of 1 at lambda = 1/6 .. 5/6
    riding[100] += 1e-6                                                # the largest, at 1/2
    below = 0.99 - 0.005 * np.cos(4 * np.pi * lam)                     # maxima 0.995 at 1/4 and 3/4
    below[50] += 1e-4                                                  # the largest, at 1/4
    far = 0.5 + 0.1 * np.sin(2 * np.pi * lam)                          # never near
    R = [np.stack([riding, below, far], axis=1)]
    maxima = np.flatnonzero((riding[1:-1] >= riding[:-2]) & (riding[1:-1] >= riding[2:])) + 1
    assert len(maxima) == 5 and set(planner_module._riding(R)) == set(maxima)
    assert set(planner_module._peaks(R, near=0.98)) == {100, 50}


def test_a_goal_out_of_reach_from_the_arms_posture_is_followed_from_the_start(config):
    """ur5_box_lift_turn's goal moved 12 mm: the right arm's numeric IK from
    its posture does not converge there (residual 0.15), and the request
    was refused as UNREACHABLE (a moved-goal sweep met it). Followed along
    the straight path from the start's joints (``endpoint_joints``) the goal
    is in reach; the request plans, and its last point holds the object at
    the goal."""
    from coop_dynamics.closure import IKError, ik_numeric, tool_targets
    from test_warm_start import pose
    planner = Planner(config)
    s = planner.settings(PlanRequest(scenario="ur5_box_lift_turn"))
    goal = s.goal.copy()
    goal[:3, 3] = [0.008361315567772433, 0.10799468991216067, 0.5516751717499206]
    req = PlanRequest(scenario="ur5_box_lift_turn", start=pose(s.start), goal=pose(goal))
    chain = planner.chain(s.scenario.system)
    right = chain.arms[1]
    with pytest.raises(IKError, match="did not converge"):                 # the premise: not from the posture
        ik_numeric(right, chain.system.grasps[1].type, tool_targets(chain, goal[None])[1],
                   np.array(right.spec.posture), planar=False)
    plan = planner.plan(req)
    np.testing.assert_allclose(plan.object[-1], goal, atol=1e-9)
    pos, rot = closure_residual(chain, [arm_terms(am, q[-1:], dynamics=False).pose
                                        for am, q in zip(chain.arms, plan.Q)])
    assert pos.max() < 1e-9 and rot.max() < 1e-9
