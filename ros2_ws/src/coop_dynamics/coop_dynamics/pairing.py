"""Pairing a plan's per-arm trajectories and its summary (no rclpy).

The dynamics node receives each plan as one JointTrajectory per arm and a
PlanSummary, on separate topics, in any order; all three carry the plan's
start time as header stamp, the key that joins them. A ``Pairing`` holds the
plans still waiting and says, as messages arrive and time passes, which are
complete (with the system, scenario and plan id they resolve to) and which
are given up (with the reason the node publishes).

Waits count from when the node last stopped being busy (``idle``): a message
that sat in a queue while a long plan was computed and streamed has not
waited. Times are seconds of a monotonic clock, given by the caller.
"""
from __future__ import annotations

import dataclasses

from .system import Config

SUMMARIES_KEPT = 64          # recent summaries kept for plans whose trajectories come later


@dataclasses.dataclass
class Pending:
    """A plan waiting: since (s), its trajectories by arm, the first one's header."""
    since: float
    msgs: dict
    header: object


@dataclasses.dataclass(frozen=True)
class Resolved:
    """What a complete pair is: system ('' when no system has its arms),
    scenario, plan id; warning: a note for the log ('' if none)."""
    system: str
    scenario: str
    plan_id: str
    warning: str = ""


class Pairing:
    """Plans waiting for their partner trajectory or their summary.

    config: the systems and scenarios; rule: the node's load-distribution
    rule; default_scenario: assumed when a plan's summary never comes;
    timeout (s): an unpaired trajectory is given up after it; summary_wait
    (s): how long a pair waits for its summary; max_pending: most plans
    missing a partner (the oldest is given up beyond it)."""

    def __init__(self, config: Config, rule: str, default_scenario: str, timeout: float, summary_wait: float,
                 max_pending: int):
        self.config, self.rule, self.default_scenario = config, rule, default_scenario
        self.timeout, self.summary_wait, self.max_pending = timeout, summary_wait, max_pending
        self.pending: dict[tuple, Pending] = {}
        self.summaries: dict[tuple, object] = {}
        self.idle_since = 0.0

    def idle(self, now: float) -> None:
        """The node is free again (it has computed or published something long)."""
        self.idle_since = now

    def waited(self, entry: Pending, now: float) -> float:
        """s a pending plan has waited while the node was free to take its other messages."""
        return now - max(entry.since, self.idle_since)

    def add_summary(self, key: tuple, summary) -> None:
        self.summaries[key] = summary
        while len(self.summaries) > SUMMARIES_KEPT:
            self.summaries.pop(next(iter(self.summaries)))

    def add_trajectory(self, key: tuple, arm: str, msg, now: float) -> list[tuple]:
        """Take one arm's trajectory; returns the plans given up to make
        room, as (key, Pending, reason)."""
        dropped = []
        entry = self.pending.get(key)
        if entry is None:
            # the bound is on plans still missing a partner (complete pairs only wait for their
            # summary, which is queued behind them when a burst arrives while the node streams)
            unpaired = [k for k, e in self.pending.items() if len(e.msgs) < 2]
            if len(unpaired) >= self.max_pending:
                oldest = min(unpaired, key=lambda k: self.pending[k].since)
                dropped.append((oldest, self.pending.pop(oldest), "dropped: too many unpaired plans waiting"))
            entry = self.pending[key] = Pending(now, {}, msg.header)
        entry.msgs[arm] = msg
        return dropped

    def take(self, now: float) -> tuple[list[tuple], list[tuple]]:
        """The plans ready now and those given up: ([(key, Pending,
        Resolved)], [(key, Pending, reason)]); both leave the pairing."""
        ready, given_up = [], []
        for key in list(self.pending):
            entry = self.pending[key]
            if len(entry.msgs) >= 2:
                resolved = self.resolve(key, now)
                if resolved is not None:
                    ready.append((key, self.pending.pop(key), resolved))
            elif self.waited(entry, now) > self.timeout:
                given_up.append((key, self.pending.pop(key), f"unpaired: only {list(entry.msgs)}'s trajectory "
                                                               f"arrived within {self.timeout:.1f} s"))
        return ready, given_up

    def resolve(self, key: tuple, now: float) -> Resolved | None:
        """What a pair is, or None to wait for its summary."""
        summary = self.summaries.get(key)
        if summary is not None and summary.scenario in self.config.scenarios:
            warning = ""
            # torque_qp keeps the limits wherever any distribution can; another rule only its own plans
            if summary.distribution_rule not in ("", self.rule) and self.rule != "torque_qp":
                warning = (f"plan {summary.plan_id} keeps its torque limits under rule {summary.distribution_rule}; "
                           f"this node distributes by {self.rule}, so its torques may exceed them")
            return Resolved(self.config.scenarios[summary.scenario].system, summary.scenario, summary.plan_id,
                            warning)
        arms = set(self.pending[key].msgs)
        candidates = [n for n, s in self.config.systems.items() if set(s.arm_names) == arms]
        if not candidates:
            return Resolved("", "", "")
        if self.waited(self.pending[key], now) < self.summary_wait:
            return None                  # the summary travels on another topic: give it time
        default = self.config.scenarios[self.default_scenario]
        system = default.system if default.system in candidates else candidates[0]
        scenario = self.default_scenario if default.system == system else ""
        return Resolved(system, scenario, stamp_id(key))

    def named(self, key: tuple, plan_id: str = "", scenario: str = "") -> tuple[str, str]:
        """(plan id, scenario) to publish for a plan: the given ones, else its
        summary's, else an id made of its stamp."""
        summary = self.summaries.get(key)
        return (plan_id or (summary.plan_id if summary else stamp_id(key)),
                scenario or (summary.scenario if summary else ""))


def stamp_id(key: tuple) -> str:
    """The plan id of a plan without a summary: its stamp."""
    return f"stamp-{key[0]}.{key[1]:09d}"
