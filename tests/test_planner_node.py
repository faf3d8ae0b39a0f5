"""The planning node and the whole pipeline as real processes on a private
DDS domain: the service for every preset and criterion, the dynamics node's
answer for the same plan id, bad input, introspection, the action's feedback
and cancel, and the busy policy."""
import math
import threading

import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import Pose
from nav_msgs.msg import Path
from rclpy.action import ActionClient
from trajectory_msgs.msg import JointTrajectory

from coop_dynamics import names
from coop_bringup import actions
from coop_dynamics import convert
from coop_dynamics.closure import closure_residual
from coop_dynamics.model import arm_terms, build_chain
from coop_dynamics.qos import INPUT, LATCHED, SUMMARIES as SUMMARY
from coop_dynamics.loading import load_config
from coop_msgs.action import PlanTransfer as PlanTransferAction
from coop_msgs.msg import ClosedChainDynamics, PlanError, PlanSummary
from coop_msgs.srv import PlanTransfer
from conftest import REPO, NodeProcess, call, planner_and_dynamics, wait_until

R = PlanTransfer.Request


@pytest.fixture(scope="module")
def nodes(tmp_path_factory):
    with planner_and_dynamics(tmp_path_factory.mktemp("pipeline")) as nodes:
        yield nodes


class Collector:
    """Messages of one topic, collected by the client node."""

    def __init__(self, node, msg_type, topic, qos):
        self.msgs, self.lock = [], threading.Lock()
        self.sub = node.create_subscription(msg_type, topic, self._on, qos)

    def _on(self, m):
        with self.lock:
            self.msgs.append(m)

    def find(self, pred):
        with self.lock:
            return [m for m in self.msgs if pred(m)]


@pytest.fixture(scope="module")
def pipe(ros_client, nodes):
    client = ros_client.create_client(PlanTransfer, names.PLAN_SERVICE)
    assert client.wait_for_service(timeout_sec=20)
    dyn = Collector(ros_client, ClosedChainDynamics, "/coop/closed_chain_dynamics", INPUT)   # keeps every one
    summaries = Collector(ros_client, PlanSummary, "/coop/plan_summary", SUMMARY)
    return client, dyn, summaries


def same_stamp(a, b):
    return convert.stamp_key(a) == convert.stamp_key(b)


# every preset system with every criterion (and each preset scenario's defaults)
CASES = [(s, c) for s in ("demo", "seed_example1", "seed_example2", "seed_example3")
         for c in (0, R.CRITERION_TIME_TORQUE, R.CRITERION_TIME_TORQUE_POWER)]
CASES += [("vertical_3r_time_torque", 0), ("seed_example1_dynamic", 0)]
# the spatial presets (URDF arms): their defaults, and the power criterion on the UR5 pair
CASES += [("ur5_box_lift_turn", 0), ("ur5_box_lift_turn", R.CRITERION_TIME_TORQUE_POWER),
          ("baxter_box_transfer", 0), ("ur5_over_barrier", 0)]


def test_the_summary_names_the_closest_pair(pipe, nodes):
    """PlanSummary carries the clearance asked, the closest pair and when."""
    client, _, summaries = pipe
    resp = call(client, R(scenario="ur5_over_barrier"))
    assert resp.success, resp.message
    assert wait_until(lambda: summaries.find(lambda m: m.plan_id == resp.plan_id), 10)
    msg = summaries.find(lambda m: m.plan_id == resp.plan_id)[0]
    assert msg.clearance == 0.005 and msg.clearance <= msg.clearance_min < 0.05
    assert len(msg.closest_pair) == 2 and 0.0 <= msg.closest_time <= msg.transfer_time
    assert "closest: " in resp.message


