"""The dynamics node as a real process on a private DDS domain, fed with
trajectories over real topics by an rclpy client."""
import math
import threading

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
import pytest
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from coop_dynamics import convert, trajectories
from coop_dynamics.closed_chain import inverse_dynamics
from coop_dynamics.model import build_chain
from coop_dynamics.qos import INPUT, LATCHED, SUMMARIES as SUMMARY
from coop_dynamics.loading import load_config
from coop_msgs.msg import ClosedChainDynamics, PlanSummary
from conftest import REPO, NodeProcess, wait_until



@pytest.fixture(scope="module")
def dynamics_node(tmp_path_factory):
    proc = NodeProcess("coop_dynamics.node", tmp_path_factory.mktemp("dyn"))
    proc.wait_for("ready:")
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def io(ros_client, dynamics_node):
    config = load_config(REPO / "config")
    arms = sorted({a.name for s in config.systems.values() for a in s.arms})
    pubs = {a: ros_client.create_publisher(JointTrajectory, f"/coop/{a}/joint_trajectory", LATCHED) for a in arms}
    summary_pub = ros_client.create_publisher(PlanSummary, "/coop/plan_summary", SUMMARY)
    received, lock = [], threading.Lock()

    def on_msg(m):
        with lock:
            received.append(m)
    subs = [ros_client.create_subscription(ClosedChainDynamics, "/coop/closed_chain_dynamics", on_msg, INPUT)]
    states = []
    subs.append(ros_client.create_subscription(JointState, "/coop/left/joint_states", states.append, 2000))
    assert wait_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 20)
    yield config, pubs, summary_pub, received, states
    # latched: left alive, these would hand this module's last trajectories to the next modules' nodes
    for x in [*pubs.values(), summary_pub]:
        ros_client.destroy_publisher(x)
    for x in subs:
        ros_client.destroy_subscription(x)


_stamp = [1000]


def next_stamp():
    """A fresh plan start time (pairs are keyed by stamp)."""
    _stamp[0] += 1
    return Time(sec=_stamp[0], nanosec=0)


def make_pair(chain, scenario, stamp, N=60):
    t, X, V, A, Qs, Qd, Qdd = trajectories.smooth_trajectory(chain, scenario, N=N, reach=0.4)
    msgs = {}
    for am, Q, qd, qdd in zip(chain.arms, Qs, Qd, Qdd):
        m = JointTrajectory(joint_names=am.spec.joint_names)
        m.header.stamp = stamp
        for k in range(N):
            m.points.append(JointTrajectoryPoint(positions=Q[k].tolist(), velocities=qd[k].tolist(),
                                                 accelerations=qdd[k].tolist(),
                                                 time_from_start=convert.s_to_duration(float(t[k]))))
        msgs[am.spec.name] = m
    return t, Qs, Qd, Qdd, msgs


def send(io, scenario_name, msgs, stamp, plan_id):
    config, pubs, summary_pub, received, _ = io
    summary_pub.publish(PlanSummary(plan_id=plan_id, scenario=scenario_name, header=msgs[next(iter(msgs))].header))
    for arm, m in msgs.items():
        pubs[arm].publish(m)


def result_for(io, plan_id, timeout=20):
    received = io[3]
    found = []
    assert wait_until(lambda: bool(found.extend(m for m in list(received) if m.plan_id == plan_id) or found),
                      timeout), f"no ClosedChainDynamics for {plan_id}; got {[m.plan_id for m in received]}"
    return found[0]


@pytest.mark.parametrize("scenario_name", ["demo", "seed_example1", "seed_example3"])
def test_dynamics_node_publishes_the_closed_chain_dynamics(io, scenario_name):
    config = io[0]
    chain = build_chain(config.system_of(scenario_name))
    stamp = next_stamp()
    t, Qs, Qd, Qdd, msgs = make_pair(chain, config.scenarios[scenario_name], stamp)
    send(io, scenario_name, msgs, stamp, f"plan-{scenario_name}")
    msg = result_for(io, f"plan-{scenario_name}")
    assert msg.status == ClosedChainDynamics.STATUS_OK, msg.status_message
    assert msg.scenario == scenario_name and msg.distribution_rule == "torque_qp"
    expected = inverse_dynamics(chain, Qs, Qd, Qdd, rule="torque_qp")
    for a, arm in enumerate(msg.arms):
        np.testing.assert_allclose(convert.effort_array(arm), expected.tau[a], rtol=1e-12, atol=1e-12)
        internal = np.array([[w.force.x, w.force.y, w.torque.z] for w in arm.wrench_internal])
        np.testing.assert_allclose(internal[:, :2], expected.internal[a][:, :2], atol=1e-12)
    np.testing.assert_allclose(msg.time_from_start, t, atol=1e-9)
    assert msg.max_closure_position_residual < 1e-9
    assert msg.feasible == expected.feasible


