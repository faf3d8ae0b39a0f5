"""Plans that keep their clearance: the obstacle scenario, every preset with
geometry on a grid ten times denser than the final grid, and the errors of
starts, goals and transfers that collide."""
import dataclasses
import math
import pathlib
import sys
import types

import numpy as np
import pytest

from coop_dynamics.closure import endpoint_pose, scenario_branches, solve_ik
from coop_dynamics.collision import CollisionModel
from coop_dynamics.system import Config, Obstacle, PlanDefaults, planar_pose
from coop_planner.planner import Planner, PlanningError, PlanRequest

from test_planner import dense_times

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "coop_dynamics" / "test"))
from test_collision import planar_bodies, planar_distance, separation  # noqa: E402  (the second ways)

PRESETS = ["demo", "vertical_3r_time_torque", "seed_example1", "seed_example1_dynamic", "seed_example1_around_post",
           "ur5_box_lift_turn", "baxter_box_transfer", "ur5_over_barrier"]


def _joints_and_poses(planner, plan, t):
    Q, _, _, X = planner.resample(plan, t)
    return Q, X


def _closest_on_a_dense_grid(planner, config, plan) -> float:
    """m: the smallest distance of every checked pair of ur5_over_barrier's
    plan on a ten times denser grid (``dense_times``)."""
    cm = CollisionModel(planner.chain("two_ur5"), config.scenarios["ur5_over_barrier"].environment)
    Q, X = _joints_and_poses(planner, plan, dense_times(plan))
    return cm.all_distances(Q, X).min()


def _barrier_request(planner, position) -> PlanRequest:
    """ur5_over_barrier's request with its goal at ``position`` (m, world
    frame; the goal's orientation kept)."""
    from test_warm_start import pose
    s = planner.settings(PlanRequest(scenario="ur5_over_barrier"))
    return PlanRequest(scenario="ur5_over_barrier", start=pose(s.start), goal=(tuple(position), pose(s.goal)[1]))


@pytest.mark.parametrize("scenario", PRESETS)
def test_clearance_holds_on_a_ten_times_denser_grid(planner, plan_of, config, scenario):
    """Every checked pair, measured exactly (every pair, no pruning), keeps
    the clearance on a grid ten times denser than the planner's final grid;
    a second way confirms it: in the plane closed forms from the joint
    angles, in space a separating plane (support functions) for every pair
    that comes within 5 cm of the clearance."""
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
    else:
        W = cm.placements(Q, X)
        near = list(zip(*np.nonzero(D < plan.clearance + 0.05)))
        for n, p in near:
            i, k = cm.pairs[p]
            (c,) = cm.closest([q[n:n + 1] for q in Q], X[n:n + 1], pairs=[cm.pair_names(p)])
            bound = separation(cm.bodies[i].geometry, W[n, i], cm.bodies[k].geometry, W[n, k],
                               c.points[1] - c.points[0])
            assert bound >= plan.clearance - 1e-9, (cm.pair_names(p), t[n], bound)
            assert bound == pytest.approx(D[n, p], abs=1e-7)
        print(f"{scenario}: {len(near)} (sample, pair) within 5 cm of the clearance, each separated")


def _straight(chain, sc, n: int = 41) -> np.ndarray:
    """Object poses (n, 4, 4) on the straight path from the scenario's start to its goal (positions only move)."""
    start, goal = endpoint_pose(chain, sc.start), endpoint_pose(chain, sc.goal)
    lam = np.linspace(0.0, 1.0, n)
    X = np.repeat(start[None], n, axis=0)
    X[:, :3, 3] = start[:3, 3] + lam[:, None] * (goal[:3, 3] - start[:3, 3])
    return X


@pytest.mark.parametrize("scenario,obstacle,off_line", [
    ("ur5_over_barrier", "barrier", 0.1),            # the box's bottom is 0.25 m up; the barrier's top 0.35 m
    ("seed_example1_around_post", "post", 0.044),   # post 3 cm + sphere 5 cm + clearance 1 cm - 4.5 cm off the line
])
def test_the_obstacle_is_passed_not_hit(planner, plan_of, config, scenario, obstacle, off_line):
    """The straight path drives the object into the obstacle (asserted, so
    that this test can fail); the plan passes it (its clearance: the dense
    test above), away from the straight line, and that costs T against the
    same transfer without the obstacle."""
    sc = config.scenarios[scenario]
    chain = planner.chain(sc.system)
    cm = CollisionModel(chain, sc.environment)
    X = _straight(chain, sc)
    D = cm.all_distances(solve_ik(chain, X, scenario_branches(chain, sc)), X)
    hits = [p for p in range(len(cm.pairs)) if obstacle in cm.pair_names(p)]
    assert D[:, hits].min() < -0.02                                 # straight through it
    plan = plan_of(scenario)
    a, b = X[0, :3, 3], X[-1, :3, 3]
    u = (b - a) / np.linalg.norm(b - a)
    off = plan.object[:, :3, 3] - a
    away = np.linalg.norm(off - np.outer(off @ u, u), axis=1).max()
    assert away > off_line                                          # around or over it, not through
    free = Planner(Config(config.systems, {**config.scenarios,
                                           "free": dataclasses.replace(sc, name="free", environment=())}))
    T_free = free.plan(PlanRequest(scenario="free")).T
    assert T_free < plan.T                                          # the detour costs time
    print(f"{scenario}: T = {plan.T:.4f} s, without the {obstacle} {T_free:.4f} s, {away:.3f} m off the line")