@pytest.mark.parametrize("scenario,criterion", CASES)
def test_every_preset_end_to_end(pipe, nodes, scenario, criterion):
    client, dyn, summaries = pipe
    resp = call(client, R(scenario=scenario, criterion=criterion))
    assert resp.success and resp.error_code == PlanError.OK, resp.message
    config = load_config(REPO / "config")
    system = config.system_of(scenario)
    chain = build_chain(system)
    assert list(resp.arm_names) == system.arm_names
    stamp = resp.trajectories[0].header.stamp
    arrays = []
    for am, traj in zip(chain.arms, resp.trajectories):
        assert same_stamp(traj.header.stamp, stamp)
        t, Q, Qd, Qdd = convert.trajectory_arrays(traj, am.spec.joint_names)
        assert np.all(np.diff(t) > 0) and t[0] == 0.0
        assert abs(t[-1] - resp.transfer_time) < 1e-9
        spec, tol = am.spec, 1e-9
        assert np.all(np.abs(Qd) <= spec.limits("velocity") * (1 + tol))
        assert np.all(np.abs(Qdd) <= spec.limits("acceleration") * (1 + tol))
        assert np.all(Q >= spec.limits("lower") - tol) and np.all(Q <= spec.limits("upper") + tol)
        arrays.append((t, Q, Qd, Qdd))
    pos, rot = closure_residual(chain, [arm_terms(am, a[1], dynamics=False).pose for am, a in zip(chain.arms, arrays)])
    assert pos.max() < 1e-9 and rot.max() < 1e-9
    # the path is the object's pose at the same instants: a rigid grasp's tool says so
    assert len(resp.object_path.poses) == len(arrays[0][0])
    ref = chain.ref
    T_ref = arm_terms(chain.arms[ref], arrays[ref][1], dynamics=False).pose
    X = T_ref @ np.linalg.inv(chain.grasp_offsets[ref])
    for k in (0, len(X) // 2, len(X) - 1) if system.grasps[ref].type == "rigid" else ():
        p = resp.object_path.poses[k].pose
        np.testing.assert_allclose([p.position.x, p.position.y, p.position.z], X[k, :3, 3], atol=1e-9)
        if system.object_rotates:
            q = p.orientation
            R_msg = pin.Quaternion(q.w, q.x, q.y, q.z).toRotationMatrix()
            np.testing.assert_allclose(R_msg, X[k, :3, :3], atol=1e-9)
    # the dynamics node's answer for this plan id
    assert wait_until(lambda: dyn.find(lambda m: m.plan_id == resp.plan_id), 30), "no dynamics for the plan"
    d = dyn.find(lambda m: m.plan_id == resp.plan_id)[0]
    assert d.status == ClosedChainDynamics.STATUS_OK, d.status_message
    assert same_stamp(d.header.stamp, stamp) and d.scenario == scenario
    assert len(d.time_from_start) == len(arrays[0][0])
    if config.scenarios[scenario].plan.mode == "dynamic":
        assert d.feasible and d.max_abs_effort_ratio <= 1 + 1e-9
    # the summary agrees with the response
    assert wait_until(lambda: summaries.find(lambda m: m.plan_id == resp.plan_id), 10)
    s = summaries.find(lambda m: m.plan_id == resp.plan_id)
    assert s[0].success and s[0].transfer_time == resp.transfer_time
    assert same_stamp(s[0].header.stamp, stamp)
    # the rule under which its limits hold: the torque-bound seed example squeezes
    assert s[0].distribution_rule == ("torque_qp" if scenario == "seed_example1_dynamic" else "torque_optimal")
    # ... which the dynamics node's torque_qp honours: no warning about it
    assert f"plan {resp.plan_id} keeps its torque limits" not in nodes[1].output()


def test_latched_outputs_reach_a_late_subscriber(ros_client, pipe):
    client, _, _ = pipe
    resp = call(client, R(scenario="seed_example1"))
    assert resp.success
    late = [Collector(ros_client, JointTrajectory, f"/coop/{a}/joint_trajectory", LATCHED) for a in resp.arm_names]
    path = Collector(ros_client, Path, "/coop/object_path", LATCHED)
    stamp = resp.trajectories[0].header.stamp
    for c, sent in zip(late, resp.trajectories):
        assert wait_until(lambda: c.find(lambda m: same_stamp(m.header.stamp, stamp)), 10)
        got = c.find(lambda m: same_stamp(m.header.stamp, stamp))[0]
        assert got.joint_names == sent.joint_names and len(got.points) == len(sent.points)
        assert got.points[-1].positions.tolist() == sent.points[-1].positions.tolist()
    assert wait_until(lambda: path.find(lambda m: same_stamp(m.header.stamp, stamp)), 10)


def _pose(x, y, yaw=0.0, z=0.0, qx=0.0, qw=None):
    p = Pose()
    p.position.x, p.position.y, p.position.z = float(x), float(y), float(z)
    p.orientation.x = qx
    p.orientation.z = math.sin(yaw / 2)
    p.orientation.w = math.cos(yaw / 2) if qw is None else qw
    return p


def _custom(start, goal, **kw):
    return R(scenario="demo", use_custom_poses=True, start=start, goal=goal, **kw)


BAD = [
    (R(scenario="no_such_scenario"), PlanError.UNKNOWN_SCENARIO),
    (R(scenario="x" * 10000), PlanError.UNKNOWN_SCENARIO),
    (_custom(_pose(math.nan, 0.4), _pose(0.1, 0.5)), PlanError.NON_FINITE),
    (_custom(_pose(0.0, 0.4), _pose(math.inf, 0.5)), PlanError.NON_FINITE),
    (_custom(_pose(0.0, 0.4, qw=0.0), _pose(0.1, 0.5)), PlanError.BAD_QUATERNION),
    (_custom(_pose(0.0, 0.4, qw=1.5), _pose(0.1, 0.5)), PlanError.BAD_QUATERNION),
    (_custom(_pose(0.0, 0.4, z=0.2), _pose(0.1, 0.5)), PlanError.NOT_PLANAR),
    (_custom(_pose(0.0, 0.4, qx=0.6, qw=0.8), _pose(0.1, 0.5)), PlanError.NOT_PLANAR),
    (_custom(_pose(0.0, 0.4), _pose(0.0, 2.0)), PlanError.UNREACHABLE),
    (_custom(_pose(-0.3, -0.3), _pose(0.1, 0.5)), PlanError.JOINT_LIMIT),
    (_custom(_pose(0.0, 0.4, 0.1), _pose(0.0, 0.4, 0.1)), PlanError.START_EQUALS_GOAL),
    (R(criterion=R.CRITERION_TIME_TORQUE, mu=1.5), PlanError.BAD_CRITERION),
    (R(criterion=R.CRITERION_TIME_TORQUE_POWER, alpha=2.0), PlanError.BAD_CRITERION),
    (R(criterion=42), PlanError.BAD_CRITERION),
    (R(mode=9), PlanError.BAD_MODE),
    (R(knots=13), PlanError.BAD_KNOTS),
    (R(knot_spacing="chebyshev"), PlanError.BAD_KNOTS),
    (R(max_iterations=1000000), PlanError.BAD_BUDGET),
    (R(max_seconds=-1.0), PlanError.BAD_BUDGET),
    (R(max_seconds=601.0), PlanError.BAD_BUDGET),
    (R(sample_period=5.0), PlanError.BAD_SAMPLE_PERIOD),
    (R(sample_period=1e-6), PlanError.BAD_SAMPLE_PERIOD),
    (R(sample_period=0.9), PlanError.SAMPLE_PERIOD_TOO_LONG),
    # a spatial system: any orientation is fine, but out of reach is out of reach
    (R(scenario="ur5_box_lift_turn", use_custom_poses=True, start=_pose(0.0, -0.05, z=0.35),
       goal=_pose(0.0, 0.0, z=1.6)), PlanError.UNREACHABLE),
    # the box pressed into the UR5 pair's table at the start
    (R(scenario="ur5_box_lift_turn", use_custom_poses=True, start=_pose(0.0, -0.05, z=0.08),
       goal=_pose(0.0, 0.0, z=0.4)), PlanError.IN_COLLISION),
    (R(clearance=-0.01), PlanError.BAD_CLEARANCE),
    (R(clearance=5.0), PlanError.BAD_CLEARANCE),
]


def test_bad_requests_get_specific_codes_and_the_node_keeps_serving(pipe, nodes):
    client, _, summaries = pipe
    for req, code in BAD:
        resp = call(client, req)
        assert not resp.success and resp.error_code == code, (code, resp.error_code, resp.message)
        assert len(resp.message) > 20 and len(resp.message) < 1000
        assert wait_until(lambda: summaries.find(lambda m: m.plan_id == resp.plan_id), 10)
    assert nodes[0].proc.poll() is None
    ok = call(client, R())
    assert ok.success, ok.message


def test_a_warm_start_replans_from_an_earlier_plan_id(pipe, nodes):
    """warm_start names an earlier response's plan_id: the search starts
    from that plan (a repeated request converges within the stall window);
    the response and the summary say so. An id the node does not keep is
    UNKNOWN_PLAN, and the node keeps serving."""
    client, _, summaries = pipe
    first = call(client, R(scenario="demo"))
    assert first.success, first.message
    again = call(client, R(scenario="demo", warm_start=first.plan_id))
    assert again.success, again.message
    assert f"warm from {first.plan_id}" in again.message
    assert again.stats.iterations < first.stats.iterations
    assert abs(again.transfer_time / first.transfer_time - 1.0) < 1e-5
    assert wait_until(lambda: summaries.find(lambda m: m.plan_id == again.plan_id), 10)
    assert summaries.find(lambda m: m.plan_id == again.plan_id)[0].warm_start == first.plan_id
    other = call(client, R(scenario="ur5_box_lift_turn", warm_start=first.plan_id))
    assert other.error_code == PlanError.UNKNOWN_PLAN and "same system" in other.message, other.message
    unknown = call(client, R(scenario="demo", warm_start="plan-99999-deadbeef"))
    assert unknown.error_code == PlanError.UNKNOWN_PLAN and "names no plan" in unknown.message, unknown.message
    assert nodes[0].proc.poll() is None
    assert call(client, R()).success


def test_static_overload_code(tmp_path, ros_client):
    """A heavy object: a planner on its own configuration rejects the start."""
    import shutil
    cfg = tmp_path / "config"
    shutil.copytree(REPO / "config", cfg)
    f = cfg / "systems" / "vertical_3r.yaml"
    f.write_text(f.read_text().replace("    mass: 2.0\n", "    mass: 60.0\n"))
    proc = NodeProcess("coop_planner.node", tmp_path, "-r", "__ns:=/heavy", "-p", f"config_dir:={cfg}")
    try:
        proc.wait_for("ready:")
        client = ros_client.create_client(PlanTransfer, names.moved(names.PLAN_SERVICE, "/heavy"))
        assert client.wait_for_service(timeout_sec=20)
        resp = call(client, R())
        assert resp.error_code == PlanError.STATIC_OVERLOAD, resp.message
        assert "N.m" in resp.message
    finally:
        proc.stop()


def test_service_introspection_publishes_request_and_response(ros_client, pipe):
    client, _, _ = pipe
    events = Collector(ros_client, PlanTransfer.Event, f"{names.PLAN_SERVICE}/_service_event", 100)
    assert wait_until(lambda: events.sub.get_publisher_count() > 0, 10)
    resp = call(client, R(scenario="seed_example2"))
    assert wait_until(lambda: len(events.find(lambda e: e.response and e.response[0].plan_id == resp.plan_id)) > 0, 10)
    assert events.find(lambda e: e.request and e.request[0].scenario == "seed_example2")


def test_action_feedback_cancel_and_busy(ros_client, pipe):
    client, _, _ = pipe
    action = ActionClient(ros_client, PlanTransferAction, names.PLAN_SERVICE)
    assert action.wait_for_server(timeout_sec=20)
    feedback = []
    goal = PlanTransferAction.Goal(scenario="seed_example3", max_iterations=100000, max_seconds=60.0)
    send = actions.send_goal(ros_client, action, goal, lambda f: feedback.append(f.feedback))
    assert wait_until(send.done, 20)
    handle = send.result()
    assert handle.accepted
    assert wait_until(lambda: len(feedback) >= 2, 20), "no feedback"
    # while it plans, a service request is answered at once: busy
    busy = call(client, R(scenario="seed_example1"), timeout=5.0)
    assert busy.error_code == PlanError.BUSY and "busy" in busy.message
    cancel = actions.cancel(ros_client, handle)
    assert wait_until(cancel.done, 10)
    res = actions.get_result(ros_client, handle)
    assert wait_until(res.done, 30)
    result = res.result().result
    assert result.success and result.partial and result.stats.stop_reason == "cancelled"
    assert math.isfinite(feedback[-1].best_transfer_time)
    assert [f.iteration for f in feedback] == sorted(f.iteration for f in feedback)
    # and the node serves again
    assert call(client, R(scenario="seed_example1")).success
