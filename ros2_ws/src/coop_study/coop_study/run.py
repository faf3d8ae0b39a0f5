"""Running a study: the variants not yet done, on a backend, into the store,
with a progress bar (plans done, failures, ETA) on stderr."""
from __future__ import annotations

import sys

from coop_dynamics.loading import load_config

from . import backends
from .store import Store
from .study import Study
from .variant import check_keys


def run(study: Study, out, workers: int = 1, ray: str | None = None, num_cpus: int | None = None,
        config=None, progress: bool = True, backend=None):
    """Plan every variant of ``study`` not yet in ``out`` and write the
    results; returns the path of results.parquet. ``ray``: None (local
    backend with ``workers``), "local" (a Ray cluster started here with
    ``num_cpus``) or a cluster address ("auto" for the running one);
    ``backend``: another iterator factory with the local backend's signature
    (the planning-node client)."""
    config = config or load_config()
    check_keys(study.keys, config, study.base["scenario"], study.source)
    store = Store(out, study)
    done = store.done()
    todo = [v for v in study.variants if v.id not in done]
    if ray is not None:
        results = backends.ray_backend(config, study.base, study.keys, todo, ray, num_cpus)
    elif backend is not None:
        results = backend(config, study.base, study.keys, todo)
    else:
        results = backends.local(config, study.base, study.keys, todo, workers)
    bar = _bar(len(study.variants), len(done), progress)
    failures = sum(1 for r in done.values() if not r["success"])
    try:
        for row, timing in results:
            store.add({**row, **{k: timing[k] for k in ("plan_time_s", "worker")}})
            failures += not row["success"]
            bar.update(1)
            bar.set_postfix(failures=failures, refresh=False)
    finally:
        store.flush()
        bar.close()
    return store.finish()


def _bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, unit="plan", file=sys.stderr, disable=not enabled,
                dynamic_ncols=True, desc="study")