def _with(config, name, base, **changes):
    sc = config.scenarios[base]
    plan = {k: changes.pop(k) for k in [f.name for f in dataclasses.fields(PlanDefaults)] if k in changes}
    sc = dataclasses.replace(sc, name=name, plan=dataclasses.replace(sc.plan, **plan), **changes)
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
    assert _closest_on_a_dense_grid(planner, config, plan) >= want


def test_the_search_never_keeps_more_than_the_endpoints_do(planner):
    """ur5_over_barrier's start and goal poses pass a forearm 10.4 mm from
    the box (the clearance asked is 5 mm). A padding wider than that room
    (the padding rounds widen it) would leave no shape clear at its own
    ends: the search's target stays within the endpoints' clearance, and a
    search with 20 mm of padding still finds shapes."""
    search = planner._search(planner.settings(PlanRequest(scenario="ur5_over_barrier")))
    p = search.p
    p.check_endpoints(True)
    assert p.room == pytest.approx(0.0054, abs=1e-4)
    p.padding = 0.02
    assert p.target == pytest.approx(p.clearance + p.room)
    assert search.run().timing is not None


@pytest.mark.parametrize("scenario", ["seed_example1_around_post", "ur5_over_barrier"])
def test_the_closest_approach_is_found_between_the_final_grids_samples(planner, plan_of, config, scenario):
    """The final grid refines around the clearance's closest approaches as
    around the limits' peaks: the plan's min_clearance is its closest
    approach on a ten times denser grid too, to 1e-6 m (on the final grid
    alone ur5_over_barrier's was 52 um above it)."""
    plan = plan_of(scenario)
    cm = CollisionModel(planner.chain(config.scenarios[scenario].system), config.scenarios[scenario].environment)
    Q, X = _joints_and_poses(planner, plan, dense_times(plan))
    assert cm.all_distances(Q, X).min() >= plan.min_clearance - 1e-6


def test_a_better_shape_that_dips_between_samples_is_polished_not_dropped(planner, plan_of, config, monkeypatch):
    """ur5_over_barrier's best shapes dip below the clearance between the
    search's samples (the box crosses its barrier twice). Polished again
    with the dip's samples added (``DIP_ROUNDS``), the plan is faster than
    the first shape that held (what the planner took without them), and
    keeps its clearance on a ten times denser grid."""
    from coop_planner import planner as planning
    plan = plan_of("ur5_over_barrier")
    monkeypatch.setattr(planning, "DIP_ROUNDS", 0)
    fallback = Planner(config).plan(PlanRequest(scenario="ur5_over_barrier"))
    assert plan.T < fallback.T * (1 - 0.01)
    assert _closest_on_a_dense_grid(planner, config, plan) >= plan.clearance


def test_a_dip_that_moves_along_the_barrier_is_followed(planner, config, monkeypatch):
    """ur5_over_barrier with its goal 9 mm aside: the best shape dips below
    the clearance between the search's samples where the box crosses the
    barrier; polished clear there, it dips again. Measured before
    ``Options.stall_gap``: it dipped at one crossing (lambda 0.25-0.30),
    then at the other (0.72-0.74), then at both, and with DIP_ROUNDS = 2 the
    planner gave up on it and took the other start's shape (T 2.16 s); with
    4 rounds a plan of 1.04 s (the preset's own goal: 1.03 s). Now: 1.04 s
    with 2-4 rounds, clear on a ten times denser grid; with one round the
    planner gives up on that shape after its first polish (1.056 s)."""
    from coop_planner import planner as planning
    goal = planner.settings(PlanRequest(scenario="ur5_over_barrier")).goal[:3, 3]
    req = _barrier_request(planner, np.add(goal, [-0.00896702, -0.00441664, 0.00029284]))
    plan = Planner(config).plan(req)
    assert plan.T < 1.1
    assert _closest_on_a_dense_grid(planner, config, plan) >= plan.clearance
    monkeypatch.setattr(planning, "DIP_ROUNDS", 1)
    assert Planner(config).plan(req).T > 1.01 * plan.T


