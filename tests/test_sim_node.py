"""The simulation node with the planning node, on a private ROS domain: a plan
is executed by the simulated arms and tracked; a plan from the simulated
arms' current state; bad trajectories refused on the wire with their reason
while the arms stay held; a new trajectory replaces a running one; reset."""
import math
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from coop_dynamics import names
from coop_dynamics.closure import endpoint_pose
from coop_dynamics.model import build_chain
from coop_dynamics.qos import COMMAND, STATE, SUMMARIES
from coop_dynamics.loading import load_config
from coop_msgs.msg import TrackingSummary
from coop_msgs.srv import PlanTransfer
from coop_planner.messages import pose_msg
from coop_planner.node import SUBSCRIBERS_MATCHED
from coop_planner.start_state import StartTolerances
from coop_sim.node import PUBLISHERS_MATCHED
from conftest import REPO, NodeProcess, call, wait_until

CONFIG = load_config(REPO / "config")
OBJECT_BOUND = 0.5e-3      # m: closed-loop object error on dynamic plans (README, "Simulation")
JOINT_BOUND = 2e-3         # rad
SETTLE_S = 1.0             # s: the arms rest on their controllers' hold within this after a plan's motion


@pytest.fixture(scope="module")
def nodes(tmp_path_factory):
    logs = tmp_path_factory.mktemp("sim")
    planner = NodeProcess("coop_planner.node", logs)
    sim = NodeProcess("coop_sim.node", logs)
    try:
        planner.wait_for("ready:")
        sim.wait_for("ready:")
        sim.wait_for(PUBLISHERS_MATCHED)         # both sides of the match: the planner's trajectories
        planner.wait_for(SUBSCRIBERS_MATCHED)    # reach the simulation from here on
        yield planner, sim
    finally:
        planner.stop()
        sim.stop()


class IO:
    def __init__(self, node):
        self.node = node
        self.tracking, self.states, self.poses = [], [], []
        self.subs = [node.create_subscription(TrackingSummary, "/coop/sim/tracking", self.tracking.append, SUMMARIES),
                     node.create_subscription(JointState, "/joint_states", self.states.append, STATE),
                     node.create_subscription(PoseStamped, "/coop/sim/object_pose", self.poses.append, STATE)]
        self.plan = node.create_client(PlanTransfer, names.PLAN_SERVICE)
        self.reset = node.create_client(Trigger, names.SIM_RESET)
        self.pubs = {arm: node.create_publisher(JointTrajectory, f"/coop/{arm}/joint_trajectory", COMMAND)
                     for arm in ("left", "right")}

    def close(self):
        for s in self.subs:
            self.node.destroy_subscription(s)
        for p in self.pubs.values():
            self.node.destroy_publisher(p)
        self.node.destroy_client(self.plan)
        self.node.destroy_client(self.reset)

    def call(self, client, req, timeout=60.0):
        assert client.wait_for_service(timeout_sec=20)
        return call(client, req, timeout)

    def next_tracking(self, since: int, timeout=20.0) -> TrackingSummary:
        assert wait_until(lambda: len(self.tracking) > since, timeout), "no tracking summary"
        return self.tracking[since]

    def joints(self) -> dict:
        assert wait_until(lambda: self.states, 10)
        m = self.states[-1]
        return dict(zip(m.name, m.position))

    def fastest_joint(self) -> float:
        """The largest |velocity| (rad/s) of the latest joint state messages
        (each joint's newest reading)."""
        latest = {}
        for m in self.states[-10:]:
            latest.update(zip(m.name, m.velocity))
        return max(abs(v) for v in latest.values())


@pytest.fixture(scope="module")
def io(ros_client, nodes):
    io = IO(ros_client)
    assert wait_until(lambda: all(p.get_subscription_count() > 0 for p in io.pubs.values()), 20)
    yield io
    io.close()


def _ok(tr: TrackingSummary):
    assert tr.status == TrackingSummary.STATUS_DONE, tr.message
    assert tr.max_object_position_error < OBJECT_BOUND
    assert max(tr.max_joint_error) < JOINT_BOUND
    assert tr.steps > 0


def test_a_plan_is_executed_and_tracked(io):
    n = len(io.tracking)
    res = io.call(io.plan, PlanTransfer.Request(scenario="demo"))
    assert res.success, res.message
    tr = io.next_tracking(n)
    assert tr.plan_id == res.plan_id
    _ok(tr)
    assert tr.feed_forward == "torque_qp"          # no effort in the points: the node's closed-chain torques
    assert tr.duration == pytest.approx(res.transfer_time, abs=2e-3)
    assert tr.header.stamp == res.trajectories[0].header.stamp
    # at the goal, held still
    goal = res.trajectories[0].points[-1].positions
    q = io.joints()
    assert np.allclose([q[nm] for nm in res.trajectories[0].joint_names], goal, atol=1e-3)
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in io.states[-100:]]
    assert 1.0 / np.median(np.diff(stamps)) == pytest.approx(250.0, rel=0.05)


