"""An executor for a node whose requests run long and whose topics run fast
(ROS layer).

The planning node answers a request in 0.1-5 s while joint states come in at
100-500 Hz (the simulation publishes 250 Hz), and it must answer BUSY and
take cancels while it plans. rclpy's MultiThreadedExecutor (Jazzy, 7.1.x)
cannot take such a stream: a callback handed to its thread pool stays in the
executor's list of in-progress tasks until a worker starts it, and the spin
thread yields and re-submits it, without waiting, in that window, holding the
GIL that the worker needs to start (ros2/rclpy#1452, fixed in Rolling by
ros2/rclpy#1547). Measured here with a 6-joint JointState at 460 Hz: 463/s
taken on a SingleThreadedExecutor, 17/s on a MultiThreadedExecutor(4) (whose
publisher in the same process then managed 28/s); the planning node held
joint states 0.1-3 s old against its 0.5 s max_state_age, and every other
callback of the node paid the same (its timer, its parameter services).
The planning node now takes its joint states on a helper node's own thread
(``coop_planner.joint_states``); this executor keeps its requests and its
other callbacks apart.

``RequestExecutor`` runs the callbacks of entities in a
``ReentrantCallbackGroup`` (the requests: a service, an action server) and
the tasks created on it (an action's execute callback) on a thread pool, and
every other callback (subscriptions, timers of the default, mutually
exclusive group) inline on the spin thread, as the SingleThreadedExecutor
does. After handing a task to the pool it waits until a worker has started
it, so a task is submitted once and the spin thread waits for work instead
of spinning. What a pooled callback raised is raised on the spin thread at
its next turn, as both rclpy executors do.
"""
from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ConditionReachedException, Executor, ShutdownException, TimeoutException

START_WAIT = 5.0          # s: longest wait for a worker to start a submitted task (then go on)


def pooled(entity) -> bool:
    """Whether a ready callback runs on the pool: a task created on the
    executor (no entity) or an entity of a reentrant callback group."""
    return entity is None or isinstance(entity.callback_group, ReentrantCallbackGroup)


class RequestExecutor(Executor):
    """Requests on ``num_threads`` workers, everything else inline (module
    docstring)."""

    def __init__(self, num_threads: int = 4, *, context=None) -> None:
        super().__init__(context=context)
        self._pool = ThreadPoolExecutor(num_threads, thread_name_prefix="request")
        self._running = []                     # pooled tasks not yet seen done

    def _spin_once_impl(self, timeout_sec=None, wait_condition=lambda: False) -> None:
        self._raise_finished()
        try:
            handler, entity, _ = self.wait_for_ready_callbacks(timeout_sec, None, wait_condition)
        except (ShutdownException, TimeoutException, ConditionReachedException):
            return
        if not pooled(entity):
            handler()
            handler.result()                   # raise what the callback raised
            return
        started = threading.Event()

        def work():
            started.set()
            handler()
        self._pool.submit(work)
        self._running.append(handler)
        started.wait(START_WAIT)               # until handler.executing(): never yielded again

    def _raise_finished(self) -> None:
        done = [h for h in self._running if h.done()]
        self._running = [h for h in self._running if not h.done()]
        for h in done:
            h.result()

    def spin_once(self, timeout_sec=None) -> None:
        self._spin_once_impl(timeout_sec)

    def spin_once_until_future_complete(self, future, timeout_sec=None) -> None:
        future.add_done_callback(lambda _: self.wake())
        self._spin_once_impl(timeout_sec, future.done)

    def shutdown(self, timeout_sec=None) -> bool:
        done = super().shutdown(timeout_sec)
        self._pool.shutdown(wait=False, cancel_futures=True)
        return done
