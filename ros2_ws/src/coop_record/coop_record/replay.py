"""Replay a recording on its original topics, with its original timing.

    python -m coop_record.replay <bag directory or .mcap> [--rate R] [--start-offset S]
        [--loop] [--topics REGEX ...] [--exclude REGEX ...] [--delay S]
        [--wait-for-subscribers S] [--hold S]

What ``ros2 bag play`` does for this suite's topics, on machines without
rosbag2: one publisher per recorded topic with the QoS the original
publishers offered (transient-local topics are latched again, so a node
started later still gets the last plan), the CDR bytes published as they
were recorded (no deserialising), spaced by the recorded log times divided by
``--rate``. ``/rosout`` and ``/parameter_events`` are not replayed unless
asked for. ``--wait-for-subscribers S`` waits (at most S s, after
``--delay``) until every replayed topic has at least one matched subscriber,
as ROS 1's ``rosbag play --wait-for-subscribers`` did: a fixed delay is a
guess that a loaded machine's discovery can outlast. Topics still without a
subscriber are named, and at the end the replay says how many messages went
out on a topic that had none. ``--hold`` keeps the latched publishers alive
after the last message (-1: until Ctrl-C). A recording that cannot be read gives a one-line
reason and exit status 2.
"""
from __future__ import annotations

import argparse
import re
import sys
import time

import yaml

from .reading import RecordingError, raw_messages

DEFAULT_EXCLUDE = [r"/rosout", r"/parameter_events"]


def qos_of(offered_yaml: str):
    """A publisher QoS from the recorded offered profiles (latched if they were)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    try:
        profiles = yaml.safe_load(offered_yaml) or []
    except yaml.YAMLError:
        profiles = []
    latched = bool(profiles) and all(p.get("durability") == "transient_local" for p in profiles)
    reliable = all(p.get("reliability", "reliable") == "reliable" for p in profiles)
    depth = max([int(p.get("depth", 0) or 0) for p in profiles] + [1 if latched else 100])
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def select(messages, include, exclude, start_offset: float):
    """The messages to replay: topic filters, then everything from
    ``start_offset`` s after the recording's first message."""
    inc = [re.compile(x) for x in include] if include else None
    exc = [re.compile(x) for x in exclude]
    out = [m for m in messages
           if (inc is None or any(r.fullmatch(m[0]) for r in inc)) and not any(r.fullmatch(m[0]) for r in exc)]
    out.sort(key=lambda m: m[2])
    if out and start_offset > 0:
        t0 = out[0][2] + int(start_offset * 1e9)
        out = [m for m in out if m[2] >= t0]
    return out


ACK_TIMEOUT = 5.0        # s a latched message waits for its subscribers before the next overwrites it
DRAIN_TIMEOUT = 10.0     # s the replay waits at its end for its subscribers to acknowledge every message


