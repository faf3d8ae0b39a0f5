"""The planning node: requests in over a service or an action, plans out on
latched topics.

- service ``~/plan_transfer`` (coop_msgs/srv/PlanTransfer), introspected
  (contents), and action ``~/plan_transfer`` (coop_msgs/action/PlanTransfer:
  feedback per iteration; cancel returns the best plan so far, partial);
- on success, latched: ``<arm>/joint_trajectory`` (trajectory_msgs/
  JointTrajectory, both stamped with the plan's start instant: publish time
  + start_delay, when joint_trajectory_controller starts them),
  ``joint_trajectory`` (both arms in one), ``object_path``
  (nav_msgs/Path); after every request that was planned or rejected:
  ``plan_summary`` (coop_msgs/PlanSummary). Names relative to the node's
  namespace (``/coop``; ``coop_dynamics.names``), remapped by launch.
- in: the arms' measured joint states (``/joint_states``), for
  requests that start from the current state.
- One request at a time: one that arrives while another is being planned is
  answered at once with BUSY. Budgets bound every request's time.
"""
from __future__ import annotations

import collections
import dataclasses
import threading
import time
import traceback
import uuid

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import qos_profile_services_default
from rclpy.service_introspection import ServiceIntrospectionState
from nav_msgs.msg import Path
from rclpy.duration import Duration
from trajectory_msgs.msg import JointTrajectory

from coop_dynamics import delivery, names
from coop_dynamics.qos import LATCHED, SUMMARIES
from coop_dynamics.loading import load_config
from coop_dynamics.matching import Matching
from coop_dynamics.system import ConfigError
from coop_msgs.action import PlanTransfer as PlanTransferAction
from coop_msgs.msg import PlanError, PlanSummary
from coop_msgs.srv import PlanTransfer

from . import messages
from .planner import WARM_USED, Defaults, Planner, PlanningError, PlanRequest, WarmStart
from .joint_states import JointStates
from .start_state import StartTolerances, check_plan_start, measured_joints, start_pose
from coop_dynamics.node_main import run
from coop_dynamics.request_executor import RequestExecutor
from coop_dynamics.parameters import declare, parameter

START_DELAY_MAX = 60.0      # s
WARM_PLANS = 64             # successful plans kept for warm starts (PlanTransfer.warm_start), oldest dropped
SUBSCRIBERS_MATCHED = "trajectory subscribers matched"      # logged once every arm's trajectory publisher has
                                                            # matched a subscription (``coop_dynamics.matching``)


@dataclasses.dataclass(frozen=True)
class NodeParameters:
    """The planning node's own parameters (the planner's: ``Defaults``)."""
    config_dir: str = parameter("", "Configuration directory (empty: $COOP_CONFIG_DIR or the repository's config/)")
    frame_id: str = parameter("world", "Frame of the object path and the trajectories' headers")
    service_introspection: bool = parameter(True, "Publish the service's requests and responses (contents)")
    start_delay: float = parameter(0.3, "s from publishing a plan to its header.stamp (t = 0: when the "
                                   "trajectory controllers start it; both arms at one instant)", (0.0, START_DELAY_MAX))
    max_state_age: float = parameter(StartTolerances.max_age, "s: oldest joint state start_from_current accepts",
                                     (0.0, 3600.0))
    start_velocity_tolerance: float = parameter(StartTolerances.velocity, "rad/s: largest |velocity| taken as rest",
                                                (0.0, 100.0))
    start_closure_tolerance: float = parameter(StartTolerances.closure, "m / rad: largest gap between the arms' views "
                                               "of the object", (0.0, 1.0))
    delivery_timeout: float = parameter(5.0, "s: how long a plan's messages wait until every reliable subscriber "
                                        "has the previous plan's (then published over them, with a warning naming "
                                        "that plan: ``coop_dynamics.delivery``)", (0.0, 3600.0))


