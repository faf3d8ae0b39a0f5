"""Closed-chain inverse dynamics throughput, samples per second, per preset.

For each preset system: a smooth 500-sample closed-chain trajectory, and the
whole-trajectory inverse dynamics (pinocchio per sample, batched numpy for the
grasp matrix and the load distribution) timed over several runs; the median
is reported. Targets: >= 20,000 samples/s for planar presets (issue 3),
>= 2,000 samples/s for the spatial URDF presets (issue 8). torque_qp (the
dynamics node's default) costs what torque_optimal does where those torques
fit the limits (the smooth trajectories); where they do not, one LP and one
SLSQP per sample: the last row times it on a plan that squeezes
(seed_example1_dynamic, 500 samples, most of them at a torque limit).
Writes bench/results/dynamics.json.
"""
import pathlib
import statistics
import time

import numpy as np

from coop_dynamics import trajectories
from coop_dynamics.closed_chain import inverse_dynamics
from coop_dynamics.model import build_chain
from coop_dynamics.loading import load_config
from coop_planner.planner import Planner, PlanRequest

from benchio import write_results

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENARIOS = {"seed_example1": 1.0, "seed_example2": 1.0, "seed_example3": 0.4, "demo": 1.0,
             "ur5_box_lift_turn": 1.0, "baxter_box_transfer": 1.0}
SAMPLES, RUNS = 500, 9


def _row(name, chain, rule, Qs, Qd, Qdd) -> dict:
    times = []
    for _ in range(RUNS):
        t0 = time.perf_counter()
        inverse_dynamics(chain, Qs, Qd, Qdd, rule=rule)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    return {"scenario": name, "system": chain.system.name, "rule": rule, "samples": len(Qs[0]),
            "runs": RUNS, "median_s": med, "samples_per_s": len(Qs[0]) / med,
            "spread": (max(times) - min(times)) / med}


def main():
    config = load_config(ROOT / "config")
    rows = []
    for name, reach in SCENARIOS.items():
        chain = build_chain(config.system_of(name))
        _, _, _, _, Qs, Qd, Qdd = trajectories.smooth_trajectory(chain, config.scenarios[name], N=SAMPLES,
                                                                 reach=reach)
        for rule in ("torque_optimal", "min_norm", "torque_qp"):
            rows.append(_row(name, chain, rule, Qs, Qd, Qdd))
    planner = Planner(config)
    plan = planner.plan(PlanRequest(scenario="seed_example1_dynamic"))
    Qs, Qd, Qdd, _ = planner.resample(plan, np.linspace(0.0, plan.T, SAMPLES))
    rows.append(_row("seed_example1_dynamic plan", planner.chain(plan.system), plan.distribution, Qs, Qd, Qdd))
    print(f"{'scenario':<28}{'rule':<16}{'samples':>8}{'median ms':>11}{'samples/s':>11}{'spread':>8}")
    for r in rows:
        print(f"{r['scenario']:<28}{r['rule']:<16}{r['samples']:>8}{r['median_s'] * 1e3:>11.2f}"
              f"{r['samples_per_s']:>11.0f}{r['spread']:>8.2f}")
    write_results("dynamics", rows)


if __name__ == "__main__":
    main()
