"""Benchmark of warm starts (issue 16: a replanner's answer time): per
scenario, its default plan; then requests with the goal moved by OFFSETS
(m, DIRECTIONS seeded directions each, horizontal on planar systems),
each planned cold (the multi-start search) and warm from the default plan
(``Planner.plan(warm=...)``, what ``warm_start`` asks of the node),
alternately in one process. Per scenario and offset: medians of the
planning times both ways and of their per-request ratio, iterations, and
the warm plan's T against the cold one's (largest relative difference,
signed: positive = the warm plan is slower). A moved goal the planner
refuses (in collision, out of reach) is listed, not planned.
Writes bench/results/replan.json.

    python bench/bench_replan.py
"""
from __future__ import annotations

import platform
import statistics
import time

import numpy as np
from scipy.spatial.transform import Rotation

from coop_dynamics.loading import load_config
from coop_planner.planner import PlanRequest, Planner, PlanningError, WarmStart

from benchio import write_results

SCENARIOS = ["demo", "seed_example1_dynamic", "seed_example2", "seed_example3", "ur5_box_lift_turn",
             "baxter_box_transfer", "ur5_over_barrier"]
OFFSETS = [0.0, 0.01, 0.03]
DIRECTIONS = 3


def pose(X):
    return tuple(X[:3, 3]), tuple(Rotation.from_matrix(X[:3, :3]).as_quat())


def timed(planner: Planner, req: PlanRequest, warm=None):
    t0 = time.perf_counter()
    plan = planner.plan(req, warm=warm)
    return plan, time.perf_counter() - t0


def main():
    planner = Planner(load_config())
    rows = []
    for name in SCENARIOS:
        s = planner.settings(PlanRequest(scenario=name))
        planar = planner.chain(s.scenario.system).system.planar
        start, goal = pose(s.start), pose(s.goal)
        base = planner.plan(PlanRequest(scenario=name, start=start, goal=goal))
        warm = WarmStart.of(base)
        rng = np.random.default_rng(0)
        for offset in OFFSETS:
            got, refused = [], []
            for _ in range(DIRECTIONS if offset else 1):
                d = rng.normal(size=3)
                d[2] = 0.0 if planar else d[2]
                moved = (tuple(np.add(goal[0], offset * d / np.linalg.norm(d))), goal[1])
                req = PlanRequest(scenario=name, start=start, goal=moved)
                try:
                    cold, tc = timed(planner, req)
                except PlanningError as e:          # a goal the arms cannot take (in collision, out of reach)
                    refused.append(f"{e.code}: {e}")
                    continue
                hot, tw = timed(planner, req, warm)
                got.append((cold, tc, hot, tw))
            if not got:
                continue
            diffs = [h.T / c.T - 1.0 for c, _, h, _ in got]
            row = {"scenario": name, "goal_offset_m": offset, "requests": len(got), "refused_goals": refused,
                   "cold_plan_s": statistics.median(tc for _, tc, _, _ in got),
                   "warm_plan_s": statistics.median(tw for _, _, _, tw in got),
                   "time_ratio": statistics.median(tw / tc for _, tc, _, tw in got),
                   "cold_iterations": statistics.median(c.iterations for c, _, _, _ in got),
                   "warm_iterations": statistics.median(h.iterations for _, _, h, _ in got),
                   "T_cold": [c.T for c, _, _, _ in got], "T_warm": [h.T for _, _, h, _ in got],
                   "T_warm_vs_cold_worst": max(diffs, key=abs), "warm": [h.warm for _, _, h, _ in got]}
            rows.append(row)
            print(f"{name} goal +{offset * 100:.0f} cm: cold {row['cold_plan_s']:.3f} s ({row['cold_iterations']:.0f} it)"
                  f", warm {row['warm_plan_s']:.3f} s ({row['warm_iterations']:.0f} it), x{row['time_ratio']:.2f}; "
                  f"T warm/cold - 1 worst {row['T_warm_vs_cold_worst']:+.2e}", flush=True)
    write_results("replan", {"machine": platform.node(), "offsets_m": OFFSETS, "directions": DIRECTIONS,
                             "rows": rows})


if __name__ == "__main__":
    main()
