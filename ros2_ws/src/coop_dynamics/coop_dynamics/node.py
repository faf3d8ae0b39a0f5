"""The dynamics node: closed-chain torques and contact forces of each plan.

Subscribes (latched) to ``<arm>/joint_trajectory`` for the arms of every
configured system and to ``plan_summary`` (names relative to the node's
namespace, ``/coop``: ``coop_dynamics.names``); pairs the two trajectories of
a plan by their header stamp (the plan's start time, identical for both arms),
takes the plan id and scenario from the summary with that stamp, checks them,
computes the closed-chain inverse dynamics and publishes
``closed_chain_dynamics`` (latched) and per-sample streams:
``<arm>/joint_states`` (JointState with effort), ``<arm>/grasp_wrench``
and ``object/wrench`` (WrenchStamped), stamped at plan start + t.
Bad input is published with STATUS_REJECTED and its reason; the node goes on.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rclpy._rclpy_pybind11 import RCLError
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory

from coop_msgs.msg import ClosedChainDynamics, PlanSummary

from . import convert, delivery, names
from .closed_chain import inverse_dynamics
from .kinematics import SingularError
from .load_distribution import RULES
from .model import build_chain
from .pairing import Pairing
from .qos import INPUT, LATCHED, STREAM
from .loading import load_config
from .node_main import run
from .parameters import declare, parameter

STOPPED = "the node was stopped"


@dataclasses.dataclass(frozen=True)
class NodeParameters:
    """The dynamics node's parameters."""
    config_dir: str = parameter("", "Configuration directory (empty: $COOP_CONFIG_DIR or the repository's config/)")
    scenario: str = parameter("demo", "Scenario whose system is assumed when a plan has no summary")
    distribution_rule: str = parameter("torque_qp", f"Load-distribution rule: {', '.join(RULES)} (torque_qp: the "
                                       "torque-optimal wrenches where they fit the limits, the nearest that fit "
                                       "elsewhere; the rule under which dynamic plans keep their limits)")
    pairing_timeout: float = parameter(5.0, "s: an unpaired trajectory is rejected after this long", (0.0, 3600.0))
    summary_wait: float = parameter(3.0, "s: how long a pair waits for its plan summary (a node that joins late "
                                    "gets the latched plan and its summary over two topics)", (0.0, 3600.0))
    max_pending: int = parameter(16, "Most plans waiting for their partner trajectory (the oldest is rejected "
                                 "beyond it; paired plans waiting for their summary do not count)", (1, 10000))
    closure_tolerance: float = parameter(1e-6, "m / rad: largest closure gap accepted", (0.0, 1.0))
    publish_streams: bool = parameter(True, "Publish the per-sample JointState / WrenchStamped streams")
    stream_timeout: float = parameter(30.0, "s: how long a plan's messages wait for subscribers that fall behind: "
                                      "its streams before the rest is dropped, its dynamics before the next "
                                      "plan's are published over them (each with a warning naming the plan)",
                                      (0.0, 3600.0))


