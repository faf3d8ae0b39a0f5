"""The recorder node: every topic of the suite into a rosbag2-layout MCAP bag.

Discovers topics by polling the ROS graph, subscribes to each new one raw
(rclpy hands over the CDR bytes: no deserialising, no hand-made CDR) with a
QoS that matches its publishers (transient-local where they all are, so
latched messages published before the recorder saw the topic still arrive),
and writes them through ``bag.BagWriter``. The subscriptions are unspun
(``coop_dynamics.unspun``, on the helper node ``/coop/recorder_topics``):
their messages wait in their keep-all queues and are taken every
``take_period`` s, so a message costs its take and its write, not a turn
of the executor (the simulation's 1,000 messages a second took 85 % of a
core that way, 13 % now). A message's log time is when DDS received it,
its publish time when it was sent (the system clock; under
``use_sim_time``, both the node's clock when it was taken). SIGINT /
SIGTERM close the bag cleanly; the chunk in progress is flushed every
``flush_period`` s, so after a SIGKILL the file is readable up to the last
flush. A write error (disk full, directory not writable) is logged and the
recorder exits with status 1.
"""
from __future__ import annotations

import dataclasses
import datetime
import importlib
import time
import pathlib
import re
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from coop_dynamics import names
from coop_dynamics.node_main import init
from coop_dynamics.parameters import declare, parameter
from coop_dynamics.unspun import Unspun, take

from .bag import BagWriter, qos_dict
from .definitions import DefinitionError


def message_class(msgtype: str):
    """The Python class of 'pkg/kind/Name' (service events and action
    feedback messages included), or None if its package is not installed."""
    pkg, kind, name = msgtype.split("/")
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
    except ImportError:
        return None
    if kind == "action" and "_" in name:
        base, _, part = name.rpartition("_")
        impl = getattr(getattr(module, base, None), "Impl", None)
        return getattr(impl, part, None)
    return getattr(module, name, None)


def utc_stamp() -> str:
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")


@dataclasses.dataclass(frozen=True)
class NodeParameters:
    """The recorder's parameters."""
    output_dir: str = parameter("runs", "Directory the bag directory is created in")
    bag_name: str = parameter("", "Bag directory name (empty: the UTC start time, e.g. 20261213T101500Z)")
    include: tuple = parameter((".*",), "Regular expressions: topics to record")
    exclude: tuple = parameter(("",), "Regular expressions: topics not to record ('' = none)")
    discovery_period: float = parameter(0.5, "s: how often the graph is polled for new topics", (0.01, 60.0))
    flush_period: float = parameter(1.0, "s: how often the chunk in progress is written out", (0.01, 3600.0))
    take_period: float = parameter(0.02, "s: how often the queued messages are taken and written", (0.001, 10.0))
    burst: int = parameter(2000, "Messages of one topic written per take at most (the rest at the next)",
                           (1, 1000000))