def test_per_sample_streams_are_stamped_from_plan_start(io):
    config, states = io[0], io[4]
    before = len(states)
    chain = build_chain(config.system_of("demo"))
    stamp = next_stamp()
    t, *_, msgs = make_pair(chain, config.scenarios["demo"], stamp, N=30)
    send(io, "demo", msgs, stamp, "plan-streams")
    result_for(io, "plan-streams")
    assert wait_until(lambda: len([s for s in states[before:] if s.header.stamp.sec >= stamp.sec]) >= 30)
    mine = [s for s in states[before:] if s.header.stamp.sec >= stamp.sec][:30]
    got = [s.header.stamp.sec - stamp.sec + s.header.stamp.nanosec * 1e-9 for s in mine]
    np.testing.assert_allclose(got, t, atol=1e-8)
    assert len(mine[0].effort) == 3


def corrupt(kind, msgs, chain):
    a0 = chain.arms[0].spec.name
    m = msgs[a0]
    if kind == "wrong joint names":
        m.joint_names = ["elbow", "wrist", "shoulder"][:len(m.joint_names)]
    elif kind == "NaN":
        m.points[5].positions[0] = math.nan
    elif kind == "non-monotonic time":
        m.points[7].time_from_start = m.points[6].time_from_start
    elif kind == "missing accelerations":
        m.points[3].accelerations = []
    elif kind == "different lengths":
        del m.points[-1]
    elif kind == "closure gap":
        for p in m.points:
            p.positions[0] += 0.01
    return msgs


REASONS = {
    "wrong joint names": "joint names",
    "NaN": "non-finite positions",
    "non-monotonic time": "not strictly increasing",
    "missing accelerations": "accelerations",
    "different lengths": "different times",
    "closure gap": "closure gap",
}


@pytest.mark.parametrize("kind", list(REASONS))
def test_bad_trajectories_are_rejected_with_their_reason(io, kind):
    config = io[0]
    chain = build_chain(config.system_of("demo"))
    stamp = next_stamp()
    *_, msgs = make_pair(chain, config.scenarios["demo"], stamp, N=20)
    send(io, "demo", corrupt(kind, msgs, chain), stamp, f"bad-{kind}")
    msg = result_for(io, f"bad-{kind}")
    assert msg.status == ClosedChainDynamics.STATUS_REJECTED
    assert REASONS[kind] in msg.status_message, msg.status_message


def test_unpaired_trajectory_expires_and_node_keeps_serving(io, dynamics_node):
    config = io[0]
    chain = build_chain(config.system_of("demo"))
    stamp = next_stamp()
    *_, msgs = make_pair(chain, config.scenarios["demo"], stamp, N=10)
    send(io, "demo", {"left": msgs["left"]}, stamp, "lonely")
    msg = result_for(io, "lonely", timeout=15)
    assert msg.status == ClosedChainDynamics.STATUS_REJECTED and "unpaired" in msg.status_message
    # still serving
    stamp = next_stamp()
    *_, msgs = make_pair(chain, config.scenarios["demo"], stamp, N=10)
    send(io, "demo", msgs, stamp, "after-bad")
    assert result_for(io, "after-bad").status == ClosedChainDynamics.STATUS_OK
    assert dynamics_node.proc.poll() is None


