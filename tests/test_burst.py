"""Issue 22's load: a client in a hurry, with the recorder running. A module
of its own: the suite's nodes it starts must be the only ones on the domain
(another planning node would answer the same service)."""

BURST_REQUESTS = 24


def test_a_burst_of_requests_loses_nothing_in_the_recording(tmp_path):
    """Requests back to back (long plans at fine sample periods, malformed
    ones mixed in) while the recorder runs: every plan's trajectories,
    dynamics and every per-sample stream message are in the recording
    (before the keep-all queues, 24 such requests lost 6 plans' dynamics
    and 12,469 stream messages)."""
    from coop_bringup import burst
    r = burst.run(BURST_REQUESTS, tmp_path, timeout=180.0)
    assert r.plans >= BURST_REQUESTS // 2 and r.refused == BURST_REQUESTS // 4
    assert r.expected_messages > 50_000             # the load is real: thousands of samples per topic
    assert r.missing_dynamics == [] and r.missing_trajectories == []
    assert r.incomplete_plans == [] and r.lost_messages == 0, r
