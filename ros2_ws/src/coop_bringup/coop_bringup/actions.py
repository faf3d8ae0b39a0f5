"""Action-client requests sent from the thread that spins the client node.

rclpy's ActionClient (Jazzy, 7.1) sends a goal, result or cancel request and
only then registers the future that waits for its response, with no lock
between the two. When another thread spins the node, the response can be
taken in that gap; rclpy then drops it as unexpected and the future never
completes (a `make demo` run saw "the goal was not accepted" that way under
load). Sending the request from a callback of the spinning executor closes
the gap: the executor cannot take the response before the callback returns.
"""
from __future__ import annotations

import time

from rclpy.task import Future


def in_executor(node, request, timeout: float = 10.0) -> Future:
    """Call ``request()`` (which returns rclpy's future of a response) in a
    callback of the executor spinning ``node``; return that future. Raises
    TimeoutError if the executor does not run the callback in time."""
    sent = Future()

    def fire():
        timer.cancel()
        if sent.done():
            return
        try:
            sent.set_result(request())
        except Exception as e:          # handed to the caller, raised there
            sent.set_exception(e)
    timer = node.create_timer(0.0, fire)
    end = time.monotonic() + timeout
    while not sent.done() and time.monotonic() < end:
        time.sleep(0.002)
    node.destroy_timer(timer)
    if not sent.done():
        raise TimeoutError(f"the executor spinning {node.get_name()} did not run a callback within {timeout} s")
    return sent.result()


def send_goal(node, action, goal, feedback_callback=None) -> Future:
    """The future of the goal handle (``ActionClient.send_goal_async``)."""
    return in_executor(node, lambda: action.send_goal_async(goal, feedback_callback=feedback_callback))


def get_result(node, handle) -> Future:
    """The future of the result (``ClientGoalHandle.get_result_async``)."""
    return in_executor(node, handle.get_result_async)


def cancel(node, handle) -> Future:
    """The future of the cancel response (``ClientGoalHandle.cancel_goal_async``)."""
    return in_executor(node, handle.cancel_goal_async)
