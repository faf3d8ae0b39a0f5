"""Saying when every endpoint of a set has a matched peer, and when one has
none again (DDS discovery is pairwise and takes its time: a trajectory
published on a volatile topic before its publisher has matched a controller's
subscription is never received, so a client that plans right after start-up
waits for these lines on both sides). No rclpy: the nodes pass their counts
and their logger."""
from __future__ import annotations

import re
from typing import Callable


class Matching:
    """counts() -> {name: matched peers}; matched: the line said when every
    count is above 0, again whenever a count changes then (the counts
    appended: ``last_counts`` reads them back); lost: the warning when one
    falls to 0 again, formatted with the names that have none."""

    def __init__(self, counts: Callable[[], dict[str, int]], matched: str, lost: str):
        self.counts, self.matched_line, self.lost_line = counts, matched, lost
        self.last: dict[str, int] | None = None

    def check(self, logger) -> None:
        """Log a change (call it periodically, e.g. from a 0.2 s timer)."""
        counts = self.counts()
        if counts == self.last:
            return
        was = self.last is not None and all(c > 0 for c in self.last.values())
        self.last = counts
        if all(c > 0 for c in counts.values()):
            logger.info(f"{self.matched_line} ({', '.join(f'{n}: {c}' for n, c in counts.items())})")
        elif was:
            logger.warning(self.lost_line.format(", ".join(n for n, c in counts.items() if c == 0)))


def last_counts(log: str, matched: str) -> dict[str, int] | None:
    """The counts of the last line (``Matching``) that starts with
    ``matched`` in a node's log, None if there is none yet."""
    found = re.findall(re.escape(matched) + r"[^(\n]* \(([^)]*)\)", log)
    if not found:
        return None
    return {name: int(c) for name, c in (item.split(": ") for item in found[-1].split(", "))}