class Feed:
    """Plans into a dynamics node in namespace ``ns``: a summary and the
    trajectories of the demo's arms per plan, over real topics."""

    def __init__(self, ros_client, ns):
        self.client, self.config = ros_client, load_config(REPO / "config")
        self.chain = build_chain(self.config.system_of("demo"))
        self.pubs = {a.spec.name: ros_client.create_publisher(JointTrajectory, f"{ns}/{a.spec.name}/joint_trajectory",
                                                              LATCHED) for a in self.chain.arms}
        self.summary = ros_client.create_publisher(PlanSummary, f"{ns}/plan_summary", SUMMARY)
        assert wait_until(lambda: all(p.get_subscription_count() > 0 for p in self.pubs.values()), 20)

    def send(self, plan_id, n=40):
        *_, msgs = make_pair(self.chain, self.config.scenarios["demo"], next_stamp(), N=n)
        self.summary.publish(PlanSummary(plan_id=plan_id, scenario="demo", header=msgs["left"].header))
        for arm, m in msgs.items():
            self.pubs[arm].publish(m)

    def close(self):
        for p in [*self.pubs.values(), self.summary]:
            self.client.destroy_publisher(p)


def test_a_subscriber_that_takes_nothing_cuts_the_streams_short_with_a_warning(ros_client, tmp_path):
    """The streams keep every message until their subscribers have it; a
    keep-all subscriber that never takes any (a stuck process) fills DDS's
    queue, and after ``stream_timeout`` the rest of that plan's streams is
    dropped, said at warning level with the plan id and the count; the node
    serves on. In its own namespace, so no other dynamics node joins in."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from geometry_msgs.msg import WrenchStamped
    ns = "/coop_stuck"
    node = NodeProcess("coop_dynamics.node", tmp_path, "-p", "stream_timeout:=1.0", "-r", f"__ns:={ns}")
    stuck = rclpy.create_node("coop_test_stuck")     # never spun: takes nothing
    feed = None
    try:
        node.wait_for("ready:")
        stuck.create_subscription(WrenchStamped, f"{ns}/object/wrench", lambda m: None,
                                  QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL,
                                             reliability=ReliabilityPolicy.RELIABLE))
        feed = Feed(ros_client, ns)
        feed.send("plan-stuck", 20000)
        node.wait_for("plan plan-stuck: per-sample streams cut short", 120)
        line = next(l for l in node.output().splitlines() if "cut short" in l)
        assert line.startswith("[WARN]") and f"of {20000 * 5} messages not published" in line
        stuck.destroy_node()                 # gone: the next plan streams freely
        stuck = None
        feed.send("plan-after", 40)
        node.wait_for("plan plan-after: 40 samples", 30)
        assert node.output().count("cut short") == 1
        assert "plan plan-after: 40 samples" in node.output() and "200 stream messages" in node.output()
    finally:
        if stuck is not None:
            stuck.destroy_node()
        if feed is not None:
            feed.close()
        node.stop()


def test_a_plan_published_over_one_a_subscriber_has_not_acknowledged_names_it(ros_client, tmp_path):
    """The dynamics are latched (depth 1): publishing a plan's drops the
    last one from the publisher's history, which a subscriber that lost its
    fragments then never gets repaired (a burst lost whole plans so, with
    nobody told). A reliable subscriber that acknowledges nothing (the
    recorder, its process stopped: SIGSTOP) makes the next plan wait
    ``stream_timeout`` s, then be published with a warning naming the plan
    it may miss; the node serves on. Let run again, the recorder gets the
    plan still held, and the node's stop waits for that acknowledgment
    (no warning at the stop)."""
    import signal
    from coop_record.reading import decoded
    ns = "/coop_frozen"
    topic = f"{ns}/closed_chain_dynamics"
    node = NodeProcess("coop_dynamics.node", tmp_path, "-p", "stream_timeout:=1.0", "-p", "publish_streams:=false",
                       "-r", f"__ns:={ns}")
    rec = NodeProcess("coop_record.recorder", tmp_path, "-p", f"output_dir:={tmp_path}", "-p", "bag_name:=frozen",
                      "-p", f"include:=['{topic}']")
    feed = None
    try:
        node.wait_for("ready:")
        rec.wait_for(f"recording {topic} ")
        feed = Feed(ros_client, ns)
        rec.proc.send_signal(signal.SIGSTOP)
        feed.send("plan-a")
        node.wait_for("plan plan-a: ")
        feed.send("plan-b")
        node.wait_for("plan plan-b: ")
        warnings = [l for l in node.output().splitlines() if "not acknowledged" in l]
        assert len(warnings) == 1 and warnings[0].startswith("[WARN]"), node.output()
        assert (f"plan-a's messages on {topic} were not acknowledged by every reliable subscriber within 1 s; "
                "plan-b's are published over them") in warnings[0]
        rec.proc.send_signal(signal.SIGCONT)
        node.stop()
        log = node.log_path.read_text()
        assert "not acknowledged" not in log.split("plan plan-b: ")[1], log
    finally:
        rec.proc.send_signal(signal.SIGCONT)
        if feed is not None:
            feed.close()
        node.stop()
        rec.stop()
    assert "plan-b" in {m.plan_id for _, _, m in decoded(tmp_path / "frozen", {topic})}


def test_a_stop_in_the_middle_of_a_plans_streams_says_what_it_did_not_publish(ros_client, tmp_path):
    """SIGTERM (a service manager, a launch file's second stage) while a
    long plan streams: the node stops at once with status 0, and its log
    says how many of that plan's stream messages it did not publish (before,
    the streams ended there without a word). A subscriber that takes
    nothing holds the streams (``stream_timeout`` 60 s), so the stop comes
    in their middle however fast the machine (without it, 100,000 messages
    to no subscriber were out before the signal once, in CI)."""
    import signal
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from geometry_msgs.msg import WrenchStamped
    ns = "/coop_cut"
    node = NodeProcess("coop_dynamics.node", tmp_path, "-p", "stream_timeout:=60.0", "-r", f"__ns:={ns}")
    stuck = rclpy.create_node("coop_test_cut_stuck")     # never spun: takes nothing
    results = []
    sub = ros_client.create_subscription(ClosedChainDynamics, f"{ns}/closed_chain_dynamics",
                                         lambda m: results.append(m.plan_id), INPUT)
    feed = None
    try:
        node.wait_for("ready:")
        stuck.create_subscription(WrenchStamped, f"{ns}/object/wrench", lambda m: None,
                                  QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL,
                                             reliability=ReliabilityPolicy.RELIABLE))
        feed = Feed(ros_client, ns)
        feed.send("plan-long", 20000)
        assert wait_until(lambda: "plan-long" in results, 120)
        node.proc.send_signal(signal.SIGTERM)
        assert node.proc.wait(20) == 0, node.output()
        line = next(l for l in node.output().splitlines() if "cut short" in l)
        assert line.startswith("[WARN] ") and "plan plan-long: per-sample streams cut short at sample " in line
        assert line.endswith(f" of {20000 * 5} messages not published (the node was stopped)"), line
    finally:
        stuck.destroy_node()
        ros_client.destroy_subscription(sub)
        if feed is not None:
            feed.close()
        node.stop()


def test_a_singular_configuration_is_reported_failed_not_rejected(io):
    """Well-formed trajectories through a stretched arm: the dynamics cannot
    be computed there (STATUS_FAILED, naming arm and sample), which is not
    bad input (STATUS_REJECTED)."""
    config = io[0]
    chain = build_chain(config.system_of("seed_example1"))
    Q = np.array([[0.1, 0.5], [0.1, 0.2], [0.1, 0.0], [0.1, -0.1]])      # sample 2: stretched
    stamp = next_stamp()
    msgs = {}
    for am in chain.arms:
        m = JointTrajectory(joint_names=am.spec.joint_names)
        m.header.stamp = stamp
        for k, q in enumerate(Q):
            m.points.append(JointTrajectoryPoint(positions=q.tolist(), velocities=[0.0, 0.0],
                                                 accelerations=[0.0, 0.0],
                                                 time_from_start=convert.s_to_duration(0.1 * k)))
        msgs[am.spec.name] = m
    send(io, "seed_example1", msgs, stamp, "plan-singular")
    r = result_for(io, "plan-singular")
    assert r.status == ClosedChainDynamics.STATUS_FAILED and "sample 2: singular" in r.status_message


def test_a_bad_configuration_ends_the_node_with_the_reason_not_a_traceback(tmp_path):
    import shutil
    cfg = tmp_path / "config"
    shutil.copytree(REPO / "config", cfg)
    f = cfg / "systems" / "seed_example2.yaml"
    f.write_text(f.read_text().replace("velocity:", "velocty:", 1))
    node = NodeProcess("coop_dynamics.node", tmp_path, "-p", f"config_dir:={cfg}")
    assert node.proc.wait(60) == 2
    out = node.output()
    node.stop()
    assert "Traceback" not in out and "seed_example2.yaml" in out and "velocty" in out
