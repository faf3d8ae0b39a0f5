"""Reliability under bad input, load and faults (issue 9): real nodes on a
private DDS domain, driven through rclpy."""
import math
import resource
from collections import Counter
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from rclpy.qos import QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from coop_dynamics import names
from coop_dynamics.qos import LATCHED, SUMMARIES as SUMMARY
from coop_dynamics.loading import load_config
from coop_msgs.msg import ClosedChainDynamics, PlanError, PlanSummary
from coop_msgs.srv import PlanTransfer
from conftest import REPO, NodeProcess, call, node_env, wait_until

CODES = {v for k, v in vars(PlanError).items() if k.isupper() and isinstance(v, int)}
CONFIG = load_config(REPO / "config")
FUZZ_EXAMPLES = 1000
OUTCOMES = Counter()          # error codes the fuzzing reached (checked after it)


@pytest.fixture(scope="module")
def planner(tmp_path_factory):
    proc = NodeProcess("coop_planner.node", tmp_path_factory.mktemp("rel"))
    proc.wait_for("ready:")
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def client(ros_client, planner):
    c = ros_client.create_client(PlanTransfer, names.PLAN_SERVICE)
    assert c.wait_for_service(timeout_sec=20)
    return c


def check_plan(resp):
    """A successful response: trajectories within their arms' limits."""
    system = CONFIG.system_of(_scenario_of(resp))
    for arm, traj in zip(resp.arm_names, resp.trajectories):
        spec = system.arm(arm)
        qd = np.array([p.velocities for p in traj.points])
        q = np.array([p.positions for p in traj.points])
        assert np.all(np.isfinite(q)) and np.all(np.abs(qd) <= spec.limits("velocity") * (1 + 1e-9))
        assert np.all(q >= spec.limits("lower") - 1e-9) and np.all(q <= spec.limits("upper") + 1e-9)
    assert math.isfinite(resp.transfer_time) and resp.transfer_time > 0


def _scenario_of(resp):
    return resp.message.split(" ", 1)[0]


finite = st.floats(-2.0, 2.0, allow_nan=False)
hostile = st.one_of(finite, st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, 5e-324]))
scenario_names = st.one_of(st.sampled_from(sorted(CONFIG.scenarios) + ["", "x" * 5000, "démo", "demo\x00", "../etc"]),
                           st.text(max_size=80))


def _pose(draw, pose, x, y):
    pose.position.x, pose.position.y = x + draw(st.floats(-0.3, 0.3)), y + draw(st.floats(-0.3, 0.3))
    yaw = draw(st.floats(-1.0, 1.0))
    pose.orientation.z, pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)


CORRUPT = ["scenario", "criterion", "mu", "alpha", "mode", "knots", "knot_spacing", "max_iterations", "max_seconds",
           "sample_period", "position", "z", "quaternion", "same_pose"]


