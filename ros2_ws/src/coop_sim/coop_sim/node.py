"""The simulation node: the two arms and the object in MuJoCo, driven like two
joint_trajectory_controllers in effort mode.

Subscribes to each arm's ``<arm>/joint_trajectory`` and starts a
trajectory at its ``header.stamp`` (zero = when it arrives); feed-forward is
the points' effort, or, where the points have none, the closed-chain torques
of the arms' pair of trajectories (same stamp) under ``distribution_rule``
(what the dynamics node publishes for that plan), plus a joint PD.
Names are relative to the node's namespace (``/coop``: the planner's
trajectories; ``coop_dynamics.names``). Publishes ``/joint_states``
(positions, velocities, applied efforts; the robot's, at the root) at
``rate``, the object's pose (``sim/object_pose``), each grasp's constraint
wrench (``sim/<arm>/grasp_wrench``), and per motion a ``TrackingSummary``
(``sim/tracking``; also for rejected trajectories, with the reason).
Between motions the arms hold still with the static closed-chain torques.

Time: simulated seconds s map to ROS time epoch + s (epoch = the node's
clock when the workcell was built or reset); ``real_time_factor`` paces the
simulation (1 = real time; 0 = as fast as it runs, then publish ``/clock``
and run the other nodes with ``use_sim_time``). A simulation that cannot
keep its pace (a loaded machine) catches up as fast as it runs; its states
then carry their simulated time, older than the clock, and the log says how
far behind it fell (``Lag``). Parameter ``scenario`` picks
the workcell (that scenario's system, at its start); setting it at run time,
or calling ``~/reset`` (std_srvs/Trigger), rebuilds the workcell at rest at
the scenario's start.

Threads: the simulation thread (``run``) owns the workcell. The executor's
callbacks hand what changes it (trajectories, reset, a new scenario) to that
thread (``in_loop``), which runs them before its next round of at most 50
steps: a callback never waits for a lock the stepping holds (a simulation
behind its pace steps without pause, and a lock it took back at once kept
trajectories waiting up to 0.5 s).
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import queue
import threading
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy._rclpy_pybind11 import RCLError
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from coop_dynamics import names
from coop_msgs.msg import PlanSummary, TrackingSummary
from coop_dynamics import convert, delivery
from coop_dynamics.closed_chain import inverse_dynamics
from coop_dynamics.closure import endpoint_pose, scenario_branches, solve_ik
from coop_dynamics.load_distribution import RULES
from coop_dynamics.model import build_chain
from coop_dynamics.qos import COMMAND, STATE, SUMMARIES
from coop_dynamics.loading import load_config
from coop_dynamics.matching import Matching

from .controllers import Controllers, Gains, Tracking, default_gains
from .follower import Trajectory
from .outputs import StateMessages
from .mjcf import SolverSettings
from .workcell import Workcell
from coop_dynamics.node_main import run
from coop_dynamics.parameters import declare, parameter


class Rejected(ValueError):
    """A trajectory the node does not execute; the message says why."""


ROUND = 0.004            # s of wall time between the loop's rounds of steps (a wake-up per 1 ms step cost 5 % of a core)
ROUND_STEPS = 50         # steps at most in a round (the calls ``in_loop`` hands over wait at most that long)
CALL_TIMEOUT = 30.0      # s a service callback waits for the simulation thread to run its call
PUBLISHERS_MATCHED = "trajectory publishers matched"      # the log line ``SimNode.watch_publishers`` writes


@dataclasses.dataclass(frozen=True)
class NodeParameters:
    """The simulation node's parameters (scenario, feed_forward and
    pd_frequency can be set at run time: ``SimNode.on_parameters``)."""
    config_dir: str = parameter("", "Configuration directory (empty: $COOP_CONFIG_DIR or the repository's config/)")
    scenario: str = parameter("demo", "Scenario whose system is simulated, starting at its start pose",
                              read_only=False)
    rate: float = parameter(250.0, "Hz: joint states, object pose and grasp wrenches", (0.1, 10000.0))
    real_time_factor: float = parameter(1.0, "Simulated s per wall s (0: as fast as possible; publish_clock then)",
                                        (0.0, 1000.0))
    publish_clock: bool = parameter(False, "Publish /clock (simulated time) for nodes with use_sim_time")
    timestep: float = parameter(0.001, "s: physics and control step", (1e-5, 0.1))
    pd_frequency: float = parameter(10.0, "Hz: the joint PD's natural frequency per joint (gains from the joint's "
                                    "inertia; 0 = feed-forward only)", read_only=False)
    pd_damping: float = parameter(1.0, "Damping ratio of the joint PD", (0.0, 100.0))
    kp: tuple = parameter((0.0,), "N.m/rad per joint (joint_states order); [0.0] = from pd_frequency")
    kd: tuple = parameter((0.0,), "N.m.s/rad per joint; [0.0] = from pd_frequency and pd_damping")
    feed_forward: str = parameter("points", "points: the points' effort, where they have none the closed-chain "
                                  "torques under distribution_rule; a rule name: always the closed-chain torques "
                                  "under that rule (the points' effort ignored). Settable at run time",
                                  read_only=False)
    distribution_rule: str = parameter("torque_qp", "Load distribution of computed feed-forward and of holding: "
                                       f"{', '.join(RULES)}")
    start_tolerance: float = parameter(0.05, "rad: largest gap between a trajectory's first point and the arm's "
                                       "current reference (a farther start would jump the arm)", (0.0, 10.0))
    max_start_delay: float = parameter(60.0, "s: trajectories stamped further ahead are rejected", (0.0, 3600.0))
    pair_wait: float = parameter(0.5, "s (simulated): how long a trajectory without effort waits for the other "
                                 "arm's (their closed-chain torques are its feed-forward) before it runs alone",
                                 (0.0, 60.0))


@dataclasses.dataclass
class Lag:
    """How far (s of simulated time) the simulation is behind its pace: a
    warning once it falls more than ``warn`` behind (at most every
    ``every`` s of wall time, with the largest lag since), a line when it has
    caught up."""
    warn: float = 0.05
    every: float = 5.0
    worst: float = 0.0
    behind: bool = False
    last: float = -math.inf

    def update(self, lag: float, log) -> None:
        now = time.monotonic()
        self.worst = max(self.worst, lag)
        if lag > self.warn and now - self.last >= self.every:
            log.warning(f"the simulation is {self.worst:.3f} s behind real time x real_time_factor (the machine "
                        "is too slow for it); it catches up as fast as it runs; until then its joint states "
                        "are stamped older than the clock")
            self.behind, self.last, self.worst = True, now, 0.0
        elif self.behind and lag <= 0.0:
            log.info("the simulation has caught up with real time x real_time_factor")
            self.behind, self.worst = False, 0.0


class SimNode(Node):
    def __init__(self):
        super().__init__(names.SIM_NODE, namespace=names.NAMESPACE)
        n = declare(self, NodeParameters)
        config_dir, self.scenario, self.rate, self.rtf = n.config_dir, n.scenario, n.rate, n.real_time_factor
        self.publish_clock, self.timestep = n.publish_clock, n.timestep
        self.frequency, self.damping, self.kp_param, self.kd_param = n.pd_frequency, n.pd_damping, n.kp, n.kd
        self.ff_mode, self.rule = n.feed_forward, n.distribution_rule
        self.start_tolerance, self.max_start_delay, self.pair_wait = n.start_tolerance, n.max_start_delay, n.pair_wait
        if self.ff_mode != "points" and self.ff_mode not in RULES:
            raise SystemExit(f"feed_forward {self.ff_mode!r} unknown; use points or one of {', '.join(RULES)}")
        if self.rule not in RULES:
            raise SystemExit(f"distribution_rule {self.rule!r} unknown; use one of {', '.join(RULES)}")
        self.config = load_config(config_dir or None)
        self.calls: queue.SimpleQueue = queue.SimpleQueue()
        self.wakeup = threading.Event()          # a call came: the loop's pause ends
        self.summaries: dict[tuple, str] = {}
        self.unpaired: dict[tuple, dict] = {}
        self.stop = threading.Event()
        self.lag = Lag()
        self.build(self.scenario)
        arms = sorted({a.name for s in self.config.systems.values() for a in s.arms})
        self.trajectory_subs = {arm: self.create_subscription(JointTrajectory, names.local(names.trajectory(arm)),
                                                              lambda m, arm=arm: self.on_trajectory(arm, m), COMMAND)
                                for arm in arms}
        self.matching = Matching(lambda: {arm: sub.get_publisher_count() for arm, sub in self.trajectory_subs.items()},
                                   f"{PUBLISHERS_MATCHED} on every arm's trajectory topic",
                                   "no trajectory publisher matched on {} any more: trajectories published there "
                                   "now are not received")
        self.create_timer(0.2, self.watch_publishers)
        self.create_subscription(PlanSummary, names.local(names.PLAN_SUMMARY), self.on_summary, SUMMARIES)
        self.state_pub = self.create_publisher(JointState, names.JOINT_STATES, STATE)
        self.pose_pub = self.create_publisher(PoseStamped, names.local(names.SIM_OBJECT_POSE), STATE)
        self.wrench_pubs = {arm: self.create_publisher(WrenchStamped, names.local(names.sim_grasp_wrench(arm)), STATE)
                            for arm in arms}
        self.tracking_pub = self.create_publisher(TrackingSummary, names.local(names.SIM_TRACKING), SUMMARIES)
        self.clock_pub = self.create_publisher(Clock, "/clock", STATE) if self.publish_clock else None
        self.create_service(Trigger, names.local(names.SIM_RESET), self.on_reset)
        self.add_on_set_parameters_callback(self.on_parameters)
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()
        self.get_logger().info(f"ready: simulating {self.cell.chain.system.name} at the start of {self.scenario} "
                               f"(timestep {self.timestep} s, real-time factor {self.rtf or 'max'})")

    # --- the workcell ---------------------------------------------------------
    def build(self, scenario: str) -> None:
        """(Re)build the workcell of ``scenario``'s system at rest at its start."""
        if scenario not in self.config.scenarios:
            raise ValueError(f"unknown scenario {scenario!r}; known: {', '.join(sorted(self.config.scenarios))}")
        sc = self.config.scenarios[scenario]
        chain = build_chain(self.config.systems[sc.system])
        Q = solve_ik(chain, endpoint_pose(chain, sc.start)[None], scenario_branches(chain, sc))
        cell = Workcell(chain, SolverSettings(timestep=self.timestep))
        cell.set_state([q[0] for q in Q])
        gains = self.gains(cell)
        self.scenario, self.cell = scenario, cell
        self.messages = StateMessages(cell.joint_names, len(chain.arms))
        self.ctl = Controllers(cell, gains, self.rule)
        self.epoch = self.get_clock().now().nanoseconds
        self.wall0, self.sim0 = time.monotonic(), 0.0
        self.reported = 0
        self.unpaired.clear()

    def in_loop(self, fn):
        """Run ``fn()`` in the simulation thread before its next round of
        steps and return its result (its exception raised here); called from
        an executor callback, which waits (``CALL_TIMEOUT``)."""
        done = concurrent.futures.Future()

        def call():
            try:
                done.set_result(fn())
            except Exception as e:
                done.set_exception(e)
        self.hand_over(call)
        return done.result(timeout=CALL_TIMEOUT)

    def hand_over(self, call) -> None:
        self.calls.put(call)
        self.wakeup.set()

    def run_calls(self) -> None:
        """The calls handed over since the last round, in their order."""
        while True:
            try:
                call = self.calls.get_nowait()
            except queue.Empty:
                return
            call()

    def gains(self, cell: Workcell) -> Gains:
        g = default_gains(cell, self.frequency, self.damping)
        names = cell.joint_names
        for attr, which in (("kp", self.kp_param), ("kd", self.kd_param)):
            if list(which) != [0.0]:
                if len(which) != len(names):
                    raise ValueError(f"{attr}: {len(which)} values for {len(names)} joints {names}")
                parts, k = [], 0
                for am in cell.chain.arms:
                    parts.append(np.asarray(which[k:k + am.n], dtype=float))
                    k += am.n
                setattr(g, attr, parts)
        return g

    def on_parameters(self, params) -> SetParametersResult:
        """Run-time settings: ``feed_forward`` (from the next trajectory on),
        ``pd_frequency`` and ``scenario`` (both rebuild the workcell at rest
        at the scenario's start)."""
        values = {prm.name: prm.value for prm in params}
        for name in values:
            if name not in ("scenario", "feed_forward", "pd_frequency", "use_sim_time"):
                return SetParametersResult(successful=False, reason=f"{name} is read at start-up only (scenario, "
                                           "feed_forward and pd_frequency can be set at run time)")
        ff = values.get("feed_forward", self.ff_mode)
        if ff != "points" and ff not in RULES:
            return SetParametersResult(successful=False, reason=f"feed_forward {ff!r} unknown; use points or "
                                       f"one of {', '.join(RULES)}")
        freq = values.get("pd_frequency", self.frequency)
        if not (isinstance(freq, float) and math.isfinite(freq) and freq >= 0.0):
            return SetParametersResult(successful=False, reason=f"pd_frequency {freq!r}: a float >= 0 (Hz) is accepted")
        scenario = values.get("scenario", self.scenario)
        if scenario not in self.config.scenarios:
            return SetParametersResult(successful=False, reason=f"unknown scenario {scenario!r}; known: "
                                       f"{', '.join(sorted(self.config.scenarios))}")
        def apply():
            self.ff_mode, self.frequency = ff, freq
            if "scenario" in values or "pd_frequency" in values:
                self.build(scenario)
        self.in_loop(apply)
        self.get_logger().info(f"workcell: {self.cell.chain.system.name} at the start of {scenario}, "
                               f"PD {freq:g} Hz, feed-forward {ff}")
        return SetParametersResult(successful=True)

    def on_reset(self, request, response):
        self.in_loop(lambda: self.build(self.scenario))
        response.success, response.message = True, f"at rest at the start of {self.scenario}"
        return response

    def sim_time(self) -> float:
        return self.cell.time

    def stamp(self, t: float):
        return convert.add_time(rclpy.time.Time(nanoseconds=self.epoch).to_msg(), t)

    # --- input ----------------------------------------------------------------
    def on_summary(self, msg: PlanSummary):
        self.summaries[convert.stamp_key(msg.header.stamp)] = msg.plan_id
        while len(self.summaries) > 64:
            self.summaries.pop(next(iter(self.summaries)))

    def watch_publishers(self) -> None:
        """Say when every arm's trajectory topic has a matched publisher
        (``PUBLISHERS_MATCHED``) and when one has none again: trajectories
        are taken volatile, as joint_trajectory_controller takes them, so one
        published before its publisher matched this node is never received
        (a client that plans right after start-up waits for this line, and
        for the planner's ``coop_planner.node.SUBSCRIBERS_MATCHED``: the
        publisher's side of the match can come later)."""
        self.matching.check(self.get_logger())

    def on_trajectory(self, arm: str, msg: JointTrajectory):
        """An executor callback: the trajectory is taken in the simulation thread."""
        self.hand_over(lambda: self.take(arm, msg))

    def take(self, arm: str, msg: JointTrajectory):
        try:
            self.accept(arm, msg)
        except Rejected as e:
            self.reject(msg.header, f"{arm}: {e}")
        except Exception as e:           # never let one message stop the simulation
            self.reject(msg.header, f"{arm}: {type(e).__name__}: {e}")

    def accept(self, arm: str, msg: JointTrajectory) -> None:
        names = self.cell.chain.system.arm_names
        if arm not in names:
            raise Rejected(f"no arm {arm!r} in the simulated workcell ({self.cell.chain.system.name}: arms {names})")
        a = names.index(arm)
        spec = self.cell.chain.arms[a].spec
        if sorted(msg.joint_names) != sorted(spec.joint_names):
            raise Rejected(f"joints {list(msg.joint_names)} are not arm {arm}'s {spec.joint_names} "
                           "(every joint, any order)")
        order = [list(msg.joint_names).index(n) for n in spec.joint_names]
        tr = self.trajectory(msg, order)
        now = self.sim_time()
        if tr.start > now + self.max_start_delay:
            raise Rejected(f"starts {tr.start - now:.1f} s from now; at most max_start_delay = "
                           f"{self.max_start_delay:.1f} s ahead is accepted")
        if tr.end < now:
            raise Rejected(f"ended {now - tr.end:.2f} s before it arrived (stamp in the past)")
        q_ref = self.ctl._reference_of(a, max(now, tr.start))[0]
        gap = float(np.abs(tr.P[0] - q_ref).max()) if tr.t[0] <= 0 else 0.0
        if gap > self.start_tolerance:
            raise Rejected(f"its first point is {gap:.3f} rad from the arm's current reference (at most "
                           f"start_tolerance = {self.start_tolerance} rad): plan with start_from_current, "
                           "or reset the simulation")
        key = convert.stamp_key(msg.header.stamp)
        if self.ff_mode != "points":
            tr = Trajectory(tr.t, tr.P, tr.V, tr.A, None, tr.start)
        if tr.E is None:
            self.pair(key, a, tr)
        else:
            self.ctl.load(a, tr)
            self.feed_forward = "points"

    def trajectory(self, msg: JointTrajectory, order: list[int]) -> Trajectory:
        pts = msg.points
        if len(pts) < 1:
            raise Rejected("no points")
        n = len(order)

        def field(name):
            rows = [getattr(p, name) for p in pts]
            if all(len(r) == 0 for r in rows):
                return None
            if any(len(r) != n for r in rows):
                raise Rejected(f"{name}: every point needs {n} values or none")
            X = np.array(rows, dtype=float)[:, order]
            if not np.all(np.isfinite(X)):
                raise Rejected(f"non-finite {name}")
            return X
        P = field("positions")
        if P is None:
            raise Rejected("no positions")
        t = np.array([convert.duration_to_s(p.time_from_start) for p in pts])
        if len(t) > 1 and np.any(np.diff(t) <= 0):
            raise Rejected("time_from_start must increase strictly")
        V, A, E = field("velocities"), field("accelerations"), field("effort")
        if V is None:
            A = None
        if len(t) == 1 and t[0] <= 0:
            raise Rejected("a single point at time_from_start 0 would jump the arm: give it the time to reach it")
        stamp = msg.header.stamp
        ns = stamp.sec * 1_000_000_000 + stamp.nanosec
        start = self.sim_time() if ns == 0 else (ns - self.epoch) * 1e-9
        return Trajectory(t, P, V, A, E, start)

    def pair(self, key, a: int, tr: Trajectory) -> None:
        """Trajectories without effort: feed-forward from the closed-chain torques
        of the pair (same stamp), computed when both arms' have come; both
        load together (stamp zero: both start when the pair is complete). A
        lone one loads after ``pair_wait`` on the holding effort (``expire``)."""
        entry = self.unpaired.setdefault(key, {"since": self.sim_time(), "arms": {}})
        entry["arms"][a] = tr
        if len(entry["arms"]) < len(self.cell.chain.arms):
            return
        self.unpaired.pop(key)
        now = self.sim_time()
        trs = [entry["arms"][i] for i in range(len(entry["arms"]))]
        if key == (0, 0):                # "now" for a pair is when the pair is complete
            trs = [Trajectory(x.t, x.P, x.V, x.A, x.E, now) for x in trs]
        if all(np.array_equal(trs[0].t, x.t) and x.A is not None for x in trs):
            rule = self.rule if self.ff_mode == "points" else self.ff_mode
            dyn = inverse_dynamics(self.cell.chain, [x.P for x in trs], [x.V for x in trs],
                                   [x.A for x in trs], rule=rule)
            trs = [Trajectory(x.t, x.P, x.V, x.A, tau, x.start) for x, tau in zip(trs, dyn.tau)]
            self.feed_forward = rule
        else:
            self.get_logger().warning("a pair of trajectories without effort and without common point times "
                                      "or accelerations: PD only on the holding torques")
            self.feed_forward = "none"
        for i, x in enumerate(trs):
            self.ctl.load(i, x)

    def expire(self) -> None:
        """Load the lone trajectories whose partner has not come within ``pair_wait``."""
        now = self.sim_time()
        for key in [k for k, e in self.unpaired.items() if now - e["since"] > self.pair_wait]:
            entry = self.unpaired.pop(key)
            for a, tr in entry["arms"].items():
                if key == (0, 0):        # "now" for a lone trajectory is when it runs
                    tr = Trajectory(tr.t, tr.P, tr.V, tr.A, tr.E, now)
                self.get_logger().warning(f"{self.cell.chain.system.arm_names[a]}'s trajectory (stamp {key}) has no "
                                          f"effort and no partner within pair_wait = {self.pair_wait} s: it runs "
                                          "with the PD on the holding torques")
                self.ctl.load(a, tr)
            self.feed_forward = "none"

    def reject(self, header, message: str) -> None:
        self.get_logger().error(f"trajectory rejected: {message}; the arms stay where they are")
        key = convert.stamp_key(header.stamp)
        self.tracking_pub.publish(TrackingSummary(
            header=header, plan_id=self.summaries.get(key, ""), status=TrackingSummary.STATUS_REJECTED,
            message=message, arm_names=self.cell.chain.system.arm_names,
            max_object_orientation_error=math.nan))

    # --- the loop -------------------------------------------------------------
    def run(self) -> None:
        """The simulation thread: ``loop`` until the node stops (a publish that
        races the shutdown ends it quietly)."""
        try:
            self.loop()
        except (RCLError, RuntimeError):
            if rclpy.ok() and not self.stop.is_set():
                raise

    def loop(self) -> None:
        """Step the simulation paced by the real-time factor, in rounds
        ``ROUND`` s of wall time apart (so it runs up to that far behind the
        clock) of at most ``ROUND_STEPS`` steps, each after the calls handed
        over (one handed over ends the pause); publish every
        ``round(1 / (rate x timestep))`` steps."""
        every = max(1, round(1.0 / (self.rate * self.timestep)))
        while not self.stop.is_set() and rclpy.ok():
            self.run_calls()
            cell, ctl = self.cell, self.ctl
            target = (self.sim0 + (time.monotonic() - self.wall0) * self.rtf) if self.rtf > 0 else math.inf
            steps = 0
            if self.unpaired:
                self.expire()
            while cell.time < target and steps < ROUND_STEPS:
                ctl.step()
                steps += 1
                if round(cell.time / self.timestep) % every == 0:
                    self.publish_state()
                self.report()
            wait = (cell.time - target) / self.rtf if self.rtf > 0 else 0.0
            if self.rtf > 0:
                self.lag.update(-wait * self.rtf, self.get_logger())
            if wait > 0 and self.wakeup.wait(min(wait + ROUND, 0.005)):
                self.wakeup.clear()

    def publish_state(self) -> None:
        cell, out = self.cell, self.messages
        stamp = self.stamp(cell.time)
        q, qd = cell.stacked_joints()
        out.fill(stamp, q, qd, cell.applied(), cell.object_pose(), cell.grasp_wrenches())
        self.state_pub.publish(out.joints)
        self.pose_pub.publish(out.pose)
        for arm, msg in zip(cell.chain.system.arm_names, out.wrenches):
            self.wrench_pubs[arm].publish(msg)
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=stamp))

    def report(self) -> None:
        """Publish the tracking of every motion that ended since the last call."""
        while self.reported < len(self.ctl.finished):
            tr: Tracking = self.ctl.finished[self.reported]
            self.reported += 1
            stamp = self.stamp(tr.start)
            key = convert.stamp_key(stamp)
            status = TrackingSummary.STATUS_REPLACED if tr.replaced else TrackingSummary.STATUS_DONE
            duration = tr.steps * self.timestep
            msg = TrackingSummary(
                header=Header(stamp=stamp, frame_id="world"), plan_id=self.summaries.get(key, ""), status=status,
                arm_names=self.cell.chain.system.arm_names, max_joint_error=tr.joint_error,
                max_object_position_error=tr.object_position, max_object_orientation_error=tr.object_orientation,
                final_object_position_error=tr.final_object_position, saturated_steps=tr.saturated,
                steps=tr.steps, duration=duration, real_time_factor=float(self.rtf or math.inf),
                feed_forward=getattr(self, "feed_forward", "none"))
            self.tracking_pub.publish(msg)
            self.get_logger().info(
                f"tracked {msg.plan_id or 'a motion'}{' (replaced)' if tr.replaced else ''}: object "
                f"{tr.object_position * 1e3:.3f} mm / {tr.object_orientation:.2e} rad, joints "
                f"{max(tr.joint_error):.2e} rad, {tr.saturated} of {tr.steps} steps saturated, "
                f"feed-forward {msg.feed_forward}")


def main(args=None):
    def stop(node):
        node.stop.set()
        node.thread.join(timeout=2.0)
        delivery.settle(node, [node.tracking_pub], delivery.STOP_WAIT)     # the last motions' tracking
    run(SimNode, "coop_sim", args, on_stop=stop)


if __name__ == "__main__":
    main()
