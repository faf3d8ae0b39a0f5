"""The dynamics node's pairing of trajectories and summaries, without ROS:
plain stand-in messages and a clock given by the test."""
import types

import pytest

from coop_dynamics.pairing import SUMMARIES_KEPT, Pairing, stamp_id


def msg():
    return types.SimpleNamespace(header=types.SimpleNamespace(stamp=None))


def summary(scenario="demo", plan_id="p1", rule="torque_qp"):
    return types.SimpleNamespace(scenario=scenario, plan_id=plan_id, distribution_rule=rule)


@pytest.fixture
def pairing(config):
    return Pairing(config, "torque_qp", "demo", timeout=5.0, summary_wait=3.0, max_pending=2)


def test_a_pair_with_its_summary_is_ready_at_once(pairing):
    key = (10, 0)
    pairing.add_summary(key, summary(plan_id="plan-a"))
    pairing.add_trajectory(key, "left", msg(), now=0.0)
    assert pairing.take(0.0) == ([], [])                       # one arm: waits
    pairing.add_trajectory(key, "right", msg(), now=0.1)
    ready, given_up = pairing.take(0.1)
    assert given_up == [] and len(ready) == 1
    k, entry, resolved = ready[0]
    assert k == key and set(entry.msgs) == {"left", "right"}
    assert (resolved.system, resolved.scenario, resolved.plan_id, resolved.warning) == \
        ("vertical_3r", "demo", "plan-a", "")
    assert pairing.pending == {}


def test_a_pair_without_summary_waits_then_takes_the_default_scenario(pairing):
    key = (11, 5)
    for arm in ("left", "right"):
        pairing.add_trajectory(key, arm, msg(), now=0.0)
    assert pairing.take(2.9) == ([], [])
    (_, _, resolved), = pairing.take(3.1)[0]
    assert (resolved.system, resolved.scenario, resolved.plan_id) == ("vertical_3r", "demo", stamp_id(key))


def test_an_unpaired_trajectory_is_given_up_after_the_timeout(pairing):
    pairing.add_trajectory((12, 0), "left", msg(), now=0.0)
    assert pairing.take(4.9) == ([], [])
    ready, given_up = pairing.take(5.1)
    assert ready == [] and len(given_up) == 1 and "only ['left']" in given_up[0][2] and "5.0 s" in given_up[0][2]


def test_waits_count_from_when_the_node_was_last_free(pairing):
    pairing.add_trajectory((13, 0), "left", msg(), now=0.0)
    pairing.idle(4.0)                                   # busy until t = 4 s: the trajectory has not waited
    assert pairing.take(8.9) == ([], [])
    assert len(pairing.take(9.1)[1]) == 1


def test_too_many_unpaired_plans_drop_the_oldest(pairing):
    assert pairing.add_trajectory((1, 0), "left", msg(), now=0.0) == []
    assert pairing.add_trajectory((2, 0), "left", msg(), now=1.0) == []
    dropped = pairing.add_trajectory((3, 0), "left", msg(), now=2.0)
    assert [d[0] for d in dropped] == [(1, 0)] and "too many unpaired" in dropped[0][2]
    assert set(pairing.pending) == {(2, 0), (3, 0)}


def test_arms_no_system_has_resolve_to_no_system(pairing):
    key = (14, 0)
    for arm in ("left", "arm1"):
        pairing.add_trajectory(key, arm, msg(), now=0.0)
    (_, _, resolved), = pairing.take(0.0)[0]
    assert resolved.system == ""


def test_a_plan_made_for_another_rule_is_flagged(config):
    pairing = Pairing(config, "torque_optimal", "demo", 5.0, 3.0, 16)
    key = (15, 0)
    pairing.add_summary(key, summary(rule="torque_qp"))
    for arm in ("left", "right"):
        pairing.add_trajectory(key, arm, msg(), now=0.0)
    (_, _, resolved), = pairing.take(0.0)[0]
    assert "torque_qp" in resolved.warning and "torque_optimal" in resolved.warning


def test_names_and_the_kept_summaries(pairing):
    assert pairing.named((16, 3)) == (stamp_id((16, 3)), "")
    pairing.add_summary((16, 3), summary(scenario="demo", plan_id="x"))
    assert pairing.named((16, 3)) == ("x", "demo") and pairing.named((16, 3), "y", "z") == ("y", "z")
    for i in range(SUMMARIES_KEPT + 5):
        pairing.add_summary((100 + i, 0), summary())
    assert len(pairing.summaries) == SUMMARIES_KEPT and (16, 3) not in pairing.summaries
