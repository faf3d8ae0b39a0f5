"""Unspun subscriptions (coop_dynamics.unspun) with real rclpy entities on
this run's private domain: another process publishes, the subscription's
node is never spun (its parent is, by an executor that must not run the
subscription's callback), and ``take`` gets what the QoS history holds:
every message of a keep-all queue, in order; the newest N of a keep-last N
queue. The planning node's joint states (coop_planner.joint_states) read
that way: per-arm messages merge, and an unstamped message ages from when
DDS received it."""
import os
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Header, Int64

from coop_dynamics.unspun import Unspun, take
from coop_planner.joint_states import JointStates
from conftest import node_env, wait_until

PUBLISH = """
import sys, rclpy
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int64
rclpy.init()
node = rclpy.create_node("unspun_publisher")
keep_all = sys.argv[2] == "all"
qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                 history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST)
pub = node.create_publisher(Int64, "/unspun_test/numbers", qos)
while pub.get_subscription_count() == 0:
    rclpy.spin_once(node, timeout_sec=0.05)
for k in range(int(sys.argv[1])):
    pub.publish(Int64(data=k))
assert pub.wait_for_all_acked(Duration(seconds=30))
"""


@pytest.fixture
def parent():
    """A node spun on its own thread (what raised in its spin is collected)."""
    os.environ.update({k: v for k, v in node_env().items() if k.startswith("ROS_")})
    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("unspun_parent", namespace="/unspun_test", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    errors = []

    def spin():
        try:
            ex.spin()
        except Exception as e:
            errors.append(e)
    threading.Thread(target=spin, daemon=True).start()
    node.errors = errors
    yield node
    ex.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)


def publish(count: int, history: str) -> None:
    subprocess.run([sys.executable, "-c", PUBLISH, str(count), history], env=node_env(), check=True, timeout=120)


def test_a_keep_all_queue_holds_every_message_until_taken(parent):
    helper = Unspun(parent, "numbers")
    assert helper.node.get_fully_qualified_name() == "/unspun_test/unspun_parent_numbers"
    qos = QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    sub = helper.subscribe(Int64, "/unspun_test/numbers", qos)
    publish(3000, "all")                     # far more than any keep-last depth, all before the first take
    first = take(sub, 1000)                  # a take with a limit leaves the rest queued
    rest = take(sub)
    assert len(first) == 1000
    assert [m.data for m, _ in first + rest] == list(range(3000))
    received = [info["received_timestamp"] for _, info in first + rest]
    assert all(0 < info["source_timestamp"] <= r for (_, info), r in zip(first + rest, received))
    assert take(sub) == []
    assert parent.errors == []               # the parent's executor never ran the unspun callback
    helper.close()


def test_a_keep_last_queue_holds_the_newest_messages(parent):
    helper = Unspun(parent, "numbers")
    qos = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
    sub = helper.subscribe(Int64, "/unspun_test/numbers", qos)
    publish(50, "last")
    assert wait_until(lambda: sub.get_publisher_count() == 0, 20)
    assert [m.data for m, _ in take(sub)] == list(range(40, 50))
    helper.close()


def test_joint_states_merge_per_arm_messages_and_age_from_reception(parent):
    states = JointStates(parent, "joint_states")
    assert states.topic == "/unspun_test/joint_states"
    pub_node = rclpy.create_node("unspun_arms", context=parent.context)
    pub = pub_node.create_publisher(JointState, "/unspun_test/joint_states", 10)
    assert wait_until(lambda: pub.get_subscription_count() > 0, 20)
    stamp = pub_node.get_clock().now().to_msg()
    pub.publish(JointState(header=Header(stamp=stamp), name=["l1", "l2"],
                           position=[0.1, 0.2], velocity=[1.0, 2.0]))
    pub.publish(JointState(name=["r1"], position=[0.3]))          # unstamped, no velocities
    time.sleep(0.5)
    snap = states.snapshot()
    assert {n: snap[n][:2] for n in snap} == {"l1": (0.1, 1.0), "l2": (0.2, 2.0), "r1": (0.3, 0.0)}
    assert all(0.45 < age < 5.0 for _, _, age in snap.values()), snap     # from reception, not from the snapshot
    pub.publish(JointState(name=["r1"], position=[0.4]))
    assert wait_until(lambda: states.snapshot()["r1"][0] == 0.4, 10)
    assert states.snapshot()["l1"][0] == 0.1                               # the other arm's state is kept
    pub_node.destroy_node()
    states.close()