def test_a_padded_round_that_cannot_polish_the_last_shape_searches_afresh(planner, config):
    """ur5_over_barrier with its goal 28 mm lower and 2 mm aside (a
    moved-goal sweep's; its last digits decide it: rounded to 1e-8 m it
    plans either way): the best shape dips below the clearance
    between the search's samples at both barrier crossings in turn, past
    DIP_ROUNDS; the next round pads the search's target to what the
    endpoints keep (10.4 mm), where that shape is 5.3 mm short and its
    polish finds no shape that holds. That round ended the plan with a
    COLLISION error; it now searches afresh, which plans 1.12 s, clear on a
    ten times denser grid."""
    req = _barrier_request(planner, (0.0017519360424621145, 0.19791075732614352, 0.321871314307549))
    plan = Planner(config).plan(req)
    assert plan.T < 1.2
    assert _closest_on_a_dense_grid(planner, config, plan) >= plan.clearance


def test_a_dipping_best_shape_is_polished_clear_though_another_candidate_fails_otherwise(config, monkeypatch):
    """ur5_over_barrier with its goal moved 1 cm (bench_replan's first
    direction) and a longer stall window (8): the best shape dips below the
    clearance between the search's samples, as do seven of the other eight
    candidates; the eighth fails the final grid's numeric IK. The plan
    ended INFEASIBLE ("none of the 9 best shapes holds on the final grid")
    because not every failure was a dip; the best shape's dip now goes to
    the dip polish, which plans it (1.07 s, clear on a ten times denser
    grid)."""
    from coop_planner import search as search_module
    init = search_module.Search.__init__
    monkeypatch.setattr(search_module.Search, "__init__", lambda self, p, o, progress=None: init(
        self, p, dataclasses.replace(o, stall_iterations=8), progress))
    planner = Planner(config)
    rng = np.random.default_rng(0)
    rng.normal(size=3)                                          # bench_replan's draws: the repeated request's
    d = rng.normal(size=3)
    goal = planner.settings(PlanRequest(scenario="ur5_over_barrier")).goal[:3, 3]
    plan = planner.plan(_barrier_request(planner, np.add(goal, 0.01 * d / np.linalg.norm(d))))
    assert plan.T < 1.1
    assert _closest_on_a_dense_grid(planner, config, plan) >= plan.clearance


def test_a_start_does_not_stall_while_its_iterates_cross_cheaper_inside_the_target(config, planner):
    """ur5_over_barrier with its goal moved 1 cm (a seeded direction): the
    first start's iterates cross the barrier at T 0.97 s, inside the
    search's target (the clearance plus its padding) by under 1 mm, then by
    about a micrometre, while its best clear shape stays at 1.34 s. The
    stall test ended the start there, and shapes 1.3 um inside the target
    did not count as clear: the plan took 1.34 s. It now plans 1.03 s
    (``Options.stall_gap``, ``search.CLEARANCE_TOLERANCE``), clear on a
    ten times denser grid."""
    goal = (-0.003386863612276537, 0.19184094286273345, 0.3546860368652686)
    plan = Planner(config).plan(_barrier_request(planner, goal))
    assert plan.T < 1.1
    assert _closest_on_a_dense_grid(planner, config, plan) >= plan.clearance


@pytest.mark.parametrize("goal", [(0.00566451357710768, 0.1940482901787019, 0.37885291035819135),
                                  (0.004806424889314934, 0.17545613220003267, 0.3665679459560049)])
def test_a_goal_no_sine_detour_clears_plans_over_the_barrier(config, planner, goal):
    """ur5_over_barrier with its goal moved 3 cm up and aside (two seeded
    directions): no initial shape and no half-sine detour holds the
    clearance (the upward ones come 2.6-10.9 mm short or fail the IK). The
    nearest miss alone polished to a local optimum that the final grid put
    at 7.5-8.0 s. The plateau detours (``problem.DETOUR_PROFILES``) and, where
    none clears either, the cheapest of the near misses
    (``Search.near_misses``) plan these goals as their neighbours plan
    theirs (about 1.0 s), clear on a ten times denser grid."""
    plan = Planner(config).plan(_barrier_request(planner, goal))
    assert plan.T < 1.1
    assert _closest_on_a_dense_grid(planner, config, plan) >= plan.clearance


