"""Small dense linear algebra on one BLAS thread.

The suite's matrices are small (tens to a few thousand rows, a few dozen
columns): OpenBLAS's threads cannot speed them up, and on a machine whose
cores are busy (the other nodes, a CI run) its threads contend: a
(360, 12) x (12, 512) product took 10.4 ms on two threads against 0.42 ms
on one on this 2-core machine with another process busy, and a `demo` plan
0.61 s against 0.38 s. One thread also makes the last digits independent
of the machine's core count (threaded kernels sum in another order).
"""
from __future__ import annotations

import contextlib
import threading

_LOCK = threading.Lock()
_CONTROLLER = None


def one_thread() -> contextlib.AbstractContextManager:
    """A context in which BLAS runs on one thread (threadpoolctl; the
    process's setting, restored on exit). 0.03 ms to enter and leave."""
    global _CONTROLLER
    with _LOCK:
        if _CONTROLLER is None:
            from threadpoolctl import ThreadpoolController
            _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api="blas")


def one_thread_from_now() -> None:
    """BLAS on one thread for the rest of the process (every node's main)."""
    one_thread().__enter__()
