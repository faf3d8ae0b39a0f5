"""The simulation node's report of falling behind its pace (coop_sim.node.Lag)."""
from coop_sim.node import Lag


class Log:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(("warning", text))

    def info(self, text):
        self.lines.append(("info", text))


def test_a_lag_is_warned_with_its_size_at_most_every_period_and_the_catch_up_said(monkeypatch):
    clock = [0.0]
    monkeypatch.setattr("coop_sim.node.time.monotonic", lambda: clock[0])
    lag, log = Lag(warn=0.05, every=5.0), Log()
    for t, behind in [(0.0, 0.01), (0.1, 0.2), (0.2, 0.4), (1.0, 0.3), (6.0, 0.1), (7.0, 0.0), (8.0, 0.01)]:
        clock[0] = t
        lag.update(behind, log)
    kinds = [k for k, _ in log.lines]
    assert kinds == ["warning", "warning", "info"]
    assert "0.200 s behind" in log.lines[0][1]          # the first lag past 0.05 s
    assert "0.400 s behind" in log.lines[1][1]          # the largest since the last warning
    assert "caught up" in log.lines[2][1]