class RecorderNode(Node):
    def __init__(self):
        super().__init__(names.RECORDER_NODE, namespace=names.NAMESPACE)
        n = declare(self, NodeParameters)
        out, name, period, flush, self.burst = n.output_dir, n.bag_name, n.discovery_period, n.flush_period, n.burst
        self.include = [re.compile(x) for x in n.include]
        self.exclude = [re.compile(x) for x in n.exclude if x]
        self.bag_dir = pathlib.Path(out) / (name or utc_stamp())
        self.failed = None
        self.bag = BagWriter(self.bag_dir)
        self.subs = {}
        self.unmatched: dict[str, str] = {}         # topic -> its "recording" line, said once matched
        self.last_log: dict[str, int] = {}          # topic -> ns: its last message's log time
        self.skipped = set()
        self.unspun = Unspun(self, "topics")
        self.create_timer(period, self.discover)
        self.create_timer(flush, self.flush)
        self.create_timer(n.take_period, self.write_queued)
        self.discover()
        self.get_logger().info(f"ready: recording to {self.bag_dir}")

    def wanted(self, topic: str) -> bool:
        return (any(r.fullmatch(topic) for r in self.include)
                and not any(r.fullmatch(topic) for r in self.exclude))

    def discover(self):
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subs or topic in self.skipped or not self.wanted(topic):
                continue
            pubs = self.get_publishers_info_by_topic(topic)
            if not pubs:
                continue                     # only subscribers so far: nothing to record yet
            msgtype = types[0]
            cls = message_class(msgtype)
            if cls is None:
                self.skipped.add(topic)
                self.get_logger().warning(f"not recording {topic}: type {msgtype} is not installed")
                continue
            qos, offered = self._qos(pubs)
            try:
                type_hash = str(pubs[0].topic_type_hash)
                self.bag.add_topic(topic, msgtype, offered, "" if type_hash == "INVALID" else type_hash)
            except DefinitionError as e:
                self.skipped.add(topic)
                self.get_logger().warning(f"not recording {topic}: no definition of {msgtype}: {e}")
                continue
            except OSError as e:
                return self.fail(e)
            self.subs[topic] = self.unspun.subscribe(cls, topic, qos, raw=True)
            self.unmatched[topic] = (f"recording {topic} [{msgtype}]"
                                     f"{' (latched)' if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else ''}")
        self.say_matched()

    def say_matched(self):
        """Log "recording <topic>" once the topic's subscription has matched
        a publisher: from then on what it publishes reaches the bag (a
        volatile topic's messages before that never do; clients that must
        not miss the first ones wait for this line: ``coop_bringup.processes``)."""
        for topic, line in list(self.unmatched.items()):
            if self.subs[topic].get_publisher_count() > 0:
                self.get_logger().info(line)
                del self.unmatched[topic]

    @staticmethod
    def _qos(pubs):
        """A subscription QoS that matches every publisher, and the offered
        profiles. Keep-all: DDS holds every message until the recorder takes
        it (a keep-last queue overwrites the oldest silently when a burst
        outruns the recorder; the publishers' own depth is not known from
        discovery, it reads 0). Reliable where every publisher is, so a
        keep-all publisher waits for the recorder instead of losing messages."""
        latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
        reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
        qos = QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL,
                         reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        offered = [qos_dict("keep_last", p.qos_profile.depth, p.qos_profile.reliability.name.lower(),
                            p.qos_profile.durability.name.lower()) for p in pubs]
        return qos, offered

    def write_queued(self):
        """Write what every subscription holds (at most ``burst`` per topic)."""
        if self.failed:
            return
        if self.unmatched:
            self.say_matched()
        try:
            for topic in list(self.subs):
                self.drain(topic, self.burst)
        except OSError as e:
            self.fail(e)

    def drain(self, topic: str, limit: int) -> int:
        """Write up to ``limit`` messages queued on ``topic``; how many. Log
        time: when DDS received the message, never before the topic's last
        one (messages of several publishers can queue out of that order), so
        a topic's sequence numbers follow its log times."""
        taken = sorted(take(self.subs[topic], limit), key=lambda m: m[1]["received_timestamp"])
        clock, last = self.get_clock(), self.last_log.get(topic, 0)
        for data, info in taken:
            received, sent = info["received_timestamp"], info["source_timestamp"]
            if clock.ros_time_is_active or not received:         # sim time, or an RMW without the stamps
                received = sent = clock.now().nanoseconds
            last = max(last, received)
            self.bag.write(topic, data, last, sent or received)
        self.last_log[topic] = last
        return len(taken)

    def drain_all(self, quiet: float = 0.5, limit: float = 30.0) -> int:
        """Before closing: write what the subscriptions still hold, until none
        has had a message for ``quiet`` s (at most ``limit`` s); how many."""
        total, last, end = 0, time.monotonic(), time.monotonic() + limit
        while time.monotonic() - last < quiet and time.monotonic() < end and not self.failed:
            n = sum(self.drain(t, 1000) for t in list(self.subs))
            total += n
            if n:
                last = time.monotonic()
            else:
                time.sleep(0.02)
        return total

    def flush(self):
        if self.failed:
            return
        try:
            self.bag.flush()
        except OSError as e:
            self.fail(e)

    def fail(self, e: OSError):
        self.failed = e
        self.get_logger().fatal(f"recording to {self.bag_dir} failed: {e.strerror or e} "
                                f"({type(e).__name__}); the recorder stops, the other nodes are not affected")
        rclpy.try_shutdown()

    def destroy_node(self):
        self.unspun.close()
        super().destroy_node()

    def close(self) -> int:
        """Write what is still queued, close the bag; the exit status (1 after a write error)."""
        if self.failed:
            return 1
        try:
            try:
                drained = self.drain_all()
            except Exception as e:          # the context already shut down: nothing more can be taken
                print(f"coop_recorder: could not take what was still queued at the stop: {e}", flush=True)
                drained = 0
            if drained:
                print(f"coop_recorder: wrote {drained} messages still queued at the stop", flush=True)
            self.bag.close()
        except OSError as e:
            print(f"coop_recorder: closing {self.bag_dir} failed: {e}", file=sys.stderr, flush=True)
            return 1
        counts = {t.name: t.count for t in self.bag.topics.values()}
        print(f"coop_recorder: closed {self.bag_dir}: {sum(counts.values())} messages on "
              f"{len(counts)} topics", flush=True)
        return 0


def main(args=None):
    init(args)                  # SIGTERM as SIGINT: the context stays valid while the queues are drained
    try:
        node = RecorderNode()
    except (OSError, FileExistsError) as e:
        print(f"coop_recorder: cannot record: {e}", file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        sys.exit(1)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # a signal that shuts the context down in the middle of a callback (a
        # subscription being created, say) makes that callback raise: still close
        if rclpy.ok():
            raise
    status = node.close()
    node.destroy_node()
    rclpy.try_shutdown()
    sys.exit(status)


if __name__ == "__main__":
    main()
