"""A client's executor spun in a background thread, stopped before its context."""
from __future__ import annotations

import threading

STOP_WAIT = 5.0     # s: for the executor's callbacks and its thread at ``stop``


class Spinning:
    """``executor.spin()`` in a daemon thread until ``stop``, which shuts the
    executor down and joins the thread: call it before shutting the
    executor's context down. A context shut down under a spinning executor
    makes the thread raise as it builds its next wait set ("the given
    context is not valid"; seen in CI's burst test, where the client shut
    its context down right after ``executor.shutdown()`` returned)."""

    def __init__(self, executor):
        self.executor = executor
        self.thread = threading.Thread(target=executor.spin, daemon=True)
        self.thread.start()

    def stop(self, timeout: float = STOP_WAIT) -> None:
        self.executor.shutdown(timeout_sec=timeout)
        self.thread.join(timeout)
