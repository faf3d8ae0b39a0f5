"""Benchmark of collision checking (issue 18): per scenario with collision
geometry, its default plan with the clearance kept and with every geometry
ignored, planned alternately in one run (medians of REPEATS): T both ways,
planning time both ways and their ratio, the closest pair and its distance
on the final grid; for an obstacle scenario also T and planning time
without its obstacles (planned in the same alternation).
Writes bench/results/collision.json.

    python bench/bench_collision.py
"""
from __future__ import annotations

import dataclasses
import platform
import statistics
import time

from coop_dynamics.loading import load_config

from coop_dynamics.system import Config
from coop_planner.planner import PlanRequest, Planner

from benchio import write_results

REPEATS = 3
SCENARIOS = ["demo", "vertical_3r_time_torque", "seed_example1", "seed_example1_dynamic", "seed_example1_around_post",
             "ur5_box_lift_turn", "baxter_box_transfer", "ur5_over_barrier"]


def timed(planner: Planner, scenario: str):
    t0 = time.perf_counter()
    plan = planner.plan(PlanRequest(scenario=scenario))
    return plan, time.perf_counter() - t0


def main():
    config = load_config()
    on, off = Planner(config), Planner(config, check_collisions=False)
    rows = []
    for name in SCENARIOS:
        sc = config.scenarios[name]
        free = (Planner(Config(config.systems, {**config.scenarios, name: dataclasses.replace(sc, environment=())}))
                if sc.environment else None)              # the scenario's own obstacles removed, checking on
        walls = {"on": [], "off": [], "free": []}
        for _ in range(REPEATS):                          # alternate: the machine's load hits all alike
            plan, w = timed(on, name)
            walls["on"].append(w)
            plan_off, w = timed(off, name)
            walls["off"].append(w)
            if free is not None:
                plan_free, w = timed(free, name)
                walls["free"].append(w)
        row = {"scenario": name, "T": plan.T, "T_no_collision_checking": plan_off.T,
               "plan_time_s": statistics.median(walls["on"]),
               "plan_time_no_collision_checking_s": statistics.median(walls["off"]),
               "clearance": plan.clearance, "min_clearance": plan.min_clearance,
               "closest_pair": list(plan.closest_pair), "obstacles": [o.name for o in
                                                                    config.systems[sc.system].environment
                                                                    + sc.environment]}
        row["time_ratio"] = row["plan_time_s"] / row["plan_time_no_collision_checking_s"]
        if free is not None:
            row["T_without_its_obstacles"] = plan_free.T
            row["plan_time_without_its_obstacles_s"] = statistics.median(walls["free"])
            row["time_ratio_to_without_its_obstacles"] = row["plan_time_s"] / row["plan_time_without_its_obstacles_s"]
        rows.append(row)
        print(f"{name}: T {row['T']:.4f} s (unchecked {row['T_no_collision_checking']:.4f}), plan "
              f"{row['plan_time_s']:.2f} s vs {row['plan_time_no_collision_checking_s']:.2f} s "
              f"(x{row['time_ratio']:.2f}), closest {row['closest_pair']} {row['min_clearance']:.4f} m", flush=True)
    write_results("collision", {"machine": platform.node(), "repeats": REPEATS, "rows": rows})


if __name__ == "__main__":
    main()
