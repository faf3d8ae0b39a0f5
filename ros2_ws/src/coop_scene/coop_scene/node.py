"""The scene node: the arms and the object in 3D for Foxglove's 3D panel and RViz.

- ``scene/live`` (MarkerArray; names relative to the node's namespace,
  ``/coop``): the arms as the latest ``/joint_states``
  has them (the simulation's, or real arms'), with the object where the
  reference arm's grasp puts it; the system is the one whose joints the
  message names. Published at ``rate`` while the joints move, at 1 Hz while
  they are still.
- ``scene/plan`` (MarkerArray, translucent): the latest plan played on
  its own timeline (a plan's trajectories with the closed-chain dynamics of
  the same stamp): the arms at the sample of now - start, the object's
  planned path, and the grasp forces as arrows (manipulating green, internal
  red); from half a second before the start to one second after the end.
The live scene carries the joint states' stamp, the plan's the stamp of its
sample (plan start + t), so each can be matched to the joints it shows;
both are published as they happen, so a recording played back animates them. Latched:
``/robot_description`` (std_msgs/String: the URDF of ``scenario``'s
workcell, ``coop_scene.urdf``) and ``system_description`` (YAML: every
configured system file's text and the URDF text of its URDF arms, so a
recording says which robots, masses and grasps it came from); where
``tf2_msgs`` is installed, ``/tf`` of the description's links from the joint
states (for RViz's RobotModel display). The node only
draws: geometry from ``coop_scene.markers``.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Header, String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from coop_dynamics import names
from coop_msgs.msg import ClosedChainDynamics
from coop_dynamics import convert
from coop_dynamics.model import build_chain
from coop_dynamics.qos import INPUT, LATCHED, STATE
from coop_dynamics.loading import load_config
from coop_dynamics.system import ConfigError
from coop_dynamics.unspun import Unspun, take

from .geometry import object_of
from .markers import scene
from .urdf import link_transforms, robot_description
from coop_dynamics.node_main import run
from coop_dynamics.parameters import declare, parameter

try:                                    # /tf where tf2_msgs is installed (a Jazzy install from apt)
    from tf2_msgs.msg import TFMessage
except ImportError:                     # the wheels here have none: the scene topics are what viewers use
    TFMessage = None

LEAD, TAIL = 0.5, 1.0          # s: a plan is drawn from LEAD before its start to TAIL after its end


def _wrench(w) -> np.ndarray:
    return np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z])


@dataclasses.dataclass(frozen=True)
class NodeParameters:
    """The scene node's parameters."""
    config_dir: str = parameter("", "Configuration directory (empty: $COOP_CONFIG_DIR or the repository's config/)")
    rate: float = parameter(15.0, "Hz: scene updates while something moves", (0.1, 1000.0))
    scenario: str = parameter("demo", "Scenario whose workcell /robot_description describes")


