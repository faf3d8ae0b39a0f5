"""The arms' measured joint states, read when a request needs them (ROS layer).

A robot publishes ``sensor_msgs/JointState`` at 100-500 Hz (the simulation
at 250 Hz), merged or one message per arm. The planning node needs them
only when a request starts from the current state, so the stream is not
spun (``coop_dynamics.unspun``: the subscription is on the helper node
``<node>_joint_states`` in the planning node's namespace, and its queue
holds the ``depth`` newest messages): ``snapshot`` takes what is queued
and merges it into the newest state per joint. Delivered by an executor
instead, every message cost a turn of its wait (with a 250 Hz stream a
``demo`` plan took about twice as long when it was the planning node's
own executor, and a helper thread cost the idle node 15 % of a core). The
topic is the planning node's ``joint_states`` as resolved (its remappings
apply).
"""
from __future__ import annotations

import threading

from sensor_msgs.msg import JointState

from coop_dynamics.unspun import Unspun, take


class JointStates:
    """The newest (position rad, velocity rad/s, stamp ns) per joint name;
    a message without a stamp counts as stamped when DDS received it (the
    system clock; under ``use_sim_time``, the parent's clock when taken).
    ``depth`` messages are kept between snapshots: enough for one message
    per arm of many arms."""

    def __init__(self, parent, topic: str, depth: int = 100):
        self.clock = parent.get_clock()
        self.state: dict[str, tuple[float, float, int]] = {}
        self.lock = threading.Lock()
        self.unspun = Unspun(parent, "joint_states")
        self.topic = parent.resolve_topic_name(topic)
        self.sub = self.unspun.subscribe(JointState, self.topic, depth)

    def merge(self, msg: JointState, received: int) -> None:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if not stamp:                                           # unstamped: as received
            stamp = self.clock.now().nanoseconds if self.clock.ros_time_is_active or not received else received
        for k, name in enumerate(msg.name):
            if k < len(msg.position):
                v = msg.velocity[k] if k < len(msg.velocity) else 0.0
                self.state[name] = (float(msg.position[k]), float(v), stamp)

    def snapshot(self) -> dict[str, tuple[float, float, float]]:
        """joint name -> (position rad, velocity rad/s, age s) now."""
        with self.lock:
            for msg, info in take(self.sub):
                self.merge(msg, info["received_timestamp"])
            now = self.clock.now().nanoseconds
            return {n: (q, v, (now - s) * 1e-9) for n, (q, v, s) in self.state.items()}

    def close(self) -> None:
        self.unspun.close()
