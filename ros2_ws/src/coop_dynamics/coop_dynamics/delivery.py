"""Publishing without overwriting what a subscriber has not received (ROS layer).

A keep-last publisher (``qos.LATCHED``: depth 1; ``qos.SUMMARIES``: 20)
holds its last messages for late joiners and for repairs: a reliable
subscriber that lost a message's fragments (a busy machine, a full
shared-memory queue) asks for them again, and gets them only while the
message is still in the publisher's history. Publishing into a full history
drops its oldest message whether or not every subscriber has acknowledged
it, so under load a subscriber (the recorder, the dynamics node, a client)
could miss a whole plan with nobody told. ``Publishing`` therefore waits,
before a publish would drop a message not known to be acknowledged, until
every reliable subscriber has acknowledged it, at most a timeout: past it,
it publishes anyway and logs which plan a subscriber may have missed, on
which topics. It waits only then: Fast DDS asks its subscribers for
acknowledgments at once when a publisher's history is full, otherwise every
3 s (its heartbeat period), so waiting for every publish would delay each
plan by up to 3 s. At the stop, ``settle`` waits for the last messages,
which the process would otherwise take with it.
"""
from __future__ import annotations

import collections
import time

from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy

STOP_WAIT = 5.0          # s: the longest a stopping node waits for its last messages' acknowledgments


def unacknowledged(publishers, timeout: float) -> list[str]:
    """Wait until every reliable subscriber of ``publishers`` has
    acknowledged all they published, ``timeout`` s at most in all (one
    deadline for the lot); the topics where some subscriber has not."""
    deadline = time.monotonic() + timeout
    late = []
    for pub in publishers:
        left = max(0.0, deadline - time.monotonic())
        if not pub.wait_for_all_acked(Duration(seconds=left)):
            late.append(pub.topic_name)
    return late


class Publishing:
    """Publishes each plan's messages, one per publisher: ``ready`` first
    (it waits, where a publish would drop a message from a full history
    that is not known to be acknowledged, ``timeout`` s at most for all the
    publishers together; past it, it warns, naming the plan that may be
    missed and where), then ``publish``."""

    def __init__(self, logger, timeout: float):
        self.logger, self.timeout = logger, timeout
        self.held: dict[str, collections.deque] = {}      # topic -> ids of the plans its history holds, oldest first
        self.unsure: dict[str, int] = {}                   # topic -> messages not known to be acknowledged

    def ready(self, plan_id: str, publishers) -> None:
        """Wait until ``publishers`` may publish ``plan_id`` over what they hold."""
        full = [p for p in publishers if self._would_drop_unsure(p)]
        late = unacknowledged(full, self.timeout)
        for p in full:
            if p.topic_name not in late:
                self.unsure[p.topic_name] = 0
        for previous in sorted({self.held[t][0] for t in late}):
            topics = ", ".join(t for t in late if self.held[t][0] == previous)
            self.logger.warning(f"{previous}'s messages on {topics} were not acknowledged by every reliable "
                                f"subscriber within {self.timeout:g} s; {plan_id}'s are published over them: "
                                f"a subscriber that fell behind may miss {previous} there")

    def publish(self, plan_id: str, messages) -> None:
        """Publish ``messages`` ((publisher, message) pairs) of ``plan_id`` (after ``ready``)."""
        for pub, msg in messages:
            pub.publish(msg)
            held = self.held.setdefault(pub.topic_name, collections.deque(maxlen=max(1, pub.qos_profile.depth)))
            held.append(plan_id)
            self.unsure[pub.topic_name] = self.unsure.get(pub.topic_name, 0) + 1

    def _would_drop_unsure(self, pub) -> bool:
        """Whether one more message on ``pub`` drops one not known to be
        acknowledged (a keep-last history that is full; checked without waiting)."""
        topic = pub.topic_name
        if pub.qos_profile.history == HistoryPolicy.KEEP_ALL or not self.unsure.get(topic):
            return False
        if pub.wait_for_all_acked(Duration(seconds=0)):
            self.unsure[topic] = 0
            return False
        return self.unsure[topic] >= pub.qos_profile.depth


def settle(node, publishers, timeout: float) -> None:
    """At the stop: wait for the last messages' acknowledgments (``timeout``
    s at most) and log the topics where some subscriber may miss them
    (after an external shutdown of the context nothing can be awaited: that
    is logged too)."""
    if not node.context.ok():
        node.get_logger().warning("stopped by a shutdown of the context: the last messages' acknowledgments "
                                  "were not awaited; a subscriber may miss them")
        return
    late = unacknowledged(publishers, timeout)
    if late:
        node.get_logger().warning(f"stopping with messages on {', '.join(late)} not acknowledged by every "
                                  f"reliable subscriber within {timeout:g} s: a subscriber may miss them")