def test_a_plan_from_the_simulated_arms_state(io):
    """After the first plan the arms stand at the goal: planning from the
    current state back to the scenario's start needs the simulated state.
    As a user would, the request waits until the arms are at rest (the
    planner refuses a moving start): a plan's motion ends with its tracking
    summary, the arms settle on their controllers' hold after it (measured:
    0.016-0.018 rad/s on one joint at once, 2e-4 rad/s 0.1 s later)."""
    sc = CONFIG.scenarios["demo"]
    chain = build_chain(CONFIG.systems[sc.system])
    start = endpoint_pose(chain, sc.start)
    assert wait_until(lambda: io.fastest_joint() <= StartTolerances().velocity, SETTLE_S), io.fastest_joint()
    n = len(io.tracking)
    res = io.call(io.plan, PlanTransfer.Request(scenario="demo", use_custom_poses=True, start_from_current=True,
                                                goal=pose_msg(start), start=pose_msg(start), effort=True))
    assert res.success, res.message
    q = io.joints()
    first = res.trajectories[0].points[0].positions
    assert np.allclose([q[nm] for nm in res.trajectories[0].joint_names], first, atol=1e-3)
    tr = io.next_tracking(n)
    assert tr.plan_id == res.plan_id
    _ok(tr)
    assert tr.feed_forward == "points"


def _trajectory(names, q, times, stamp=Time(), dq=0.0):
    pts = [JointTrajectoryPoint(positions=[float(x) + dq * (k > 0) for x in q], velocities=[0.0] * len(q),
                                accelerations=[0.0] * len(q),
                                time_from_start=Duration(sec=int(t), nanosec=int(round((t % 1) * 1e9))))
           for k, t in enumerate(times)]
    return JointTrajectory(header=_header(stamp), joint_names=list(names), points=pts)


def _header(stamp):
    from std_msgs.msg import Header
    return Header(stamp=stamp, frame_id="world")


def _names(arm):
    return CONFIG.systems["vertical_3r"].arm(arm).joint_names


def _rejected(io, msg, arm, fragment):
    n = len(io.tracking)
    io.pubs[arm].publish(msg)
    tr = io.next_tracking(n)
    assert tr.status == TrackingSummary.STATUS_REJECTED
    assert fragment in tr.message, tr.message
    return tr


def test_bad_trajectories_are_refused_and_the_arms_held(io, ros_client):
    time.sleep(1.0)                      # the last motion's small residual settles
    q = io.joints()
    left = [q[n] for n in _names("left")]
    assert wait_until(lambda: io.poses, 10)
    before = io.poses[-1].pose.position
    _rejected(io, _trajectory(["left_joint1", "left_joint2", "elbow"], left, [0.0, 1.0]), "left", "are not arm left's")
    now = ros_client.get_clock().now().nanoseconds + int(1000e9)
    far = Time(sec=now // 1_000_000_000, nanosec=now % 1_000_000_000)
    _rejected(io, _trajectory(_names("left"), left, [0.0, 1.0], stamp=far), "left", "max_start_delay")
    jump = [x + 0.5 for x in left]
    _rejected(io, _trajectory(_names("left"), jump, [0.0, 1.0]), "left", "start_tolerance")
    bad = _trajectory(_names("left"), left, [0.0, 1.0])
    bad.points[1].positions[0] = math.nan
    _rejected(io, bad, "left", "non-finite positions")
    _rejected(io, _trajectory(_names("left"), left, [0.5, 0.2]), "left", "increase strictly")
    time.sleep(0.3)
    after = io.poses[-1].pose.position
    assert abs(after.x - before.x) + abs(after.y - before.y) + abs(after.z - before.z) < 1e-5
    assert io.poses[-1].header.stamp != io.poses[-2].header.stamp        # still simulating


def test_a_new_trajectory_replaces_the_running_one(io, ros_client):
    q = io.joints()
    n = len(io.tracking)
    now = ros_client.get_clock().now().nanoseconds + int(0.2e9)
    stamp = Time(sec=now // 1_000_000_000, nanosec=now % 1_000_000_000)
    for arm in ("left", "right"):
        io.pubs[arm].publish(_trajectory(_names(arm), [q[x] for x in _names(arm)], [0.0, 3.0], stamp=stamp))
    time.sleep(1.0)
    for arm in ("left", "right"):
        io.pubs[arm].publish(_trajectory(_names(arm), [q[x] for x in _names(arm)], [0.0, 0.5]))
    first = io.next_tracking(n)
    assert first.status == TrackingSummary.STATUS_REPLACED
    assert first.duration < 2.0            # replaced 0.8 s in; a simulation can fall behind, never run ahead
    second = io.next_tracking(n + 1)
    _ok(second)
    # the replaced motion ran in simulated time until the new one started (a step either side)
    started = [s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in (first, second)]
    assert abs(started[1] - started[0] - first.duration) <= 2.5e-3


def test_reset_puts_the_arms_back_at_the_start(io):
    res = io.call(io.reset, Trigger.Request())
    assert res.success
    sc = CONFIG.scenarios["demo"]
    chain = build_chain(CONFIG.systems[sc.system])
    from coop_dynamics.closure import scenario_branches, solve_ik
    Q = solve_ik(chain, endpoint_pose(chain, sc.start)[None], scenario_branches(chain, sc))
    n = len(io.states)
    assert wait_until(lambda: len(io.states) > n + 5, 10)
    q = dict(zip(io.states[-1].name, io.states[-1].position))
    names = [nm for am in chain.arms for nm in am.spec.joint_names]
    assert np.allclose([q[nm] for nm in names], np.concatenate([x[0] for x in Q]), atol=1e-3)


def test_a_lone_trajectory_without_effort_runs_after_pair_wait(io):
    """One arm's trajectory without effort waits pair_wait (0.5 s) for the
    other's (their closed-chain torques are its feed-forward), then runs on
    the holding torques, and says so."""
    q = io.joints()
    n = len(io.tracking)
    t0 = time.monotonic()
    io.pubs["left"].publish(_trajectory(_names("left"), [q[x] for x in _names("left")], [0.0, 0.3]))
    tr = io.next_tracking(n)
    assert time.monotonic() - t0 > 0.5 + 0.3
    _ok(tr)
    assert tr.feed_forward == "none"
