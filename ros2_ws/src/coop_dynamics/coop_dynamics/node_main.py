"""How every coop node runs (ROS layer): build it, spin it, stop cleanly.

A node that cannot start (an invalid configuration or parameter: its
constructor raises ``ConfigError``, ``ValueError`` or ``SystemExit``) prints
one line naming the node and the reason and exits with status 2; Ctrl-C,
SIGTERM and an external shutdown end it with status 0, also when a take or a
publish races the shutdown (rclpy raises a RuntimeError there). SIGINT and
SIGTERM leave the context valid until the node has stopped (``init``), so
it can still wait for its last messages to be acknowledged
(``delivery.settle``). SIGUSR1
prints every thread's stack to stderr (the node's log) and goes on: what a
hung node was doing (the process helpers send it before they kill one)."""
from __future__ import annotations

import signal
import sys
import traceback

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions

from .blas import one_thread_from_now
from .system import ConfigError


def dump_stacks(signum=None, frame=None) -> None:
    """Every thread's Python stack on stderr, faulthandler's format
    ("Thread 0x..." then its frames, most recent first). A Python signal
    handler: it runs in the main thread holding the GIL, so the other
    threads' frames hold still while it reads them (faulthandler's all-thread
    dump reads them from the C handler without the GIL, and crashed a node
    mid-dump with SIGSEGV); a main thread blocked in C answers when that
    call returns (an executor waiting for work: at its next timer or
    message)."""
    out = []
    for ident, top in sys._current_frames().items():
        out.append(f"Thread 0x{ident:016x} (most recent call first):")
        out.extend(f'  File "{f.filename}", line {f.lineno} in {f.name}'
                   for f in reversed(traceback.extract_stack(top)))
        out.append("")
    sys.stderr.write("\n".join(out) + "\n")
    sys.stderr.flush()


def _interrupt(signum=None, frame=None):
    raise KeyboardInterrupt


def init(args=None) -> None:
    """``rclpy.init`` with SIGINT and SIGTERM both raising KeyboardInterrupt
    in the main thread and the context still valid until the node has
    stopped. rclpy's own handlers shut the context down at once, for both
    signals (also when KeyboardInterrupt follows): nothing published and not
    yet acknowledged could then be waited for, nothing queued taken. The
    main thread takes the signal when it next runs Python; an executor
    waiting for work does at its next timer (every coop node has one, 0.2 s
    at most). SIGINT raises also in a node started with it ignored (a
    background job)."""
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)


def run(factory, label: str, args=None, executor_factory=None, on_stop=None) -> None:
    """Run the node ``factory()`` makes until shutdown; ``executor_factory()``:
    the executor to spin it in (default: rclpy.spin); ``on_stop(node)``:
    called before it is destroyed."""
    signal.signal(signal.SIGUSR1, dump_stacks)
    one_thread_from_now()                # small matrices: BLAS threads only contend (``blas``)
    init(args)
    try:
        node = factory()
    except (SystemExit, ConfigError, ValueError) as e:
        print(f"{label}: {e}", flush=True)
        rclpy.try_shutdown()
        raise SystemExit(2)
    try:
        if executor_factory is None:
            rclpy.spin(node)
        else:
            executor = executor_factory()
            executor.add_node(node)
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        if rclpy.ok():
            raise
    finally:
        if on_stop is not None:
            on_stop(node)
        node.destroy_node()
        rclpy.try_shutdown()
