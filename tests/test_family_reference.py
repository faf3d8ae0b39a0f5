"""The method's own family at its optimum (bench/family.py), the tool that
tells the search's loss from the family's: it must solve the planner's
family, keep the planner's limits (checked by the numeric path, pinocchio's
dynamics) and be at least as good as any plan in it."""
import sys

import pytest

from conftest import REPO

sys.path.insert(0, str(REPO / "bench"))
import family  # noqa: E402
from coop_dynamics.loading import load_config  # noqa: E402
from coop_planner.planner import Planner, PlanRequest  # noqa: E402


@pytest.fixture(scope="module")
def planner():
    return Planner(load_config(REPO / "config"))


@pytest.fixture(scope="module")
def squeezing_plan(planner):
    """seed_example2 in dynamic mode, 4 knots: a plan that squeezes the object."""
    plan = planner.plan(PlanRequest(scenario="seed_example2", mode="dynamic", knots=4))
    assert plan.internal is not None
    return plan


def test_family_optimum_keeps_the_limits_on_the_numeric_path_and_beats_the_plan(planner, squeezing_plan):
    plan = squeezing_plan
    r = family.optimum(planner, plan)
    assert r["status"] == "Solve_Succeeded"
    worst = family.check(planner, plan, r)
    assert max(worst.values()) <= 1 + 1e-6, worst               # every limit holds at every sample
    assert max(worst["velocity"], worst["torque"]) >= 1 - 1e-6, worst    # and one binds: T is a minimum
    # the plan is a point of this family (its squeeze is one choice of the free nu): the optimum is no worse
    assert r["T"] <= plan.T * (1 + 1e-9)


def test_the_planners_squeeze_splines_are_a_subfamily_of_the_free_squeeze(planner, squeezing_plan):
    free = family.optimum(planner, squeezing_plan)
    spline = family.optimum(planner, squeezing_plan, squeeze="spline")
    assert spline["status"] == "Solve_Succeeded"
    assert max(family.check(planner, squeezing_plan, spline).values()) <= 1 + 1e-6
    assert spline["T"] >= free["T"] * (1 - 1e-6)


def test_kinematic_search_reaches_its_familys_optimum(planner):
    """Velocity limits only: the planner's search (SLSQP on its grid) ends
    within 0.1 % of the family's optimum on the final grid."""
    plan = planner.plan(PlanRequest(scenario="seed_example2", knots=4))
    r = family.optimum(planner, plan)
    assert r["status"] == "Solve_Succeeded"
    assert max(family.check(planner, plan, r).values()) <= 1 + 1e-6
    assert plan.T * (1 - 1e-9) >= r["T"] >= plan.T / 1.001


def test_dynamic_search_ends_near_its_familys_optimum(planner, squeezing_plan):
    """Torque limits and a squeeze: the search grid alone left the plan 0.9 %
    above its family's optimum here (the optimum leaned on limits peaking
    between the search's samples); with the exchange step (the final grid's
    active samples added, ``Search.refine_on``) 0.17 %."""
    r = family.optimum(planner, squeezing_plan, squeeze="spline")
    assert r["status"] == "Solve_Succeeded"
    assert r["T"] <= squeezing_plan.T <= r["T"] * 1.003
