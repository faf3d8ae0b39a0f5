"""Warm starts (``Planner.plan(warm=...)``): a replanner's request near an
earlier plan starts from that plan's object path, moved to the new
endpoints, and polishes it alone. Against the cold (multi-start) plan of
the same request: the same optimum where the two find one basin, in a
fraction of the iterations; exact endpoints; what is refused and what falls
back, said."""
import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from coop_planner import planner as planner_module
from coop_planner import search as search_module
from coop_planner.planner import WARM_USED, Defaults, Planner, PlanRequest, PlanningError, WarmStart


def pose(X):
    """A request pose (position, quaternion x y z w) of a 4x4 pose."""
    return tuple(X[:3, 3]), tuple(Rotation.from_matrix(X[:3, :3]).as_quat())


def moved_goal(planner, scenario, offset):
    """The scenario's request with its goal moved by ``offset`` (m, world frame)."""
    s = planner.settings(PlanRequest(scenario=scenario))
    (start, goal) = pose(s.start), pose(s.goal)
    return PlanRequest(scenario=scenario, start=start, goal=(tuple(np.add(goal[0], offset)), goal[1]))


@pytest.fixture(scope="module")
def demo_warm(planner, plan_of):
    return WarmStart.of(plan_of("demo"))


@pytest.mark.parametrize("offset", [(0.01, 0.0, 0.0), (0.0, -0.01, 0.0), (-0.007, 0.007, 0.0)])
def test_a_moved_goal_replans_warm_to_the_cold_optimum_in_a_fraction_of_the_iterations(planner, demo_warm, offset):
    """Goal 1 cm away: measured 6-13 iterations warm (one of them: 8 in
    the polish, 5 in the exchange step's) against 16-19 cold: warm x 1.4 <
    cold, where it was x 3, x 2 and x 1.6 as the cold side got faster (a
    second start stopped where it joined the first's optimum,
    ``Options.join_radius``: 40-45 -> 28-34; the cold starts timed rest to
    rest, ``Options.start_timings``: -> 16-19). The warm side has a floor:
    the stall window after its polish converges (4) and the exchange
    step's polish (5). T at most 5e-5 above the cold plan's (the search's
    stall resolution is 1e-4; below it where the warm polish runs on where
    a cold start stopped: -1.4e-4 on one)."""
    req = moved_goal(planner, "demo", offset)
    cold, warm = planner.plan(req), planner.plan(req, warm=demo_warm)
    assert warm.warm == WARM_USED and cold.warm == ""
    assert warm.T < cold.T * (1.0 + 2e-4), (warm.T, cold.T)
    assert warm.iterations * 1.4 < cold.iterations, (warm.iterations, cold.iterations)
    s = planner.settings(req)
    np.testing.assert_allclose(warm.object[0], s.start, atol=1e-9)      # the new endpoints, exactly
    np.testing.assert_allclose(warm.object[-1], s.goal, atol=1e-9)


def test_the_same_request_warm_stops_within_the_stall_window(planner, plan_of, demo_warm):
    cold = plan_of("demo")
    warm = planner.plan(PlanRequest(scenario="demo"), warm=demo_warm)
    assert warm.iterations <= search_module.Options.stall_iterations + 1
    assert abs(warm.T / cold.T - 1.0) < 1e-5


@pytest.mark.parametrize("scenario", ["seed_example3", "demo", "seed_example1_dynamic"])
def test_a_repeated_request_warm_is_never_worse_than_its_plan(planner, plan_of, scenario):
    """The warm start's own shape is timed on the final grid too and kept
    where the polish ends worse (``_warm_kept``): the polish optimises the
    search grid's cost, and from seed_example3's plan, itself a final-grid
    optimum, it moved to a search-grid optimum that leans on peaks between
    samples, 1.3e-3 slower than the plan it started from."""
    cold = plan_of(scenario)
    warm = planner.plan(PlanRequest(scenario=scenario), warm=WarmStart.of(cold))
    assert warm.warm == WARM_USED and warm.cost <= cold.cost, (warm.cost, cold.cost)


def test_a_plan_with_other_knots_warms_a_request_with_its_own(planner, demo_warm):
    """The earlier path is resampled at the request's knots (8 cosine -> 4 uniform)."""
    req = dataclasses.replace(moved_goal(planner, "demo", (0.01, 0.0, 0.0)), knots=4, knot_spacing="uniform")
    cold, warm = planner.plan(req), planner.plan(req, warm=demo_warm)
    assert warm.warm == WARM_USED and warm.knots == 4
    assert warm.T < cold.T * (1.0 + 2e-4) and warm.iterations < cold.iterations


