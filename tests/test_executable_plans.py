"""Plans real arms can run, through the planning node: a start from the
arms' measured state (merged and per-arm joint states; inconsistent, stale,
partial and moving states refused with their codes), one synchronised start
instant in the future for both arms, both arms in one trajectory, and
feed-forward efforts equal to the dynamics node's torques at the points."""
import contextlib
import threading
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from coop_dynamics import names
from coop_dynamics.qos import INPUT
from coop_dynamics.loading import load_config
from coop_msgs.msg import ClosedChainDynamics, PlanError
from coop_msgs.srv import PlanTransfer
from conftest import REPO, call, planner_and_dynamics, wait_until

R = PlanTransfer.Request
STATES = "/coop_test/joint_states"
CONFIG = load_config(REPO / "config")


@pytest.fixture(scope="module")
def nodes(tmp_path_factory):
    with planner_and_dynamics(tmp_path_factory.mktemp("exec"), "-r", f"{names.JOINT_STATES}:={STATES}",
                              "-p", "start_delay:=0.4") as nodes:
        yield nodes


@pytest.fixture(scope="module")
def io(ros_client, nodes):
    client = ros_client.create_client(PlanTransfer, names.PLAN_SERVICE)
    assert client.wait_for_service(timeout_sec=20)
    states = ros_client.create_publisher(JointState, STATES, 10)
    assert wait_until(lambda: states.get_subscription_count() > 0, 20)
    return client, states


def ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@contextlib.contextmanager
def streaming(ros_client, pub, names, q, v=None, age=0.0, split=None, rate=100.0):
    """Joint states at ``rate`` Hz while the block runs, as a robot's
    joint_state_broadcaster publishes them: each stamped ``age`` s before it
    is sent, one message or one per group of ``split`` names. The block
    starts once the node has had a few (0.2 s)."""
    v = np.zeros(len(q)) if v is None else v
    groups = [range(len(names))] if split is None else [range(i, min(i + split, len(names)))
                                                        for i in range(0, len(names), split)]
    stop = threading.Event()

    def run():
        while not stop.is_set():
            now = ros_client.get_clock().now().nanoseconds - int(age * 1e9)
            stamp = Time(sec=now // 1_000_000_000, nanosec=now % 1_000_000_000)
            for g in groups:
                msg = JointState(name=[names[i] for i in g], position=[float(q[i]) for i in g],
                                 velocity=[float(v[i]) for i in g])
                msg.header.stamp = stamp
                pub.publish(msg)
            stop.wait(1.0 / rate)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        time.sleep(0.2)
        yield
    finally:
        stop.set()
        thread.join()


def mid_pose_joints(client, scenario):
    """Joints where a plan of ``scenario`` is half way: a consistent state off the scenario's start."""
    resp = call(client, R(scenario=scenario))
    assert resp.success
    names = [n for t in resp.trajectories for n in t.joint_names]
    k = len(resp.trajectories[0].points) // 2
    q = np.concatenate([np.array(t.points[k].positions) for t in resp.trajectories])
    return names, q


@pytest.mark.parametrize("scenario,split", [("demo", None), ("demo", 3), ("seed_example3", None),
                                            ("ur5_box_lift_turn", 6)])
def test_a_plan_starts_exactly_where_the_arms_are(ros_client, io, scenario, split):
    client, states = io
    names, q = mid_pose_joints(client, scenario)
    with streaming(ros_client, states, names, q, split=split):
        resp = call(client, R(scenario=scenario, start_from_current=True))
    assert resp.success, resp.message
    first = np.concatenate([np.array(t.points[0].positions) for t in resp.trajectories])
    np.testing.assert_allclose(first, q, atol=1e-9)
    assert all(np.allclose(t.points[0].velocities, 0.0, atol=1e-12) for t in resp.trajectories)


def test_bad_start_states_get_their_codes_and_the_node_serves_on(ros_client, io):
    client, states = io
    names, q = mid_pose_joints(client, "demo")
    # joints never received (Baxter's): named
    baxter = [n for a in CONFIG.system_of("baxter_box_transfer").arms for n in a.joint_names]
    r = call(client, R(scenario="baxter_box_transfer", start_from_current=True))
    assert r.error_code == PlanError.START_STATE_MISSING and baxter[0] in r.message
    # moving
    with streaming(ros_client, states, names, q, v=np.full(len(q), 0.2)):
        r = call(client, R(scenario="demo", start_from_current=True))
    assert r.error_code == PlanError.START_MOVING and "moving start is out of scope" in r.message
    # stale
    with streaming(ros_client, states, names, q, age=5.0):
        r = call(client, R(scenario="demo", start_from_current=True))
    assert r.error_code == PlanError.STALE_STATE and "s old" in r.message
    # inconsistent: one arm moved 2 cm away from the object
    bad = q.copy()
    bad[0] += 0.05
    with streaming(ros_client, states, names, bad):
        r = call(client, R(scenario="demo", start_from_current=True))
    assert r.error_code == PlanError.START_STATE_INCONSISTENT and "closure gap" in r.message
    # a bad delay
    r = call(client, R(scenario="demo", start_delay=120.0))
    assert r.error_code == PlanError.BAD_START_DELAY
    # and the node serves on
    with streaming(ros_client, states, names, q):
        assert call(client, R(scenario="demo", start_from_current=True)).success


def test_both_arms_start_at_one_future_instant_and_the_combined_trajectory_agrees(ros_client, io):
    client, _ = io
    got = []
    ros_client.create_subscription(JointTrajectory, "/coop/joint_trajectory", got.append, INPUT)
    before = ros_client.get_clock().now().nanoseconds
    resp = call(client, R(scenario="seed_example1", start_delay=0.75))
    assert resp.success
    stamps = {ns(t.header.stamp) for t in resp.trajectories}
    assert len(stamps) == 1
    stamp = stamps.pop()
    # in the future by start_delay from when it was published (after the call was made)
    assert stamp - before >= 0.75e9 and stamp - ros_client.get_clock().now().nanoseconds > 0.3e9
    assert wait_until(lambda: any(ns(m.header.stamp) == stamp for m in got), 10)
    both = next(m for m in got if ns(m.header.stamp) == stamp)
    assert list(both.joint_names) == [n for t in resp.trajectories for n in t.joint_names]
    for k, p in enumerate(both.points):
        parts = [t.points[k] for t in resp.trajectories]
        assert list(p.positions) == [x for q in parts for x in q.positions]
        assert list(p.accelerations) == [x for q in parts for x in q.accelerations]
        assert p.time_from_start == parts[0].time_from_start
    # the node's default delay
    resp = call(client, R(scenario="seed_example1"))
    t = resp.trajectories[0].header.stamp
    assert 0.35e9 <= ns(t) - before


def test_feed_forward_efforts_equal_the_dynamics_nodes_torques(ros_client, io):
    client, _ = io
    dyn = []
    ros_client.create_subscription(ClosedChainDynamics, "/coop/closed_chain_dynamics", dyn.append, INPUT)
    resp = call(client, R(scenario="seed_example1_dynamic", effort=True))
    assert resp.success
    assert wait_until(lambda: any(m.plan_id == resp.plan_id for m in dyn), 30)
    d = next(m for m in dyn if m.plan_id == resp.plan_id)
    assert d.status == 0 and d.distribution_rule == "torque_qp"
    for arm, traj in zip(d.arms, resp.trajectories):
        E = np.array([p.effort for p in traj.points])
        ours = np.array(arm.effort).reshape(E.shape)
        np.testing.assert_allclose(E, ours, atol=1e-9)
    # without the request field the node's default (off): no efforts
    resp = call(client, R(scenario="seed_example1_dynamic"))
    assert all(len(p.effort) == 0 for p in resp.trajectories[0].points)
