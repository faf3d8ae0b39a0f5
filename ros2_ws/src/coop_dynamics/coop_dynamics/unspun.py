"""Subscriptions no executor spins: their messages wait in the DDS queue
until the node takes them (ROS layer).

An executor pays for every message it delivers: a turn of its wait over
every entity of its nodes (parameter services, timers, each subscription's
QoS event handlers), 0.6-1.2 ms of CPU per message on this suite's nodes
(idle CPU over message rate). With the simulation's four 250 Hz streams
that kept the recorder at 85 % of a core, the scene node at 30 % and the
planning node at 15 % while nothing moved (13 %, 6 % and 3 % unspun). Nodes that need a stream only now and then (the recorder
writes it in batches, the scene draws the newest joint state at its rate,
the planning node reads joint states when a request starts from them)
subscribe on a helper node that no executor spins, ``<node>_<suffix>`` in
the node's namespace, and ``take`` what is queued when they need it.

What waits is what the subscription's QoS history holds: keep-last N, the
N newest messages (DDS drops older ones, as state readers want); keep-all,
every message until it is taken (a reliable publisher waits for the reader
when the queue is full; nothing is dropped).
"""
from __future__ import annotations

import rclpy


def _never(*_):                       # a subscription needs a callback; no executor calls this one
    raise AssertionError("an unspun subscription's callback ran: its node was added to an executor")


class Unspun:
    """A helper node for ``parent``'s unspun subscriptions. It takes no
    command-line arguments of its own, so give it resolved topic names
    (``parent.resolve_topic_name``: the parent's remappings apply)."""

    def __init__(self, parent, suffix: str):
        self.node = rclpy.create_node(f"{parent.get_name()}_{suffix}", namespace=parent.get_namespace(),
                                      context=parent.context, use_global_arguments=False,
                                      start_parameter_services=False)

    def subscribe(self, msg_type, topic: str, qos, raw: bool = False):
        """A subscription whose messages wait until ``take``n."""
        return self.node.create_subscription(msg_type, topic, _never, qos, raw=raw)

    def close(self) -> None:
        self.node.destroy_node()


def take(sub, limit: int | None = None) -> list[tuple]:
    """The messages queued on ``sub``, oldest first, at most ``limit``: each
    (message or its CDR bytes, info), info with ``source_timestamp`` and
    ``received_timestamp`` (ns, the system clock)."""
    out = []
    with sub.handle:
        while limit is None or len(out) < limit:
            taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                break
            out.append(taken)
    return out