def test_a_start_is_not_stalled_while_it_climbs_back(config, monkeypatch):
    """A goal 10 cm away, warm from demo's plan as planned without a bound
    on T's steps (``Options.t_keep`` = 0; the warm start from the default
    plan does not overshoot), its path moved to the new goal evenly in
    lambda (``warm_knots``' w = lambda, as it was: its ends then move
    faster than the clamped spline can, the shape starts far from its
    optimum): the warm start's first step overshoots T far down and the
    SQP climbs back, its shapes no better meanwhile. Counting those
    iterations as a stall (stall_violation = inf, as before) ended the
    search after 5 iterations at T 3.0x the cold optimum (1.734 s against
    0.5842 s); counted only near feasibility, the warm plan reaches 0.5843
    s in 32 iterations (cold: 29, 73 from evenly timed starts)."""
    monkeypatch.setattr(planner_module, "rest_to_rest", lambda lam: lam)
    planner = Planner(config, Defaults(t_keep=0.0))
    demo_warm = WarmStart.of(planner.plan(PlanRequest(scenario="demo")))
    req = moved_goal(planner, "demo", 0.1 * np.array([-0.821256, 0.570560, 0.0]))
    cold, warm = planner.plan(req), planner.plan(req, warm=demo_warm)
    assert warm.T < cold.T * (1.0 + 2e-4), (warm.T, cold.T)
    init = search_module.Search.__init__
    monkeypatch.setattr(search_module.Search, "__init__", lambda self, p, o, progress=None: init(
        self, p, dataclasses.replace(o, stall_violation=np.inf), progress))
    monkeypatch.setattr(search_module.Search, "base_cost", lambda self, below: np.inf)   # the stall rule alone:
    assert planner.plan(req, warm=demo_warm).T > 2.0 * cold.T      # the initial shapes' guard would search cold


def test_a_warm_shape_without_timing_here_searches_cold_and_says_why(planner, plan_of, demo_warm):
    """Knot values beyond every arm's reach: no timing; the search runs
    cold, to the cold plan, and Plan.warm says why."""
    far = dataclasses.replace(demo_warm, knot_values=demo_warm.knot_values + np.array([5.0, 5.0, 0.0]))
    plan = planner.plan(PlanRequest(scenario="demo"), warm=far)
    assert plan.warm.startswith("its shape has no timing here (") and plan.warm.endswith("searched cold")
    assert plan.T == pytest.approx(plan_of("demo").T, rel=1e-9)


def test_a_warm_polish_stuck_above_the_initial_shapes_searches_cold_too_and_says_so(planner, demo_warm):
    """demo's goal moved 15 cm, near the workspace's edge: the warm start's
    polish stalled at once at T 2.06 s (5 iterations), 2.6x the cold
    plan's 0.79 s, where the initial shapes start at 1.21 s. A warm polish
    that ends above the best initial shape searches cold too (in the same
    search, whose best is the better of both) and says so in Plan.warm.
    Moved 1 cm, the initial shapes are far above the warm polish's end and
    it stays alone."""
    req = moved_goal(planner, "demo", (0.105, 0.105, 0.0))
    cold, warm = planner.plan(req), planner.plan(req, warm=demo_warm)
    assert "above the initial shapes'" in warm.warm and "searched cold too" in warm.warm
    assert warm.T <= cold.T * (1.0 + 1e-6), (warm.T, cold.T)
    near = planner.plan(moved_goal(planner, "demo", (0.01, 0.0, 0.0)), warm=demo_warm)
    assert near.warm == WARM_USED


def test_a_plan_of_another_system_is_refused(planner, demo_warm):
    with pytest.raises(PlanningError) as e:
        planner.plan(PlanRequest(scenario="ur5_box_lift_turn"), warm=demo_warm)
    assert e.value.code == "UNKNOWN_PLAN" and "'two_ur5'" in str(e.value) and "same system" in str(e.value)


def test_a_warm_start_that_dips_below_the_clearance_is_polished_clear(planner, plan_of, config):
    """ur5_over_barrier from its own plan: the one start's best shape dips
    between the search's samples (every candidate does: no other start).
    The dip polish clears it, as it does a better shape that dipped in a
    cold search; before, the padding rounds alone ended in a COLLISION
    error."""
    cold = plan_of("ur5_over_barrier")
    warm = planner.plan(PlanRequest(scenario="ur5_over_barrier"), warm=WarmStart.of(cold))
    assert warm.warm == WARM_USED and warm.min_clearance >= warm.clearance - 1e-9
    assert warm.T < 1.02 * cold.T


def test_a_squeezing_plan_warms_its_squeeze_too(planner, plan_of):
    """seed_example1_dynamic squeezes the object: the warm start's squeeze
    polish starts from the earlier plan's internal wrench, and keeps what
    it gained: T 3.1e-4 below the warm plan from none and the cold plan.
    Iterations: measured 24 against 23 from none, the cold search 26
    (before the squeeze's variables started at a tenth of the identity's
    curvature, ``search.NU_CURVATURE``: 25 against 37 and 77); from either
    wrench the squeeze now ends at its stall window's floor (12)."""
    cold = plan_of("seed_example1_dynamic")
    assert cold.internal is not None
    warm = WarmStart.of(cold)
    with_squeeze = planner.plan(PlanRequest(scenario="seed_example1_dynamic"), warm=warm)
    without = planner.plan(PlanRequest(scenario="seed_example1_dynamic"),
                           warm=dataclasses.replace(warm, internal=None))
    assert with_squeeze.internal is not None and with_squeeze.iterations <= cold.iterations
    assert with_squeeze.T < without.T and with_squeeze.T < cold.T * (1.0 + 2e-4), (with_squeeze.T, without.T, cold.T)