class PlannerNode(Node):
    def __init__(self):
        super().__init__(names.PLANNER_NODE, namespace=names.NAMESPACE)
        n = declare(self, NodeParameters)
        d = declare(self, Defaults)
        self.frame_id, self.start_delay = n.frame_id, n.start_delay
        self.start_tol = StartTolerances(max_age=n.max_state_age, velocity=n.start_velocity_tolerance,
                                         closure=n.start_closure_tolerance)
        try:
            self.config = load_config(n.config_dir or None)
        except ConfigError as e:
            raise SystemExit(f"configuration: {e}") from None
        if d.scenario not in self.config.scenarios:
            raise SystemExit(f"default_scenario {d.scenario!r} unknown; known: {', '.join(sorted(self.config.scenarios))}")
        self.planner = Planner(self.config, d)
        self.lock = threading.Lock()
        self.count = 0
        self.warm_plans: collections.OrderedDict[str, WarmStart] = collections.OrderedDict()
        arms = sorted({a.name for s in self.config.systems.values() for a in s.arms})
        self.traj_pubs = {a: self.create_publisher(JointTrajectory, names.local(names.trajectory(a)), LATCHED)
                          for a in arms}
        self.matching = Matching(lambda: {a: p.get_subscription_count() for a, p in self.traj_pubs.items()},
                                    f"{SUBSCRIBERS_MATCHED} on every arm's trajectory topic",
                                    "no trajectory subscriber matched on {} any more: plans published now reach "
                                    "no controller there")
        self.create_timer(0.2, lambda: self.matching.check(self.get_logger()))
        self.path_pub = self.create_publisher(Path, names.local(names.OBJECT_PATH), LATCHED)
        self.both_pub = self.create_publisher(JointTrajectory, names.local(names.BOTH_ARMS_TRAJECTORY), LATCHED)
        self.joint_states = JointStates(self, names.JOINT_STATES)
        self.summary_pub = self.create_publisher(PlanSummary, names.local(names.PLAN_SUMMARY), SUMMARIES)
        self.publishing = delivery.Publishing(self.get_logger(), n.delivery_timeout)
        group = ReentrantCallbackGroup()
        service = names.local(names.PLAN_SERVICE)
        self.srv = self.create_service(PlanTransfer, service, self.on_service, callback_group=group)
        if n.service_introspection:
            self.srv.configure_introspection(self.get_clock(), qos_profile_services_default,
                                             ServiceIntrospectionState.CONTENTS)
        self.action = ActionServer(self, PlanTransferAction, service, self.on_goal_execute,
                                   goal_callback=lambda _: GoalResponse.ACCEPT,
                                   cancel_callback=lambda _: CancelResponse.ACCEPT, callback_group=group)
        self.planner.prepare()
        self.get_logger().info(f"ready: service and action {self.resolve_service_name(service)}, default scenario "
                               f"{d.scenario}, scenarios {sorted(self.config.scenarios)}")

    def current_start(self, preq: PlanRequest):
        """The request with its start where the arms are; the measured joints."""
        name = preq.scenario or self.planner.defaults.scenario
        if name not in self.config.scenarios:
            return preq, None                       # the planner says UNKNOWN_SCENARIO
        chain = self.planner.chain(self.config.scenarios[name].system)
        q = measured_joints(chain, self.joint_states.snapshot(), self.start_tol)
        return dataclasses.replace(preq, start=None, start_pose=start_pose(chain, q, self.start_tol)), (chain, q)

    def publishers(self, arms=None):
        """The publishers of a plan of ``arms`` (default: of every arm)."""
        arms = self.traj_pubs if arms is None else arms
        return [self.summary_pub, self.both_pub, self.path_pub, *(self.traj_pubs[a] for a in arms)]

    def destroy_node(self):
        self.joint_states.close()
        super().destroy_node()

    # -- one request ---------------------------------------------------------------
    def serve(self, req, progress=None) -> dict:
        """Plan a service request / action goal; publish; return the response
        fields. Never raises."""
        if not self.lock.acquire(blocking=False):
            return {"success": False, "error_code": PlanError.BUSY,
                    "message": "busy: another request is being planned; policy: requests are not queued, "
                               "retry when it is answered"}
        try:
            return self._plan_locked(req, progress)
        finally:
            self.lock.release()

    def _plan_locked(self, req, progress) -> dict:
        log = self.get_logger()
        self.count += 1
        plan_id = f"plan-{self.count:05d}-{uuid.uuid4().hex[:8]}"
        stamp = self.get_clock().now().to_msg()
        preq = None
        try:
            preq = messages.plan_request(req)
            delay = self.start_delay if req.start_delay == -1.0 else req.start_delay
            if not 0.0 <= delay <= START_DELAY_MAX:
                raise PlanningError("BAD_START_DELAY", f"start_delay = {delay:g} s is out of range; accepted: "
                                    f"[0, {START_DELAY_MAX:g}] s, or -1 for the node's ({self.start_delay:g} s)")
            warm = self.warm_start(req.warm_start)
            measured = None
            if req.start_from_current:
                preq, measured = self.current_start(preq)
            log.info(f"{plan_id}: planning {preq.scenario or self.planner.defaults.scenario!r}"
                     f"{' from the current state' if measured else ''}"
                     f"{' warm from ' + req.warm_start if warm else ''}")
            plan = self.planner.plan(preq, self._progress(plan_id, progress), warm=warm)
            if measured:
                check_plan_start(measured[0], measured[1], [Q[0] for Q in plan.Q], self.start_tol)
        except (PlanningError, messages.RequestError) as e:
            return self._failed(plan_id, stamp, preq, e.code, str(e))
        except Exception as e:        # a bug: say so, keep serving
            log.error(f"{plan_id}: internal error\n{traceback.format_exc()}")
            return self._failed(plan_id, stamp, preq, "INTERNAL_ERROR", f"internal error: {type(e).__name__}: {e}")
        self.publishing.ready(plan_id, self.publishers(plan.arm_names))    # the other arms' are not published over
        # both arms start at one instant, in the future: when the controllers start them
        stamp = (self.get_clock().now() + Duration(seconds=delay)).to_msg()
        trajs = messages.trajectories(plan, stamp, self.frame_id)
        path = messages.object_path(plan, stamp, self.frame_id)
        line = messages.one_line(plan) + messages.warm_phrase(plan, req.warm_start)
        self.warm_plans[plan_id] = WarmStart.of(plan)
        while len(self.warm_plans) > WARM_PLANS:
            self.warm_plans.popitem(last=False)
        unheard = [self.traj_pubs[arm].topic_name for arm in plan.arm_names
                   if self.traj_pubs[arm].get_subscription_count() == 0]
        if unheard:
            line += messages.unheard(unheard)
        self.publishing.publish(plan_id, [
            (self.summary_pub, messages.summary(stamp, plan_id, preq, plan, "OK", line, self.frame_id,
                                                warm_start=req.warm_start)),
            *[(self.traj_pubs[arm], traj) for arm, traj in zip(plan.arm_names, trajs)],
            (self.both_pub, messages.combined(trajs)), (self.path_pub, path)])
        if plan.partial or unheard or plan.warm not in ("", WARM_USED):     # (rclpy fixes each call site's severity)
            log.warning(f"{plan_id}: {line}")
        else:
            log.info(f"{plan_id}: {line}")
        return {"success": True, "error_code": PlanError.OK, "message": line, "plan_id": plan_id,
                "partial": plan.partial, "transfer_time": plan.T, "criterion_value": plan.cost,
                "arm_names": list(plan.arm_names), "trajectories": trajs, "object_path": path,
                "bounds": messages.bounds(plan), "stats": messages.stats(plan),
                "clearance_min": float(plan.min_clearance), "closest_pair": [n for n in plan.closest_pair if n]}

    def warm_start(self, plan_id: str) -> WarmStart | None:
        """The kept plan a request's warm_start names (None for ""); raises
        PlanningError UNKNOWN_PLAN naming what is kept."""
        if not plan_id:
            return None
        if plan_id not in self.warm_plans:
            kept = list(self.warm_plans)
            raise PlanningError("UNKNOWN_PLAN", f"warm_start {plan_id[:80]!r} names no plan this node keeps (the last "
                                f"{WARM_PLANS} successful plans: {len(kept)} kept"
                                f"{', newest ' + kept[-1] if kept else ''}); accepted: a plan_id of this node's "
                                "responses, or \"\" for a cold search")
        return self.warm_plans[plan_id]

    def _failed(self, plan_id, stamp, preq, code, message) -> dict:
        self.get_logger().error(f"{plan_id}: {code}: {message}")
        scenario = preq.scenario if preq else ""
        self.publishing.ready(plan_id, [self.summary_pub])
        self.publishing.publish(plan_id, [(self.summary_pub, messages.summary(
            stamp, plan_id, preq or PlanRequest(scenario=scenario), None, code, message, self.frame_id))])
        return {"success": False, "error_code": messages.error_code(code), "message": message, "plan_id": plan_id}

    def _progress(self, plan_id, inner):
        """Log progress about once a second; forward to the action's feedback."""
        last = [time.monotonic()]

        def progress(p):
            now = time.monotonic()
            if now - last[0] > 1.0:
                last[0] = now
                self.get_logger().info(f"{plan_id}: iteration {p.iteration}, {p.evaluations} shapes, "
                                       f"best T {p.best_T:.4f} s, {p.elapsed:.1f} s")
            return inner(p) if inner is not None else True
        return progress

    # -- service and action ------------------------------------------------------
    def on_service(self, request, response):
        for k, v in self.serve(request).items():
            setattr(response, k, v)
        return response

    def on_goal_execute(self, goal_handle):
        def progress(p):
            fb = PlanTransferAction.Feedback(iteration=p.iteration, evaluations=p.evaluations,
                                             best_transfer_time=p.best_T, best_cost=p.best_cost,
                                             elapsed=p.elapsed)
            goal_handle.publish_feedback(fb)
            return not goal_handle.is_cancel_requested
        out = self.serve(goal_handle.request, progress)
        result = PlanTransferAction.Result()
        for k, v in out.items():
            setattr(result, k, v)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif out["success"]:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result


def main(args=None):
    run(PlannerNode, "coop_planner", args, executor_factory=lambda: RequestExecutor(num_threads=4),
        on_stop=lambda node: delivery.settle(node, node.publishers(), delivery.STOP_WAIT))


if __name__ == "__main__":
    main()
