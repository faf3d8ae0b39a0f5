"""``delivery.Publishing``'s rule, against a publisher that stands in for
DDS's acknowledgments (the nodes' tests run it on real DDS: a recorder
stopped with SIGSTOP, ``tests/test_dynamics_node.py``)."""
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile

from coop_dynamics.delivery import Publishing


class Publisher:
    """topic_name, qos_profile, publish; wait_for_all_acked: whether every
    published message is acknowledged (``acked``), recording each wait's timeout."""

    def __init__(self, topic, depth=1, history=HistoryPolicy.KEEP_LAST):
        self.topic_name, self.qos_profile = topic, QoSProfile(depth=depth, history=history)
        self.acked, self.sent, self.waits = True, [], []

    def publish(self, msg):
        self.sent.append(msg)
        self.acked = False

    def wait_for_all_acked(self, timeout):
        self.waits.append(timeout.nanoseconds * 1e-9)
        return self.acked


class Logger:
    def __init__(self):
        self.lines = []

    def warning(self, line):
        self.lines.append(line)


def test_a_full_history_waits_for_what_it_would_drop_and_names_it_if_it_must():
    log, pub = Logger(), Publisher("/t")
    out = Publishing(log, 2.0)
    out.ready("plan-1", [pub])                      # nothing held: no wait at all
    out.publish("plan-1", [(pub, "m1")])
    assert pub.waits == []
    pub.acked = True
    out.ready("plan-2", [pub])                      # acknowledged: the check does not wait
    out.publish("plan-2", [(pub, "m2")])
    assert pub.waits == [0.0] and log.lines == []
    out.ready("plan-3", [pub])                      # plan-2 not acknowledged: the check, then the wait
    assert pub.waits[1] == 0.0 and pub.waits[2] == pytest.approx(2.0, abs=0.1)
    assert len(log.lines) == 1 and log.lines[0].startswith("plan-2's messages on /t were not acknowledged")
    assert "plan-3's are published over them" in log.lines[0]


def test_a_deeper_history_waits_only_once_it_is_full_of_unacknowledged_plans():
    log, pub = Logger(), Publisher("/s", depth=3)
    out = Publishing(log, 1.0)
    for k in range(1, 4):                           # three unacknowledged fit: checks, no waits
        out.ready(f"plan-{k}", [pub])
        out.publish(f"plan-{k}", [(pub, k)])
    assert all(w == 0.0 for w in pub.waits)
    out.ready("plan-4", [pub])                      # the fourth would drop plan-1: waited for, named
    assert pub.waits[-1] == pytest.approx(1.0, abs=0.1) and log.lines and log.lines[0].startswith("plan-1's messages on /s")


def test_keep_all_never_waits_and_one_deadline_covers_every_publisher():
    log, keep_all = Logger(), Publisher("/k", history=HistoryPolicy.KEEP_ALL)
    a, b = Publisher("/a"), Publisher("/b")
    out = Publishing(log, 3.0)
    out.publish("plan-1", [(keep_all, 1), (a, 1), (b, 1)])
    out.ready("plan-2", [keep_all, a, b])
    assert keep_all.waits == []
    assert a.waits[-1] == pytest.approx(3.0, abs=0.1) and 0.0 <= b.waits[-1] <= a.waits[-1]         # what is left of the one deadline
    assert len(log.lines) == 1 and "on /a, /b were not acknowledged" in log.lines[0]
