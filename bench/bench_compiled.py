"""Benchmark of the compiled evaluators (issue 16): per preset (planar:
``coop_dynamics.symbolic``; URDF arm pairs: ``symbolic_spatial``), the
default plan with the compiled closed chain and with the numeric path
(pinocchio per sample, finite-difference probes), planned alternately in
one run (medians of REPEATS): T both ways and the planning times with
their ratio; one shape's evaluation with its derivatives both ways (what a
search iteration costs outside the solver); and the one-off cost of each chain
structure's function (planar; per system for URDF arms, whose numbers are
constants of theirs): built and compiled into an empty cache, then loaded
from it. Writes bench/results/compiled.json.

    python bench/bench_compiled.py
"""
from __future__ import annotations

import os
import platform
import statistics
import tempfile
import time

import numpy as np

from coop_dynamics import symbolic, symbolic_spatial
from coop_dynamics.loading import load_config
from coop_planner.planner import PLANNING_RULE, Planner, PlanRequest

from benchio import write_results

REPEATS = 5
CASES = [("demo", {}), ("vertical_3r_time_torque", {}), ("seed_example1", {}), ("seed_example1_dynamic", {}),
         ("seed_example2", {}), ("seed_example2", {"mode": "dynamic"}), ("seed_example3", {}),
         ("seed_example3", {"mode": "dynamic"}), ("seed_example1_around_post", {}),
         ("ur5_box_lift_turn", {}), ("ur5_over_barrier", {}), ("baxter_box_transfer", {})]


def timed(planner: Planner, req: PlanRequest):
    t0 = time.perf_counter()
    plan = planner.plan(req)
    return plan, time.perf_counter() - t0


def evaluation_times(planner: Planner, req: PlanRequest, repeats: int = 50) -> float:
    """Median s of one shape evaluation with its derivatives (the search's
    ``evaluate`` + ``constraint_jacobian`` on a fresh shape each time, near
    the first evaluable initial shape)."""
    search = planner._search(planner.settings(req))
    x0 = next(x for x in search.candidates() if search.evaluate(x)[0] is not None)   # an evaluable shape
    rng = np.random.default_rng(0)
    walls = []
    for _ in range(repeats):
        x = np.clip(x0 + rng.normal(size=x0.shape) * 1e-3, 0.0, 1.0)
        t0 = time.perf_counter()
        s, t = search.evaluate(x)
        if s is not None:
            search.constraint_jacobian(x, t.T)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def build_costs(config) -> list[dict]:
    """Per chain structure: s to build and compile into an empty cache, s to
    load from the cache (both in this process, the loaded set emptied)."""
    out, seen = [], set()
    with tempfile.TemporaryDirectory() as tmp:
        old = os.environ.get("COOP_CACHE_DIR")
        os.environ["COOP_CACHE_DIR"] = tmp
        try:
            planner = Planner(config)
            for name, system in config.systems.items():
                chain = planner.chain(name)
                module = symbolic if system.planar else symbolic_spatial
                key = (symbolic.structure if system.planar else symbolic_spatial.key)(chain, PLANNING_RULE)
                if key in seen:
                    continue
                seen.add(key)
                module._LOADED.clear()
                t0 = time.perf_counter()
                module.compiled(chain, PLANNING_RULE)
                build = time.perf_counter() - t0
                module._LOADED.clear()
                t0 = time.perf_counter()
                module.compiled(chain, PLANNING_RULE)
                load = time.perf_counter() - t0
                out.append({"system": name, "structure": repr(key), "build_s": build, "load_s": load})
                print(f"{name}: build {build:.2f} s, load {load * 1e3:.1f} ms", flush=True)
        finally:
            symbolic._LOADED.clear()
            symbolic_spatial._LOADED.clear()
            if old is None:
                os.environ.pop("COOP_CACHE_DIR")
            else:
                os.environ["COOP_CACHE_DIR"] = old
    return out


def main():
    config = load_config()
    builds = build_costs(config)
    fast, slow = Planner(config), Planner(config, compiled=False)
    rows = []
    for name, kw in CASES:
        req = PlanRequest(scenario=name, **kw)
        fast.plan(req)                                   # loads the function (and warms the maps)
        walls = {"compiled": [], "numeric": []}
        for _ in range(REPEATS):                         # alternate: the machine's load hits both alike
            a, w = timed(fast, req)
            walls["compiled"].append(w)
            b, w = timed(slow, req)
            walls["numeric"].append(w)
        row = {"scenario": name, "mode": a.mode, "knots": a.knots, "T": a.T, "T_numeric": b.T,
               "T_relative_difference": a.T / b.T - 1.0, "iterations": a.iterations,
               "iterations_numeric": b.iterations,
               "plan_time_s": statistics.median(walls["compiled"]),
               "plan_time_numeric_s": statistics.median(walls["numeric"]),
               "evaluation_s": evaluation_times(fast, req), "evaluation_numeric_s": evaluation_times(slow, req)}
        row["speedup"] = row["plan_time_numeric_s"] / row["plan_time_s"]
        row["evaluation_speedup"] = row["evaluation_numeric_s"] / row["evaluation_s"]
        rows.append(row)
        print(f"{name} {a.mode}: T {a.T:.5f} (numeric {b.T:.5f}), plan {row['plan_time_s']:.3f} s vs "
              f"{row['plan_time_numeric_s']:.3f} s (x{row['speedup']:.2f}); one evaluation "
              f"{row['evaluation_s'] * 1e3:.2f} ms vs {row['evaluation_numeric_s'] * 1e3:.2f} ms "
              f"(x{row['evaluation_speedup']:.1f})", flush=True)
    write_results("compiled", {"machine": platform.node(), "repeats": REPEATS, "builds": builds, "rows": rows})


if __name__ == "__main__":
    main()