@st.composite
def requests(draw):
    """Mostly plausible requests (random scenario, criterion, weights, random
    poses around the presets' workspaces), with 0-2 fields made hostile."""
    r = PlanTransfer.Request()
    r.scenario = draw(st.sampled_from(sorted(CONFIG.scenarios) + [""]))
    r.criterion = draw(st.integers(0, 3))
    r.mu = draw(st.one_of(st.just(0.0), st.floats(0.05, 0.95)))
    r.alpha = draw(st.one_of(st.just(-1.0), st.floats(0.0, 1.0)))
    r.mode = draw(st.integers(0, 2))
    r.knots = draw(st.one_of(st.just(0), st.integers(1, 5)))
    r.knot_spacing = draw(st.sampled_from(["", "uniform", "cosine"]))
    r.max_iterations = draw(st.integers(1, 3))         # small budgets keep a thousand requests fast
    r.max_seconds = draw(st.floats(0.2, 2.0))
    r.seed = draw(st.integers(0, 2 ** 32 - 1))
    r.sample_period = draw(st.one_of(st.just(0.0), st.floats(2e-3, 0.05)))
    if draw(st.booleans()):
        r.use_custom_poses = True
        x, y = {"demo": (0.05, 0.45), "seed_example2": (-0.04, -0.11), "seed_example3": (0.4, 0.55)}.get(
            r.scenario, (0.5, 0.45))
        _pose(draw, r.start, x, y)
        _pose(draw, r.goal, x, y)
    for field in draw(st.lists(st.sampled_from(CORRUPT), max_size=2, unique=True)):
        bad = draw(hostile)
        if field == "scenario":
            r.scenario = draw(scenario_names)
        elif field in ("criterion", "mode"):
            setattr(r, field, draw(st.integers(4, 255)))
        elif field in ("mu", "alpha", "max_seconds", "sample_period"):
            setattr(r, field, draw(st.one_of(hostile, st.floats(-10, 10))))
        elif field == "knots":
            r.knots = draw(st.integers(13, 2 ** 32 - 1))
        elif field == "knot_spacing":
            r.knot_spacing = draw(scenario_names.filter(lambda n: n not in ("", "uniform", "cosine")))
        elif field == "max_iterations":
            r.max_iterations = draw(st.integers(100001, 2 ** 32 - 1))
        else:
            r.use_custom_poses = True
            p = draw(st.sampled_from([r.start, r.goal]))
            if field == "position":
                p.position.x = bad
            elif field == "z":
                p.position.z = draw(st.floats(0.01, 1.0))
            elif field == "quaternion":
                p.orientation.x, p.orientation.w = draw(hostile), draw(hostile)
            else:
                r.goal = r.start
    return r


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(req=requests())
def test_fuzz_every_answer_is_a_valid_plan_or_a_specific_error(client, req):
    budget = req.max_seconds if 0 < req.max_seconds <= 600 and math.isfinite(req.max_seconds) else 10.0
    t0 = time.monotonic()
    resp = call(client, req, timeout=budget + 30)
    assert time.monotonic() - t0 < budget + 30
    assert resp.error_code in CODES and resp.error_code != PlanError.INTERNAL_ERROR, resp.message
    assert resp.message and len(resp.message) < 2000
    OUTCOMES[resp.error_code] += 1
    if resp.success:
        assert resp.error_code == PlanError.OK
        check_plan(resp)
    else:
        assert resp.error_code != PlanError.OK and not resp.trajectories


def test_after_the_fuzzing_a_valid_request_still_succeeds(client, planner):
    # the fuzzing reached the planner and many distinct rejections, not one wall
    print("fuzz outcomes by error code:", dict(sorted(OUTCOMES.items())))
    assert sum(OUTCOMES.values()) >= FUZZ_EXAMPLES
    assert OUTCOMES[PlanError.OK] >= 20 and len(OUTCOMES) >= 8
    assert planner.proc.poll() is None
    assert call(client, PlanTransfer.Request()).success


def test_a_plan_nobody_subscribes_to_says_so(ros_client, tmp_path):
    """A planner in a namespace where nothing subscribes to its arms'
    trajectory topics: the answer and the log say that no controller
    executes the plan and which topics (trajectories are taken volatile, so
    it is lost to a controller that matches later); once a subscriber has
    matched them, plans say nothing of it."""
    from coop_dynamics.qos import COMMAND
    from coop_planner.messages import NO_SUBSCRIBER
    proc = NodeProcess("coop_planner.node", tmp_path, "-r", "__ns:=/lonely")
    c = ros_client.create_client(PlanTransfer, names.moved(names.PLAN_SERVICE, "/lonely"))
    subs = []
    try:
        proc.wait_for("ready:")
        assert c.wait_for_service(timeout_sec=20)
        resp = call(c, PlanTransfer.Request(scenario="seed_example2"), server=proc)
        topics = [names.moved(names.trajectory(a), "/lonely") for a in resp.arm_names]
        assert resp.success and f"{NO_SUBSCRIBER} {', '.join(topics)} when published" in resp.message
        assert wait_until(lambda: "[WARN]" in proc.output() and NO_SUBSCRIBER in proc.output(), 10)
        subs = [ros_client.create_subscription(JointTrajectory, t, lambda m: None, COMMAND) for t in topics]
        heard = lambda: NO_SUBSCRIBER not in call(c, PlanTransfer.Request(scenario="seed_example2"),
                                                  server=proc).message
        assert wait_until(heard, 30, period=0.5)
    finally:
        for sub in subs:
            ros_client.destroy_subscription(sub)
        ros_client.destroy_client(c)
        proc.stop()