def test_the_detour_profiles_bow_the_straight_path(planner):
    """Each profile bows the straight path along one axis at a time, both
    ways, by each amplitude times the shorter arm's reach: the half sine
    peaks at the middle only, the plateau holds the full bow from a quarter
    of the path to three quarters."""
    from coop_planner.problem import DETOUR_PROFILES
    p = planner._search(planner.settings(PlanRequest(scenario="ur5_over_barrier"))).p
    K, reach = 11, min(am.reach for am in p.chain.arms)
    s = np.linspace(0.0, 1.0, K + 2)[1:-1]
    assert list(DETOUR_PROFILES) == ["sine", "plateau"]
    for profile in DETOUR_PROFILES:
        shapes = p.detours(K, amplitudes=(0.1,), profile=profile)
        assert len(shapes) == 6                                   # 3 axes x 2 signs
        bow = (shapes[4] - p.straight(K))[:, 2] / (0.1 * reach)   # axis 2, upwards
        np.testing.assert_allclose(np.delete(shapes[4] - p.straight(K), 2, axis=1), 0.0, atol=1e-15)
        np.testing.assert_allclose(shapes[5] - p.straight(K), -(shapes[4] - p.straight(K)), atol=1e-15)
        middle = (s >= 0.25) & (s <= 0.75)
        if profile == "sine":
            np.testing.assert_allclose(bow, np.sin(np.pi * s), atol=1e-12)
            assert bow[middle].min() < 0.8
        else:
            np.testing.assert_allclose(bow[middle], 1.0, atol=1e-12)
            assert (bow[~middle] < 1.0).all() and (bow > 0).all()


def test_near_misses_are_the_cheapest_within_the_band_of_the_closest(config):
    """Where no shape clears, the polish starts from the ``starts``
    cheapest shapes that miss by at most MISS_BAND more than the closest,
    not from the closest alone nor from a cheap one far off."""
    from coop_planner import search as S
    planner = Planner(config)
    search = planner._search(planner.settings(PlanRequest(scenario="ur5_over_barrier")))
    x = [np.full(search.n_knot, v) for v in (0.1, 0.2, 0.3, 0.4)]
    timing = lambda cost: types.SimpleNamespace(cost=cost, T=cost)            # noqa: E731  (what a miss keeps)
    for short, cost, xi in [(1e-3, 3.0, x[0]), (1e-3 + 0.9 * S.MISS_BAND, 2.0, x[1]),
                            (1e-3 + 1.1 * S.MISS_BAND, 1.0, x[2]), (2e-3, 2.5, x[3])]:
        search._keep_miss(short, timing(cost), xi, "")
    got = search.near_misses()
    assert [g[0] for g in got] == [math.inf] * search.o.starts == [math.inf, math.inf]
    assert [g[1][0] for g in got] == [0.2, 0.4] and [g[2] for g in got] == [2.0, 2.5]


@pytest.mark.parametrize("value", [-0.1, 2.0, math.nan])
def test_bad_clearance_has_its_code(planner, value):
    with pytest.raises(PlanningError) as e:
        planner.plan(PlanRequest(scenario="demo", clearance=value))
    assert e.value.code in ("BAD_CLEARANCE", "NON_FINITE") and "clearance" in str(e.value)


@pytest.mark.parametrize("scenario", ["seed_example1_around_post", "ur5_over_barrier"])   # pairs come near
def test_a_refined_grid_measures_only_its_new_samples(planner, plan_of, scenario):
    """The final timing's refinement rounds reuse the clearance of the
    samples they already hold (``measure_clearance``): the same values and
    pairs as measuring every sample (planar arms: bitwise; URDF arms to the
    numeric IK's tolerance, whose solution at a sample depends on where its
    Newton iteration starts, the sample before it), and the new samples are
    measured."""
    plan = plan_of(scenario)
    s = planner.settings(PlanRequest(scenario=scenario))
    search = planner._search(s)
    coarse = search.shape(plan.knot_values, np.linspace(0.0, 1.0, 41))
    lam = np.unique(np.concatenate([coarse.lam, np.linspace(0.0, 1.0, 97)]))
    fresh = search.shape(plan.knot_values, lam)
    reused = search.p.measure_clearance(search.shape(plan.knot_values, lam, clearance=False), coarse)
    if planner.chain(s.scenario.system).system.planar:
        assert np.array_equal(reused.clearance, fresh.clearance) and np.array_equal(reused.pair, fresh.pair)
    else:
        assert np.abs(reused.clearance - fresh.clearance).max() <= 1e-10       # m
        other = np.flatnonzero(reused.pair != fresh.pair)       # ties: two pairs as close to 1e-10 m
        D = search.p.collision.all_distances(search.p.arm_joints(fresh.Q[other]), fresh.X[other])
        assert np.all(np.abs(D[np.arange(len(other)), reused.pair[other]] - fresh.clearance[other]) <= 1e-10)
    assert (fresh.pair >= 0).any()                       # some pair is within the measured range
    none = search.p.measure_clearance(search.shape(plan.knot_values, lam, clearance=False))
    assert np.array_equal(none.clearance, fresh.clearance) and np.array_equal(none.pair, fresh.pair)