def publishers(node, msgs, log=print) -> tuple[dict, set]:
    """One publisher per topic of msgs (from ``select``) with the QoS its
    original publishers offered (None where the message type is not
    installed, said), and the latched topics (transient local, reliable).
    Created before the replay's ``--delay``, so that the subscribers are
    matched before the first message."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    from .recorder import message_class
    pubs, latched = {}, set()
    for topic, msgtype, _, _, qos in msgs:
        if topic not in pubs:
            cls = message_class(msgtype)
            if cls is None:
                log(f"replay: skipping {topic}: type {msgtype} is not installed")
                pubs[topic] = None
            else:
                profile = qos_of(qos)
                pubs[topic] = node.create_publisher(cls, topic, profile)
                if (profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                        and profile.reliability == ReliabilityPolicy.RELIABLE):
                    latched.add(topic)
    return pubs, latched


def wait_for_subscribers(pubs: dict, timeout: float, poll: float = 0.05) -> list[str]:
    """Wait at most timeout s until every publisher of pubs (from
    ``publishers``) has a matched subscriber; the topics still without one."""
    deadline = time.monotonic() + timeout
    while True:
        missing = sorted(t for t, p in pubs.items() if p is not None and p.get_subscription_count() == 0)
        if not missing or time.monotonic() >= deadline:
            return missing
        time.sleep(poll)


def drain(pubs: dict, timeout: float = DRAIN_TIMEOUT) -> list:
    """Wait at most ``timeout`` s until every matched subscriber of every
    publisher has acknowledged every message (reliable writers keep what
    is unacknowledged; a replay that ended at once took the tail of a
    stream with it: CI's run of e04baf8 lost 38 of 611 messages of a
    volatile stream into a loaded subscriber); the topics still waiting."""
    from rclpy.duration import Duration
    end = time.monotonic() + timeout
    return sorted(t for t, p in pubs.items() if p is not None and p.get_subscription_count() > 0
                  and not p.wait_for_all_acked(Duration(seconds=max(0.0, end - time.monotonic()))))


def play(pubs: dict, latched: set, msgs, rate: float, loop: bool, log=print, unheard: dict | None = None) -> int:
    """Publish msgs (from ``select``) on their ``publishers`` with their
    recorded spacing / rate. A latched topic keeps only its last message:
    before the next one is published, every matched subscriber must have
    acknowledged the previous one (at most ACK_TIMEOUT s; past that the
    replay says so), so a loaded subscriber does not lose plans that its own
    queue would have held. unheard, if given, counts per topic the messages
    published while the topic had no matched subscriber."""
    from rclpy.duration import Duration
    sent = 0
    while True:
        t_rec0, t_wall0 = msgs[0][2], time.monotonic()
        for topic, _, t, data, _ in msgs:
            due = t_wall0 + (t - t_rec0) * 1e-9 / rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if pubs[topic] is not None:
                if topic in latched and not pubs[topic].wait_for_all_acked(Duration(seconds=ACK_TIMEOUT)):
                    log(f"replay: {topic}: a subscriber has not acknowledged the previous message within "
                        f"{ACK_TIMEOUT:g} s; the next one replaces it")
                if unheard is not None and pubs[topic].get_subscription_count() == 0:
                    unheard[topic] = unheard.get(topic, 0) + 1
                pubs[topic].publish(data)        # raw CDR bytes
                sent += 1
        if not loop:
            return sent


def main(argv=None):
    ap = argparse.ArgumentParser(description="Replay a coop recording on its original topics")
    ap.add_argument("bag")
    ap.add_argument("--rate", type=float, default=1.0, help="playback speed factor (> 0)")
    ap.add_argument("--start-offset", type=float, default=0.0, help="s into the recording to start at")
    ap.add_argument("--loop", action="store_true")
    ap.add_argument("--topics", nargs="*", default=None, help="regular expressions of topics to replay (default all)")
    ap.add_argument("--exclude", nargs="*", default=DEFAULT_EXCLUDE, help="regular expressions of topics not to replay")
    ap.add_argument("--delay", type=float, default=0.5, help="s to wait for discovery before the first message")
    ap.add_argument("--wait-for-subscribers", type=float, default=0.0, metavar="S",
                    help="after --delay, wait at most S s until every replayed topic has a subscriber")
    ap.add_argument("--hold", type=float, default=0.0, help="s to keep latched publishers after the end (-1: until Ctrl-C)")
    args, ros_args = ap.parse_known_args(argv)
    if not args.rate > 0:
        print(f"replay: --rate must be > 0, got {args.rate}", file=sys.stderr)
        return 2
    if not (args.delay >= 0 and args.wait_for_subscribers >= 0):
        print(f"replay: --delay and --wait-for-subscribers must be >= 0 s, got {args.delay}, "
              f"{args.wait_for_subscribers}", file=sys.stderr)
        return 2
    try:
        msgs = select(list(raw_messages(args.bag)), args.topics, args.exclude, args.start_offset)
    except RecordingError as e:
        print(f"replay: {e}", file=sys.stderr)
        return 2
    if not msgs:
        print("replay: no message matches the topic filters", file=sys.stderr)
        return 2
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    rclpy.init(args=ros_args)
    node = rclpy.create_node("coop_replay")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        topics = sorted({m[0] for m in msgs})
        print(f"replay: {len(msgs)} messages on {len(topics)} topics at rate {args.rate:g}", flush=True)
        pubs, latched = publishers(node, msgs)
        time.sleep(args.delay)                   # discovery: the publishers exist, the subscribers match them
        if args.wait_for_subscribers > 0:
            missing = wait_for_subscribers(pubs, args.wait_for_subscribers)
            if missing:
                print(f"replay: no subscriber after {args.wait_for_subscribers:g} s on {', '.join(missing)}; "
                      f"playing anyway", flush=True)
        unheard = {}
        sent = play(pubs, latched, msgs, args.rate, args.loop, unheard=unheard)
        late = drain(pubs)
        if late:
            print(f"replay: {', '.join(late)}: a subscriber had not acknowledged every message "
                  f"{DRAIN_TIMEOUT:g} s after the last one; it may not get the rest", flush=True)
        print(f"replay: done, {sent} messages published", flush=True)
        for topic, n in sorted(unheard.items()):
            print(f"replay: {n} messages on {topic} went out while it had no subscriber", flush=True)
        end = time.monotonic() + (args.hold if args.hold >= 0 else float("inf"))
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