def test_eight_concurrent_clients_get_their_own_answers(ros_client, client):
    """8 clients at once: each gets its own plan or BUSY (the documented
    policy), never another client's plan; the latched outputs are those of
    the last completed plan."""
    scen = ["seed_example1", "seed_example2", "demo", "seed_example3"] * 2
    clients = [ros_client.create_client(PlanTransfer, names.PLAN_SERVICE) for _ in scen]
    for c in clients:
        assert c.wait_for_service(timeout_sec=10)
    futures = [c.call_async(PlanTransfer.Request(scenario=s, seed=i)) for i, (c, s) in enumerate(zip(clients, scen))]
    assert wait_until(lambda: all(f.done() for f in futures), 60)
    done = []
    for s, f in zip(scen, futures):
        r = f.result()
        assert r.success or r.error_code == PlanError.BUSY, r.message
        if r.success:
            assert _scenario_of(r) == s                     # its own request's plan
            assert r.arm_names == CONFIG.system_of(s).arm_names
            done.append(r)
    assert done, "no request was planned"
    assert len({r.plan_id for r in done}) == len(done)
    last = max(done, key=lambda r: (r.trajectories[0].header.stamp.sec, r.trajectories[0].header.stamp.nanosec))
    got = []
    ros_client.create_subscription(PlanSummary, "/coop/plan_summary", got.append, SUMMARY)
    trajs = []
    ros_client.create_subscription(JointTrajectory, f"/coop/{last.arm_names[0]}/joint_trajectory", trajs.append, LATCHED)
    key = lambda st: (st.sec, st.nanosec)                            # noqa: E731
    stamp = key(last.trajectories[0].header.stamp)
    assert wait_until(lambda: any(key(m.header.stamp) == stamp for m in trajs), 10)
    assert wait_until(lambda: any(m.plan_id == last.plan_id and m.success for m in got), 10)
    # of this test's plans, the planner's latched trajectory is the last one only (other
    # latched publishers on these topics, from earlier tests, carry other stamps)
    ours = {key(r.trajectories[0].header.stamp) for r in done}
    assert {key(m.header.stamp) for m in trajs} & ours == {stamp}


def test_same_request_same_seed_bitwise_identical_through_the_node(client):
    a = call(client, PlanTransfer.Request(scenario="seed_example2", seed=7))
    b = call(client, PlanTransfer.Request(scenario="seed_example2", seed=7))
    for ta, tb in zip(a.trajectories, b.trajectories):
        assert [p.positions.tobytes() for p in ta.points] == [p.positions.tobytes() for p in tb.points]
        assert [p.accelerations.tobytes() for p in ta.points] == [p.accelerations.tobytes() for p in tb.points]


# -- the dynamics node under hostile trajectories ---------------------------------

def rss_mb(pid):
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024


@st.composite
def hostile_trajectories(draw):
    arm = draw(st.sampled_from(["left", "right", "arm1", "arm2"]))
    names = draw(st.one_of(st.just([f"{arm}_joint{i}" for i in (1, 2, 3)]),
                           st.lists(st.text(max_size=12), max_size=4)))
    n_pts = draw(st.integers(0, 6))
    pts = []
    for k in range(n_pts):
        width = draw(st.integers(0, 4))
        vals = lambda: [draw(st.one_of(st.floats(-3, 3), st.sampled_from([math.nan, math.inf, 1e300])))
                        for _ in range(width)]
        p = JointTrajectoryPoint(positions=vals(), velocities=vals(), accelerations=vals())
        p.time_from_start.sec = draw(st.integers(0, 3))
        pts.append(p)
    m = JointTrajectory(joint_names=names, points=pts)
    m.header.stamp.sec = draw(st.integers(1, 2 ** 31 - 1))
    return arm, m


@pytest.fixture(scope="module")
def dynamics(tmp_path_factory):
    proc = NodeProcess("coop_dynamics.node", tmp_path_factory.mktemp("dynrel"), "-p", "pairing_timeout:=0.5",
                       "-p", "publish_streams:=false")
    proc.wait_for("ready:")
    yield proc
    proc.stop()