class SceneNode(Node):
    def __init__(self):
        super().__init__(names.SCENE_NODE, namespace=names.NAMESPACE)
        n = declare(self, NodeParameters)
        config_dir, self.rate, scenario = n.config_dir, n.rate, n.scenario
        self.config = load_config(config_dir or None)
        self.scenario = scenario
        self.chains = {n: build_chain(s) for n, s in self.config.systems.items()}
        self.trajectories: dict[tuple, dict] = {}
        self.pending_dynamics: ClosedChainDynamics | None = None
        self.plan = None
        self.live_state, self.last_live, self.last_q = None, 0.0, None
        arms = sorted({a.name for s in self.config.systems.values() for a in s.arms})
        for arm in arms:
            self.create_subscription(JointTrajectory, names.local(names.trajectory(arm)),
                                     lambda m, arm=arm: self.on_trajectory(arm, m), INPUT)
        self.create_subscription(ClosedChainDynamics, names.local(names.DYNAMICS), self.on_dynamics, INPUT)
        self.unspun = Unspun(self, "joint_states")
        self.joint_states = self.unspun.subscribe(JointState, self.resolve_topic_name(names.JOINT_STATES), STATE)
        self.live_pub = self.create_publisher(MarkerArray, names.local(names.SCENE_LIVE), STATE)
        self.plan_pub = self.create_publisher(MarkerArray, names.local(names.SCENE_PLAN), STATE)
        self.create_timer(1.0 / self.rate, self.on_timer)
        if scenario not in self.config.scenarios:
            raise ConfigError(f"scenario {scenario!r} unknown; known: {', '.join(sorted(self.config.scenarios))}")
        self.tf_pub = self.create_publisher(TFMessage, "/tf", STATE) if TFMessage is not None else None
        self.robot_pub = self.create_publisher(String, names.ROBOT_DESCRIPTION, LATCHED)
        self.robot_pub.publish(String(data=robot_description(self.chains[self.config.scenarios[scenario].system])))
        self.system_pub = self.create_publisher(String, names.local(names.SYSTEM_DESCRIPTION), LATCHED)
        self.system_pub.publish(String(data=system_description(self.config, config_dir or None)))
        self.get_logger().info(f"ready: scenes of {list(self.chains)} on "
                               f"{self.live_pub.topic_name} and {self.plan_pub.topic_name}")

    # --- input ----------------------------------------------------------------
    def on_trajectory(self, arm: str, msg: JointTrajectory):
        self.trajectories.setdefault(convert.stamp_key(msg.header.stamp), {})[arm] = msg
        while len(self.trajectories) > 32:
            self.trajectories.pop(next(iter(self.trajectories)))
        self.try_plan()

    def on_dynamics(self, msg: ClosedChainDynamics):
        if msg.status == ClosedChainDynamics.STATUS_OK and msg.scenario in self.config.scenarios:
            self.pending_dynamics = msg
            self.try_plan()

    def try_plan(self):
        d = self.pending_dynamics
        if d is None:
            return
        trs = self.trajectories.get(convert.stamp_key(d.header.stamp), {})
        names = [a.arm for a in d.arms]
        if not all(n in trs for n in names):
            return
        self.pending_dynamics = None
        chain = self.chains[self.config.scenarios[d.scenario].system]
        try:
            Q = [np.array([pt.positions for pt in trs[n].points]) for n in names]
            t = np.array([convert.duration_to_s(pt.time_from_start) for pt in trs[names[0]].points])
            path = np.array([object_of(chain, [q[k] for q in Q])[:3, 3] for k in range(len(t))])
            W = [[(_wrench(a.wrench_manipulating[k]), _wrench(a.wrench_internal[k])) for a in d.arms]
                 for k in range(len(d.time_from_start))]
        except (ValueError, IndexError) as e:
            self.get_logger().warning(f"plan {d.plan_id}: not drawn: {e}")
            return
        start = d.header.stamp.sec + 1e-9 * d.header.stamp.nanosec
        self.plan = {"chain": chain, "Q": Q, "t": t, "path": path, "W": W, "start": start, "id": d.plan_id,
                     "stamp": d.header.stamp, "obstacles": self.obstacles(chain, d.scenario)}

    def obstacles(self, chain, scenario: str) -> tuple:
        """The system's obstacles, and the scenario's where it is on that system."""
        sc = self.config.scenarios.get(scenario)
        extra = sc.environment if sc is not None and sc.system == chain.system.name else ()
        return tuple(chain.system.environment) + tuple(extra)

    def newest_joint_state(self) -> JointState | None:
        """The newest joint state (the stream is taken at the node's rate,
        unspun: ``coop_dynamics.unspun``), or the last one taken."""
        queued = take(self.joint_states)
        if queued:
            self.live_state = queued[-1][0]
        return self.live_state

    def destroy_node(self):
        self.unspun.close()
        super().destroy_node()

    # --- drawing --------------------------------------------------------------
    def on_timer(self):
        now = self.get_clock().now()
        header = Header(stamp=now.to_msg(), frame_id="world")
        self.draw_plan(now.nanoseconds * 1e-9, header)
        self.draw_live(now.nanoseconds * 1e-9, header)

    def draw_plan(self, now: float, header: Header):
        p = self.plan
        if p is None or not (p["start"] - LEAD <= now <= p["start"] + p["t"][-1] + TAIL):
            return
        k = int(np.clip(np.searchsorted(p["t"], now - p["start"], side="right") - 1, 0, len(p["t"]) - 1))
        W = p["W"][k] if k < len(p["W"]) else None
        header = Header(stamp=convert.add_time(self.plan["stamp"], float(p["t"][k])), frame_id="world")
        self.plan_pub.publish(scene(p["chain"], [q[k] for q in p["Q"]], header, "plan", 0.45, p["path"], W,
                                    p["obstacles"]))

    def draw_live(self, now: float, header: Header):
        msg = self.newest_joint_state()
        if msg is None:
            return
        pos = dict(zip(msg.name, msg.position))
        for chain in self.chains.values():
            names = [n for am in chain.arms for n in am.spec.joint_names]
            if all(n in pos for n in names):
                q = np.array([pos[n] for n in names])
                still = self.last_q is not None and len(q) == len(self.last_q) and np.abs(q - self.last_q).max() < 1e-6
                if still and now - self.last_live < 1.0:
                    return
                self.last_q, self.last_live = q, now
                Q, i = [], 0
                for am in chain.arms:
                    Q.append(q[i:i + am.n])
                    i += am.n
                self.live_pub.publish(scene(chain, Q, Header(stamp=msg.header.stamp, frame_id="world"), "live",
                                            obstacles=self.obstacles(chain, self.scenario)))
                if self.tf_pub is not None:
                    self.tf_pub.publish(_tf(link_transforms(chain, Q), msg.header.stamp))
                return


def _tf(transforms, stamp):
    """A TFMessage of (parent, child, 4x4) transforms."""
    from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
    import pinocchio as pin
    out = []
    for parent, child, T in transforms:
        q = pin.Quaternion(np.asarray(T[:3, :3]))
        out.append(TransformStamped(header=Header(stamp=stamp, frame_id=parent), child_frame_id=child,
                                    transform=Transform(translation=Vector3(x=T[0, 3], y=T[1, 3], z=T[2, 3]),
                                                        rotation=Quaternion(x=q.x, y=q.y, z=q.z, w=q.w))))
    return TFMessage(transforms=out)


def system_description(config, config_dir=None) -> str:
    """YAML: per system its file (path and text) and the URDF text of its
    URDF arms, and the schema the files follow (coop_record.reconstruct
    rebuilds the configuration from it)."""
    import pathlib
    import yaml
    from coop_dynamics.loading import default_config_dir
    out = {}
    for name, system in config.systems.items():
        urdf = {a.name: pathlib.Path(a.urdf.path).read_text() for a in system.arms if a.urdf is not None}
        out[name] = {"source": system.source, "text": pathlib.Path(system.source).read_text(), "urdf": urdf}
    schema = (pathlib.Path(config_dir or default_config_dir()) / "schema" / "system.schema.yaml").read_text()
    return yaml.safe_dump({"systems": out, "schema": schema}, sort_keys=True)


def main(args=None):
    run(SceneNode, "coop_scene", args)


if __name__ == "__main__":
    main()
