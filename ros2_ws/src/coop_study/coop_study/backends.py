"""Where a study's variants are planned: in this process, on a local process
pool, or on Ray. Every backend yields (row, timing) pairs as variants finish
(in any order); rows do not depend on the backend (each variant is planned
by the same pure function on the same configuration and seed, with BLAS on
one thread everywhere: OpenBLAS's threaded kernels sum in another order, and
a multi-threaded process gave other last digits than Ray's single-threaded
workers).

- ``local(config, base, keys, variants, workers)``: ``workers`` = 1 plans in
  this process; more use a ``ProcessPoolExecutor`` (spawned processes, the
  configuration sent once to each).
- ``ray_backend(...)``: one Ray task per variant on the cluster ``address``
  (``"auto"`` = a running cluster, ``"local"`` = start one on this machine,
  ``num_cpus`` of it); the configuration goes into the object store once.
  Ray schedules, places, and retries tasks whose worker died
  (``max_retries``). Workers need the same installation (this venv, or the
  same packages and the same robot-model files where a system uses URDF).
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import socket

from .rows import plan_row

_CONFIG = None


def _init(config) -> None:
    global _CONFIG
    _CONFIG = config


def _row(config, base, keys, variant):
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=1):
        return plan_row(config, base, keys, variant)


def _worker_row(base, keys, variant):
    return _ray_row(_CONFIG, base, keys, variant)


def local(config, base: dict, keys, variants, workers: int = 1):
    """Plan ``variants`` here (workers = 1) or on a local process pool."""
    if workers <= 1:
        _init(config)
        for v in variants:
            yield _worker_row(base, keys, v)
        return
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init,
                                                initargs=(config,)) as pool:
        futures = [pool.submit(_worker_row, base, keys, v) for v in variants]
        try:
            for f in concurrent.futures.as_completed(futures):
                yield f.result()
        finally:
            for f in futures:
                f.cancel()


def ray_backend(config, base: dict, keys, variants, address: str = "auto", num_cpus: int | None = None,
                max_retries: int = 3):
    """Plan ``variants`` as Ray tasks; yields as they finish."""
    import ray
    started = not ray.is_initialized()
    if started:
        if address == "local":
            ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        cfg = ray.put(config)
        task = ray.remote(max_retries=max_retries)(_ray_row)
        pending = [task.remote(cfg, base, keys, v) for v in variants]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            yield ray.get(ready[0])
    finally:
        if started:
            ray.shutdown()


def _ray_row(config, base, keys, variant):
    """(row, timing) of one variant, the timing naming the worker (host:pid)."""
    row, timing = _row(config, base, keys, variant)
    timing["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row, timing