def test_hostile_trajectories_are_rejected_and_memory_stays_bounded(ros_client, dynamics):
    pubs = {a: ros_client.create_publisher(JointTrajectory, f"/coop/{a}/joint_trajectory", LATCHED)
            for a in ("left", "right", "arm1", "arm2")}
    out = []
    ros_client.create_subscription(ClosedChainDynamics, "/coop/closed_chain_dynamics", out.append,
                                   QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    assert wait_until(lambda: all(p.get_subscription_count() for p in pubs.values()), 20)
    rng_msgs = []

    @settings(max_examples=300, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(item=hostile_trajectories())
    def collect(item):
        rng_msgs.append(item)
    collect()
    time.sleep(1.0)
    rss0 = rss_mb(dynamics.proc.pid)
    for arm, m in rng_msgs:
        pubs[arm].publish(m)
        time.sleep(0.002)
    # a flood of unpaired but well-formed trajectories: the pairing buffer is bounded
    for k in range(2000):
        m = JointTrajectory(joint_names=["left_joint1", "left_joint2", "left_joint3"],
                            points=[JointTrajectoryPoint(positions=[0.0] * 3, velocities=[0.0] * 3,
                                                         accelerations=[0.0] * 3)])
        m.header.stamp.sec = 10 ** 6 + k
        pubs["left"].publish(m)
    assert wait_until(lambda: len(out) >= 50, 30)
    time.sleep(2.0)
    assert dynamics.proc.poll() is None, dynamics.output()[-2000:]
    assert all(m.status != ClosedChainDynamics.STATUS_OK or math.isfinite(m.max_abs_effort_ratio) for m in out)
    rejected = [m for m in out if m.status == ClosedChainDynamics.STATUS_REJECTED]
    assert rejected and all(m.status_message for m in rejected)
    growth = rss_mb(dynamics.proc.pid) - rss0
    assert growth < 20, f"resident memory grew by {growth:.1f} MB"
    assert "Traceback" not in dynamics.output()


# -- faults ---------------------------------------------------------------------

def test_killed_dynamics_node_restarts_and_picks_up_the_latched_plan(ros_client, client, tmp_path):
    first = NodeProcess("coop_dynamics.node", tmp_path)
    first.wait_for("ready:")
    resp = call(client, PlanTransfer.Request(scenario="seed_example1", seed=11))
    assert resp.success
    first.wait_for(resp.plan_id, 20)
    first.proc.send_signal(signal.SIGKILL)
    first.proc.wait()
    second = NodeProcess("coop_dynamics.node", tmp_path / "..")
    try:
        second.wait_for("ready:")
        # the restarted node computes the latched plan within moments of starting, maybe before
        # it has discovered this client (a volatile subscriber would miss it, and the latched
        # slot may hold another latched pair's result): its log line is the evidence
        second.wait_for(f"plan {resp.plan_id}: ", 30)
    finally:
        second.stop()


def test_recorder_write_error_exits_nonzero_and_the_others_keep_working(tmp_path, client):
    """A recording medium that fills up (a 64 KiB file-size limit here): the
    recorder says so and exits 1; planning goes on."""
    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))
    log = open(tmp_path / "recorder.log", "w")
    rec = subprocess.Popen([sys.executable, "-m", "coop_record.recorder", "--ros-args", "-p",
                            f"output_dir:={tmp_path}", "-p", "bag_name:=full", "-p", "flush_period:=0.1"],
                           env=node_env(), stdout=log, stderr=subprocess.STDOUT, preexec_fn=limit)
    try:
        for i in range(40):            # the plans' messages fill the file
            call(client, PlanTransfer.Request(scenario="seed_example2", seed=i, max_iterations=2))
            if rec.poll() is not None:
                break
        assert rec.wait(30) == 1
    finally:
        if rec.poll() is None:
            rec.kill()
        log.close()
    text = (tmp_path / "recorder.log").read_text()
    assert "failed" in text and "File too large" in text
    assert call(client, PlanTransfer.Request(scenario="seed_example1")).success

