"""Matching: what it says as discovery goes on, and reading its counts back."""
from coop_dynamics.matching import Matching, last_counts


class Log:
    def __init__(self):
        self.lines = []

    def info(self, s):
        self.lines.append(s)

    def warning(self, s):
        self.lines.append("WARN " + s)


def test_it_says_when_every_name_is_matched_each_change_after_and_a_loss():
    counts = {"left": 0, "right": 0}
    log = Log()
    m = Matching(lambda: dict(counts), "matched on every arm", "none on {} any more")
    m.check(log)
    counts["left"] = 1
    m.check(log)
    assert log.lines == []                                   # not every name yet, nothing lost
    counts["right"] = 1
    m.check(log)
    m.check(log)                                             # no change: said once
    counts["right"] = 2
    m.check(log)
    counts["left"] = 0
    m.check(log)
    assert log.lines == ["matched on every arm (left: 1, right: 1)", "matched on every arm (left: 1, right: 2)",
                         "WARN none on left any more"]
    assert last_counts("\n".join(log.lines), "matched on every arm") == {"left": 1, "right": 2}
    assert last_counts("\n".join(log.lines), "matched") == {"left": 1, "right": 2}       # the line's start
    assert last_counts("nothing here", "matched on every arm") is None
