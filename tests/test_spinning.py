"""A client's executor spun in a background thread and stopped before its
context (coop_bringup.spinning, used by the demo's and the burst's
clients), with a real rclpy context on this run's private domain and a
timer keeping the executor busy. rclpy's ``Executor.shutdown`` returns
without waiting for the spinning thread (it sets its flag, then skips its
wait on the flag it has just set), so a context shut down right after it
can go while the thread builds its next wait set: "the given context is
not valid", raised in the burst client's spin thread on CI's run of
8ee6910. ``Spinning.stop`` joins the thread first."""
import os
import threading

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from coop_bringup.spinning import Spinning
from conftest import node_env

ROUNDS = 30


def _rounds(stop) -> tuple[int, list]:
    """(rounds whose spin thread was still alive once ``stop`` returned,
    the exceptions raised in the spin threads) over ROUNDS rounds, each a
    context, a node with a busy timer and its executor spun, stopped by
    ``stop(spinning)``, then the node and the context shut down."""
    os.environ.update({k: v for k, v in node_env().items() if k.startswith("ROS_")})
    alive, errors, hook = 0, [], threading.excepthook
    threading.excepthook = lambda args: errors.append(args.exc_value)
    try:
        for _ in range(ROUNDS):
            ctx = Context()
            rclpy.init(context=ctx)
            node = rclpy.create_node("coop_spinning_test", context=ctx)
            node.create_timer(1e-4, lambda: None)          # always work: a wait set after another
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            spinning = Spinning(ex)
            stop(spinning)
            alive += spinning.thread.is_alive()
            node.destroy_node()
            ctx.try_shutdown()
            spinning.thread.join(5.0)
    finally:
        threading.excepthook = hook
    return alive, errors


def test_stop_returns_once_the_spin_thread_has_ended():
    assert _rounds(lambda s: s.stop()) == (0, [])


def test_the_executors_own_shutdown_returns_while_its_thread_spins():
    """Why ``stop`` joins: after ``executor.shutdown()`` alone the thread
    is still running in some rounds (the window in which the context can
    go first)."""
    alive, _ = _rounds(lambda s: s.executor.shutdown())
    assert alive > 0
