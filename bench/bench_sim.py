"""Benchmark of the simulated workcell (coop_sim): per preset, its default
plan executed in MuJoCo closed loop (joint PD at 10 Hz on the plan's
feed-forward) and feed-forward alone: tracking errors, saturated control
steps, and the real-time factor (simulated s per wall s of the control loop,
1 ms steps). Also the thesis's saturation case (seed_example1_dynamic under
the torque-optimal rule's torques). Writes bench/results/sim.json.

    python bench/bench_sim.py
"""
from __future__ import annotations

import os
import pathlib
import platform
import statistics
import sys

import numpy as np

from coop_dynamics.loading import load_config
from coop_planner.planner import PlanRequest, Planner
from coop_sim.offline import rule_torques, run_plan

from benchio import write_results

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPEATS = 3


def row(chain, plan, effort, label: str) -> dict:
    peak = max(float(np.abs(E / am.spec.limits("effort")).max()) for E, am in zip(effort, chain.arms))
    out = {"scenario": plan.scenario, "mode": plan.mode, "feed_forward": label, "T": plan.T,
           "peak_torque_ratio": peak}           # of the feed-forward torques, against the effort limits
    for name, scale in (("closed_loop", 1.0), ("feed_forward_only", 0.0)):
        walls = []
        for _ in range(REPEATS):
            tr, wall = run_plan(chain, plan, scale, effort)
            walls.append(wall)
        out[name] = {"object_position_m": tr.object_position, "object_orientation_rad": tr.object_orientation,
                     "joint_rad": max(tr.joint_error), "saturated_steps": tr.saturated, "steps": tr.steps}
        out[name]["real_time_factor"] = (tr.steps * 1e-3) / statistics.median(walls)
    return out


def main() -> int:
    config = load_config(ROOT / "config")
    planner = Planner(config)
    rows = []
    for name in sorted(config.scenarios):
        for mode in ([None, "dynamic"] if config.scenarios[name].plan.mode == "kinematic" else [None]):
            plan = planner.plan(PlanRequest(scenario=name, mode=mode))
            chain = planner.chain(plan.system)
            rows.append(row(chain, plan, rule_torques(chain, plan, plan.distribution), plan.distribution))
            if name == "seed_example1_dynamic":
                rows.append(row(chain, plan, rule_torques(chain, plan, "torque_optimal"), "torque_optimal"))
            r = rows[-1]
            print(f"{name:26s} {plan.mode:9s} {r['feed_forward']:15s} closed {1e3 * r['closed_loop']['object_position_m']:8.3f} mm "
                  f"ff-only {1e3 * r['feed_forward_only']['object_position_m']:8.3f} mm  sat "
                  f"{r['closed_loop']['saturated_steps']}/{r['closed_loop']['steps']}  rtf "
                  f"{r['closed_loop']['real_time_factor']:.1f}", flush=True)
    write_results("sim", {"machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
                          "timestep_s": 1e-3, "pd_frequency_hz": 10.0, "repeats": REPEATS, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
