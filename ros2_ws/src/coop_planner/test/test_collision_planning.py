"""Plans that keep their clearance: the obstacle scenario, every preset with
geometry on a grid ten times denser than the final grid, and the errors of
starts, goals and transfers that collide."""
import dataclasses
import math
import pathlib
import sys

import numpy as np
import pytest

from coop_dynamics.closure import endpoint_pose, solve_ik
from coop_dynamics.collision import CollisionModel
from coop_dynamics.system import Config, Obstacle, planar_pose
from coop_planner.planner import Planner, PlanningError, PlanRequest

from test_planner import dense_times

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "coop_dynamics" / "test"))
from test_collision import planar_bodies, planar_distance  # noqa: E402  (the closed forms in the plane)

PRESETS = ["demo", "vertical_3r_time_torque", "ur5_box_lift_turn", "baxter_box_transfer", "ur5_over_barrier"]


def _joints_and_poses(planner, plan, t):
    Q, _, _, X = planner.resample(plan, t)
    return Q, X


@pytest.mark.parametrize("scenario", PRESETS)
def test_clearance_holds_on_a_ten_times_denser_grid(planner, plan_of, config, scenario):
    """Every checked pair, measured exactly (every pair, no pruning; in the
    plane also by closed forms from the joint angles), keeps the clearance
    on a grid ten times denser than the planner's final grid."""
    plan = plan_of(scenario)
    sc = config.scenarios[scenario]
    cm = CollisionModel(planner.chain(sc.system), sc.environment)
    t = dense_times(plan)
    Q, X = _joints_and_poses(planner, plan, t)
    D = cm.all_distances(Q, X)
    assert D.min() >= plan.clearance, cm.pair_names(int(np.argmin(D.min(axis=0))))
    assert plan.min_clearance == pytest.approx(D.min(), abs=2e-3)     # the final grid saw the closest approach
    if config.systems[sc.system].planar:
        chain = planner.chain(sc.system)
        for n in range(0, len(t), 7):
            bodies = planar_bodies(chain, [q[n] for q in Q], X[n], cm.obstacles)
            for p in range(len(cm.pairs)):
                a, b = cm.pair_names(p)
                assert planar_distance(bodies[a], bodies[b]) >= plan.clearance - 1e-9, (a, b, t[n])


def test_the_barrier_is_crossed_over_not_through(planner, plan_of, config):
    """ur5_over_barrier: the straight path drives the box into the barrier
    (asserted, so that this test can fail); the plan lifts it over, and it
    costs T against the same transfer without the barrier."""
    sc = config.scenarios["ur5_over_barrier"]
    chain = planner.chain(sc.system)
    cm = CollisionModel(chain, sc.environment)
    start, goal = endpoint_pose(chain, sc.start), endpoint_pose(chain, sc.goal)
    lam = np.linspace(0.0, 1.0, 41)
    X = np.repeat(start[None], len(lam), axis=0)
    X[:, :3, 3] = start[:3, 3] + lam[:, None] * (goal[:3, 3] - start[:3, 3])
    D = cm.all_distances(solve_ik(chain, X, [1, 1]), X)
    barrier = [p for p in range(len(cm.pairs)) if "barrier" in cm.pair_names(p)]
    assert D[:, barrier].min() < -0.05                               # straight through it
    plan = plan_of("ur5_over_barrier")
    rise = plan.object[:, 2, 3].max() - start[2, 3]
    assert rise > 0.1                                               # over the top
    free = Planner(Config(config.systems, {**config.scenarios,
                                           "no_barrier": dataclasses.replace(sc, name="no_barrier", environment=())}))
    T_free = free.plan(PlanRequest(scenario="no_barrier")).T
    assert T_free < plan.T                                          # the detour costs time
    print(f"ur5_over_barrier: T = {plan.T:.4f} s, without the barrier {T_free:.4f} s, lift {rise:.3f} m")


def _with(config, name, base, **changes):
    sc = dataclasses.replace(config.scenarios[base], name=name, **changes)
    return Planner(Config(config.systems, {**config.scenarios, name: sc}))


def test_start_and_goal_in_collision_are_named(config):
    post = Obstacle("post", ("cylinder", (0.03, 0.5)), planar_pose(0.0, 0.33))
    planner = _with(config, "start_hit", "demo", environment=(post,))
    with pytest.raises(PlanningError) as e:
        planner.plan(PlanRequest(scenario="start_hit"))
    assert e.value.code == "IN_COLLISION" and "start pose" in str(e.value) and "box and post" in str(e.value)
    assert "overlap by" in str(e.value)
    ball = Obstacle("ball", ("sphere", (0.02,)), planar_pose(0.1, 0.62))
    planner = _with(config, "goal_hit", "demo", environment=(ball,), clearance=0.01)
    with pytest.raises(PlanningError) as e:
        planner.plan(PlanRequest(scenario="goal_hit"))
    assert e.value.code == "IN_COLLISION" and "goal pose" in str(e.value) and "ball" in str(e.value)


def test_a_blocked_transfer_is_a_collision_error_with_the_closest_pair(config):
    """A bar that the right arm's second link must sweep across on every
    path (its elbow's side of the bar flips between start and goal): the
    straight path, the detours and their polish all fail; the error names
    the pair, by how much and where; no plan is returned."""
    bar = Obstacle("bar", ("cylinder", (0.03, 0.5)), planar_pose(0.28, 0.40))
    sc = config.scenarios["demo"]
    planner = _with(config, "blocked", "demo", environment=(bar,), knots=4,
                    start=dataclasses.replace(sc.start, pose=planar_pose(-0.1, 0.25)),
                    goal=dataclasses.replace(sc.goal, pose=planar_pose(0.1, 0.55)))
    with pytest.raises(PlanningError) as e:
        planner.plan(PlanRequest(scenario="blocked", max_seconds=20.0))
    msg = str(e.value)
    assert e.value.code == "COLLISION" and "bar" in msg and "lambda" in msg and "misses by" in msg, msg


def test_a_request_can_ask_for_more_clearance(planner, plan_of, config):
    """ur5_over_barrier's plan passes a forearm within 8-9 mm of the box
    (its scenario asks 5 mm); a request for 9.5 mm (the endpoints have 10)
    gets a plan that keeps it."""
    base = plan_of("ur5_over_barrier")
    want = 0.0095
    assert base.min_clearance < want
    plan = planner.plan(PlanRequest(scenario="ur5_over_barrier", clearance=want))
    assert plan.clearance == want and plan.min_clearance >= want
    cm = CollisionModel(planner.chain("two_ur5"), config.scenarios["ur5_over_barrier"].environment)
    Q, X = _joints_and_poses(planner, plan, dense_times(plan))
    assert cm.all_distances(Q, X).min() >= want


@pytest.mark.parametrize("value", [-0.1, 2.0, math.nan])
def test_bad_clearance_has_its_code(planner, value):
    with pytest.raises(PlanningError) as e:
        planner.plan(PlanRequest(scenario="demo", clearance=value))
    assert e.value.code in ("BAD_CLEARANCE", "NON_FINITE") and "clearance" in str(e.value)
