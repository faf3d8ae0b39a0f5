"""What a recording holds of each plan, against what the plan implies.

For every ``ClosedChainDynamics`` message of a recording (status OK), the
dynamics node publishes one message per sample on each per-sample stream:
``<ns>/<arm>/joint_states`` and ``<ns>/<arm>/grasp_wrench`` per arm, and
``<ns>/object/wrench``, stamped at the plan's start + t. ``plan_streams``
counts the recorded stream messages of each plan by those stamps, so a
plan whose streams were cut short shows with the topics and the counts.
"""
from __future__ import annotations

import dataclasses

from coop_dynamics import names
from coop_msgs.msg import ClosedChainDynamics

from .reading import decoded

def stream_topics(arms, namespace: str = names.NAMESPACE) -> list[str]:
    """The per-sample stream topics of a plan of these arms (the dynamics
    node running in ``namespace``)."""
    full = [names.arm_stream(a, kind) for a in arms for kind in ("joint_states", "grasp_wrench")]
    return [names.moved(t, namespace) for t in full + [names.OBJECT_WRENCH]]


@dataclasses.dataclass
class PlanStreams:
    """One plan's samples and what the recording holds of its streams."""
    plan_id: str
    samples: int
    recorded: dict[str, int]          # topic -> messages of this plan

    @property
    def expected(self) -> int:
        return self.samples * len(self.recorded)

    @property
    def missing(self) -> int:
        return sum(self.samples - n for n in self.recorded.values())


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def plan_streams(path, dynamics_topic: str = names.DYNAMICS,
                 namespace: str = names.NAMESPACE) -> list[PlanStreams]:
    """Every successfully computed plan of a recording, in recorded order,
    with the count of its stream messages per topic."""
    plans = [m for _, _, m in decoded(path, {dynamics_topic}) if m.status == ClosedChainDynamics.STATUS_OK]
    topics = sorted({t for m in plans for t in stream_topics([a.arm for a in m.arms], namespace)})
    owner = {}                                        # (topic, stamp ns) -> plan index
    for i, m in enumerate(plans):
        start = _ns(m.header.stamp)
        stamps = [start + int(round(t * 1e9)) for t in m.time_from_start]
        for topic in stream_topics([a.arm for a in m.arms], namespace):
            owner.update({(topic, s): i for s in stamps})
    counts = [dict.fromkeys(stream_topics([a.arm for a in m.arms], namespace), 0) for m in plans]
    for topic, _, msg in decoded(path, set(topics)):
        i = owner.get((topic, _ns(msg.header.stamp)))
        if i is not None:
            counts[i][topic] += 1
    return [PlanStreams(m.plan_id, len(m.time_from_start), c) for m, c in zip(plans, counts)]
