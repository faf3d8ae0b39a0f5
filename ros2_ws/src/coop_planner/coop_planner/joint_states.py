"""The arms' measured joint states, taken on their own thread (ROS layer).

A robot publishes ``sensor_msgs/JointState`` at 100-500 Hz (the simulation
at 250 Hz), merged or one message per arm. Taken by the planning node's own
executor, every message cost a turn of its wait over all the node's
entities (parameter services, the service, the action server): with a
250 Hz stream a ``demo`` plan took about twice as long as without. Here a
helper node in the planning node's namespace, ``<node>_joint_states``, with
that one subscription (no parameter services), is spun by its own
SingleThreadedExecutor on a daemon thread; the planning node asks it for a
snapshot when a request starts from the current state. The topic is the
planning node's ``joint_states`` as resolved (its remappings apply; the
helper node takes no command-line arguments of its own).
"""
from __future__ import annotations

import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from sensor_msgs.msg import JointState


class JointStates:
    """The newest (position rad, velocity rad/s, stamp ns) per joint name;
    a message without a stamp counts as stamped when it arrived (the
    parent's clock)."""

    def __init__(self, parent, topic: str, depth: int = 10):
        self.clock = parent.get_clock()
        self.state: dict[str, tuple[float, float, int]] = {}
        self.lock = threading.Lock()
        self.node = rclpy.create_node(f"{parent.get_name()}_joint_states", namespace=parent.get_namespace(),
                                      context=parent.context, use_global_arguments=False,
                                      start_parameter_services=False)
        self.topic = parent.resolve_topic_name(topic)
        self.node.create_subscription(JointState, self.topic, self.take, depth)
        self.executor = SingleThreadedExecutor(context=parent.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, name="joint_states", daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass

    def take(self, msg: JointState) -> None:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        stamp = stamp or self.clock.now().nanoseconds          # unstamped: as received
        with self.lock:
            for k, name in enumerate(msg.name):
                if k < len(msg.position):
                    v = msg.velocity[k] if k < len(msg.velocity) else 0.0
                    self.state[name] = (float(msg.position[k]), float(v), stamp)

    def snapshot(self) -> dict[str, tuple[float, float, float]]:
        """joint name -> (position rad, velocity rad/s, age s) now."""
        now = self.clock.now().nanoseconds
        with self.lock:
            return {n: (q, v, (now - s) * 1e-9) for n, (q, v, s) in self.state.items()}

    def close(self) -> None:
        self.executor.shutdown()
        self.thread.join(timeout=2.0)
        self.node.destroy_node()
