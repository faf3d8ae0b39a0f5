"""The simulation node flat out, on a private ROS domain: at real_time_factor 0
it steps without pause (and publishes /clock), and still takes what it is
sent at once, between its rounds of steps: trajectories (refused ones
answered with their reason) and a reset."""
import time

import pytest
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from coop_dynamics import names
from coop_dynamics.qos import COMMAND, STATE, SUMMARIES
from coop_msgs.msg import TrackingSummary
from conftest import NodeProcess, wait_until

ANSWER_BOUND = 0.5     # s of wall time. A round is at most 50 steps (~5 ms); the slowest of 20 answers measured
                       # 16-19 ms idle, 50-63 ms with three busy processes on 2 cores. With the lock the node
                       # had before (the stepping took it back at once) 47-105 ms, and once in CI at rtf 1 a
                       # replacement was taken at least 1.4 s late


@pytest.fixture(scope="module")
def flat_out(tmp_path_factory, ros_client):
    sim = NodeProcess("coop_sim.node", tmp_path_factory.mktemp("flat_out"),
                      "-p", "real_time_factor:=0.0", "-p", "publish_clock:=true")
    tracking, clock = [], []
    subs = [ros_client.create_subscription(TrackingSummary, "/coop/sim/tracking",
                                           lambda m: tracking.append((time.monotonic(), m)), SUMMARIES),
            ros_client.create_subscription(Clock, "/clock", lambda m: clock.append((time.monotonic(), m)), STATE)]
    pub = ros_client.create_publisher(JointTrajectory, "/coop/left/joint_trajectory", COMMAND)
    reset = ros_client.create_client(Trigger, names.SIM_RESET)
    try:
        sim.wait_for("ready:")
        assert wait_until(lambda: pub.get_subscription_count() > 0, 20)
        yield pub, reset, tracking, clock
    finally:
        for s in subs:
            ros_client.destroy_subscription(s)
        ros_client.destroy_publisher(pub)
        ros_client.destroy_client(reset)
        sim.stop()


def _seconds(m: Clock) -> float:
    return m.clock.sec + 1e-9 * m.clock.nanosec


def test_it_runs_faster_than_the_clock(flat_out):
    clock = flat_out[3]
    assert wait_until(lambda: len(clock) > 10, 20)
    n = len(clock)
    time.sleep(1.0)
    (w0, c0), (w1, c1) = clock[n - 1], clock[-1]
    assert (_seconds(c1) - _seconds(c0)) / (w1 - w0) > 2.0      # simulated s per wall s


def test_trajectories_are_taken_at_once(flat_out):
    pub, _, tracking, _ = flat_out
    waits = []
    for _ in range(20):
        n, sent = len(tracking), time.monotonic()
        pub.publish(JointTrajectory(joint_names=["nope"], points=[JointTrajectoryPoint(positions=[0.0])]))
        assert wait_until(lambda: len(tracking) > n, 10), "no answer"
        received, summary = tracking[n]
        assert summary.status == TrackingSummary.STATUS_REJECTED
        assert "are not arm left's" in summary.message, summary.message
        waits.append(received - sent)
        time.sleep(0.05)
    assert max(waits) < ANSWER_BOUND, waits


def test_a_reset_is_answered_and_it_carries_on(flat_out):
    _, reset, _, clock = flat_out
    assert reset.wait_for_service(timeout_sec=20)
    fut = reset.call_async(Trigger.Request())
    assert wait_until(fut.done, 10), "no answer"
    assert fut.result().success, fut.result().message
    n = len(clock)
    assert wait_until(lambda: len(clock) > n + 10, 10)
