"""Benchmark of studies (coop_study): one study planned by a plain loop
(plan_row per variant, nothing else), by the study runner in this process,
on 1 and 2 local workers and on a local Ray cluster (2 CPUs), side by side
in one run: plans per second, the scaling efficiency (rate / (workers x the
1-worker rate)) and each backend's overhead per plan against the plain loop.
Every backend's results.parquet must be bitwise the loop runner's.
Writes bench/results/study.json.

    python bench/bench_study.py
"""
from __future__ import annotations

import pathlib
import sys
import tempfile
import time

from coop_dynamics.loading import load_config
from coop_study.rows import plan_row
from coop_study.run import run
from coop_study.study import load_study

from benchio import write_results

ROOT = pathlib.Path(__file__).resolve().parents[1]
STUDY = ROOT / "config" / "studies" / "demo_goal_region.yaml"


def main() -> int:
    config = load_config(ROOT / "config")
    study = load_study(STUDY)
    n = len(study.variants)
    rows = []
    from threadpoolctl import threadpool_limits
    t0 = time.perf_counter()
    with threadpool_limits(limits=1):
        for v in study.variants:
            plan_row(config, study.base, study.keys, v)
    loop = time.perf_counter() - t0
    rows.append({"backend": "plain loop", "workers": 1, "wall_s": loop, "plans_per_s": n / loop})
    reference = None
    for label, kw, workers in (("runner, this process", {"workers": 1}, 1), ("local pool", {"workers": 2}, 2),
                               ("ray (local cluster)", {"ray": "local", "num_cpus": 2}, 2)):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            path = run(study, out, config=config, progress=False, **kw)
            wall = time.perf_counter() - t0
            data = path.read_bytes()
        reference = reference or data
        rows.append({"backend": label, "workers": workers, "wall_s": wall, "plans_per_s": n / wall,
                     "same_results_as_runner": data == reference})
    one = rows[1]["plans_per_s"]
    for r in rows:
        r["scaling_efficiency"] = r["plans_per_s"] / (r["workers"] * one)
        r["overhead_per_plan_s"] = (r["wall_s"] * r["workers"] - loop) / n
    print(f"{'backend':<24}{'workers':>8}{'wall s':>9}{'plans/s':>9}{'efficiency':>11}{'overhead/plan s':>16}")
    for r in rows:
        print(f"{r['backend']:<24}{r['workers']:>8}{r['wall_s']:>9.1f}{r['plans_per_s']:>9.2f}"
              f"{r['scaling_efficiency']:>11.2f}{r['overhead_per_plan_s']:>16.3f}")
    write_results("study", {"study": study.name, "variants": n, "cpus": 2, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