class DynamicsNode(Node):
    def __init__(self):
        super().__init__(names.DYNAMICS_NODE, namespace=names.NAMESPACE)
        n = declare(self, NodeParameters)
        self.default_scenario, self.rule = n.scenario, n.distribution_rule
        self.closure_tolerance, self.streams, self.stream_timeout = \
            n.closure_tolerance, n.publish_streams, n.stream_timeout
        if self.rule not in RULES:
            raise SystemExit(f"distribution_rule {self.rule!r} unknown; use one of {', '.join(RULES)}")
        self.config = load_config(n.config_dir or None)
        if self.default_scenario not in self.config.scenarios:
            raise SystemExit(f"scenario {self.default_scenario!r} unknown; known: {', '.join(self.config.scenarios)}")
        self.chains = {name: build_chain(s) for name, s in self.config.systems.items()}
        self.pairing = Pairing(self.config, self.rule, self.default_scenario, n.pairing_timeout, n.summary_wait,
                               n.max_pending)
        self.pairing.idle(time.monotonic())
        self.pub = self.create_publisher(ClosedChainDynamics, names.local(names.DYNAMICS), LATCHED)
        self.results = delivery.Publishing(self.get_logger(), self.stream_timeout)
        arms = sorted({a.name for s in self.config.systems.values() for a in s.arms})
        self.stream_pubs = {}
        for arm in arms:
            self.create_subscription(JointTrajectory, names.local(names.trajectory(arm)),
                                     lambda m, arm=arm: self.on_trajectory(arm, m), INPUT)
            self.stream_pubs[arm] = (
                self.create_publisher(JointState, names.local(names.arm_stream(arm, "joint_states")), STREAM),
                self.create_publisher(WrenchStamped, names.local(names.arm_stream(arm, "grasp_wrench")), STREAM))
        self.object_pub = self.create_publisher(WrenchStamped, names.local(names.OBJECT_WRENCH), STREAM)
        self.create_subscription(PlanSummary, names.local(names.PLAN_SUMMARY), self.on_summary, INPUT)
        self.create_timer(0.1, self.on_timer)
        self.get_logger().info(f"ready: arms {arms}, rule {self.rule}, systems {list(self.chains)}")

    # --- input: the pairing decides, the node acts ----------------------------
    def on_summary(self, msg: PlanSummary):
        self.pairing.add_summary(convert.stamp_key(msg.header.stamp), msg)

    def on_trajectory(self, arm: str, msg: JointTrajectory):
        key = convert.stamp_key(msg.header.stamp)
        for k, entry, reason in self.pairing.add_trajectory(key, arm, msg, time.monotonic()):
            self.reject(k, entry, reason)
        if len(self.pairing.pending[key].msgs) >= 2:
            self.process()

    def on_timer(self):
        self.process()

    def process(self):
        """Reject the plans the pairing gave up, compute those it completed."""
        ready, given_up = self.pairing.take(time.monotonic())
        for key, entry, reason in given_up:
            self.reject(key, entry, reason)
        for key, entry, resolved in ready:
            self.complete(key, entry, resolved)

    def complete(self, key, entry, resolved):
        if resolved.warning:
            self.get_logger().warning(resolved.warning)
        if not resolved.system:
            self.reject(key, entry, f"no configured system has the arms {sorted(entry.msgs)}")
            return
        try:
            self.compute(entry, resolved.system, resolved.scenario, resolved.plan_id)
        except SingularError as e:          # well-formed input the dynamics cannot be computed for
            self.reject(key, entry, str(e), resolved.plan_id, resolved.scenario, ClosedChainDynamics.STATUS_FAILED)
        except (convert.TrajectoryError, ValueError) as e:
            self.reject(key, entry, str(e), resolved.plan_id, resolved.scenario)
        finally:
            self.pairing.idle(time.monotonic())

    def compute(self, entry, system, scenario, plan_id):
        chain = self.chains[system]
        arrays = []
        for am in chain.arms:
            try:
                arrays.append(convert.trajectory_arrays(entry.msgs[am.spec.name], am.spec.joint_names))
            except convert.TrajectoryError as e:
                raise convert.TrajectoryError(f"arm {am.spec.name}: {e}") from None
        t = arrays[0][0]
        for am, arr in zip(chain.arms[1:], arrays[1:]):
            if len(arr[0]) != len(t) or np.abs(arr[0] - t).max() > 1e-9:
                raise convert.TrajectoryError(f"arms sample different times ({len(t)} vs {len(arr[0])} points)")
        dyn = inverse_dynamics(chain, [a[1] for a in arrays], [a[2] for a in arrays], [a[3] for a in arrays],
                               rule=self.rule)
        gap_p, gap_r = float(dyn.closure_position.max()), float(dyn.closure_orientation.max())
        if max(gap_p, gap_r) > self.closure_tolerance:
            k = int(np.argmax(np.maximum(dyn.closure_position, dyn.closure_orientation)))
            raise convert.TrajectoryError(f"closure gap {gap_p:.3g} m / {gap_r:.3g} rad at sample {k} "
                                          f"(t = {t[k]:.4f} s) exceeds {self.closure_tolerance:g}: the arms "
                                          "do not hold one object")
        header = Header(stamp=entry.header.stamp, frame_id="world")
        self.publish_result(convert.dynamics_message(header, plan_id, scenario, chain, t, dyn))
        streamed = self.publish_streams(plan_id, chain, header.stamp, t, arrays, dyn) if self.streams else None
        peaks = ", ".join(f"{am.spec.name} {np.abs(r).max():.3f}" for am, r in zip(chain.arms, dyn.ratio))
        over = sum(len(dyn.over_limit(a)) for a in range(len(chain.arms)))
        line = (f"plan {plan_id}: {len(t)} samples, rule {dyn.rule}, peak |torque|/limit {peaks}"
                f"{f' ({over} samples OVER LIMIT)' if over else ''}, max internal force "
                f"{dyn.max_internal_force:.3f} N, closure {gap_p:.2e} m / {gap_r:.2e} rad"
                f"{'' if streamed is None else f', {streamed} stream messages'}")
        # (rclpy fixes the severity of each call site: one call per severity)
        if over:
            self.get_logger().warning(line)
        else:
            self.get_logger().info(line)

    def publish_streams(self, plan_id, chain, stamp, t, arrays, dyn):
        """One JointState and grasp WrenchStamped per arm and one object
        WrenchStamped per sample. The publishers keep every message until
        their subscribers have it (QoS STREAM); a subscriber that stops
        taking them makes a publish fail after DDS's blocking time: then the
        stream is retried for up to ``stream_timeout`` s and, if still
        blocked, cut short with a warning that names the plan and the count;
        so is a stream the node's stop interrupts. The messages published."""
        grasp = [convert.wrenches(w) for w in dyn.wrench]
        obj = convert.wrenches(dyn.object_wrench)
        deadline = time.monotonic() + self.stream_timeout
        per_sample = 2 * len(chain.arms) + 1
        total, done, why = len(t) * per_sample, 0, ""
        try:
            for k in range(len(t)):
                for pub, msg in self._sample_messages(chain, stamp, t, arrays, dyn, grasp, obj, k):
                    why = self._publish_blocking(pub, msg, deadline)
                    if why:
                        break
                    done += 1
                if why:
                    break
        except KeyboardInterrupt:               # SIGINT between two publishes
            why = STOPPED
        if why:
            self.get_logger().warning(
                f"plan {plan_id}: per-sample streams cut short at sample {done // per_sample} of {len(t)}: "
                f"{total - done} of {total} messages not published ({why})")
            if why == STOPPED:
                raise KeyboardInterrupt
        return done

    def _sample_messages(self, chain, stamp, t, arrays, dyn, grasp, obj, k):
        """Sample ``k``'s stream messages: (publisher, message) per arm's
        JointState and grasp wrench, then the object's wrench."""
        h = Header(stamp=convert.add_time(stamp, float(t[k])), frame_id="world")
        out = []
        for a, am in enumerate(chain.arms):
            js_pub, w_pub = self.stream_pubs[am.spec.name]
            out.append((js_pub, JointState(header=h, name=am.spec.joint_names, position=arrays[a][1][k].tolist(),
                                           velocity=arrays[a][2][k].tolist(), effort=dyn.tau[a][k].tolist())))
            out.append((w_pub, WrenchStamped(header=h, wrench=grasp[a][k])))
        out.append((self.object_pub, WrenchStamped(header=h, wrench=obj[k])))
        return out

    def _publish_blocking(self, pub, msg, deadline) -> str:
        """Publish, retrying while the keep-all history is full; why it could
        not (past ``deadline``, or the node stopped), '' once published."""
        while True:
            try:
                pub.publish(msg)
                return ""
            except RCLError:
                if not self.context.ok():       # an external shutdown
                    return STOPPED
                if time.monotonic() > deadline:
                    return f"a subscriber took none for {self.stream_timeout:.0f} s"

    def publish_result(self, msg: ClosedChainDynamics):
        """Publish a plan's dynamics once every subscriber has the last
        plan's (at most ``stream_timeout`` s; past it, with a warning)."""
        plan_id = msg.plan_id or "a plan with no id"
        self.results.ready(plan_id, [self.pub])
        self.results.publish(plan_id, [(self.pub, msg)])

    def publishers(self):
        """Every publisher of the node's results."""
        return [self.pub, self.object_pub] + [p for pair in self.stream_pubs.values() for p in pair]

    def reject(self, key, entry, reason, plan_id="", scenario="", status=ClosedChainDynamics.STATUS_REJECTED):
        plan_id, scenario = self.pairing.named(key, plan_id, scenario)
        msg = ClosedChainDynamics(header=Header(stamp=entry.header.stamp, frame_id="world"),
                                  plan_id=plan_id, scenario=scenario,
                                  status=status, status_message=reason,
                                  distribution_rule=self.rule, feasible=False)
        self.publish_result(msg)
        word = "rejected" if status == ClosedChainDynamics.STATUS_REJECTED else "failed"
        self.get_logger().error(f"plan {plan_id} {word}: {reason}")


def main(args=None):
    run(DynamicsNode, "coop_dynamics", args,
        on_stop=lambda node: delivery.settle(node, node.publishers(), delivery.STOP_WAIT))


if __name__ == "__main__":
    main()
