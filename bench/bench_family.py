"""Where the planner's remaining gap to the optimum comes from (issue 23):
per dynamic planar preset and knot count K, the planner's T, the optimum of
its own spline family (``family.optimum``: the same knots, one time scale,
the internal wrench free at every sample, and with the planner's own squeeze
splines), and the converged collocation reference of
bench/results/planner.json (``T_collocation`` of the preset's minimum-time
row: the physical optimum for these limits).

    T / T_ref - 1 = (T / T_family - 1: what the search leaves)
                  + (T_family / T_ref - 1: what the family costs)   (to first order)

Every family optimum is re-evaluated by the numeric path (``family.check``:
pinocchio's dynamics) and its largest limit ratio stored. plan_time_s: median
of 3 seeds after a warm-up plan (the compiled evaluator loaded). Writes
bench/results/family.json.
"""
import json
import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import family  # noqa: E402
from benchio import write_results  # noqa: E402
from coop_dynamics.loading import load_config  # noqa: E402
from coop_planner.planner import Planner, PlanRequest  # noqa: E402

# (scenario, request overrides, knot counts)
CASES = [("demo", {}, (8, 12)), ("seed_example1_dynamic", {}, (8, 12)),
         ("seed_example2", {"mode": "dynamic"}, (8, 12)), ("seed_example3", {"mode": "dynamic"}, (12,))]
SQUEEZES = ("free", "spline")


def references() -> dict:
    """(scenario, mode) -> the converged collocation T of the benchmark's
    minimum-time rows without an added acceleration limit."""
    rows = json.loads((ROOT / "bench" / "results" / "planner.json").read_text())
    return {(r["scenario"], r["mode"]): r["T_collocation"] for r in rows
            if r["criterion"] == "min_time" and not r.get("acceleration_limit") and r.get("T_collocation")}


def main():
    config = load_config(ROOT / "config")
    refs = references()
    rows = []
    for scenario, kw, knots in CASES:
        for K in knots:
            planner = Planner(config)
            planner.plan(PlanRequest(scenario=scenario, knots=K, **kw))          # warm-up
            times, plans = [], []
            for seed in range(3):
                t0 = time.perf_counter()
                plans.append(planner.plan(PlanRequest(scenario=scenario, knots=K, seed=seed, **kw)))
                times.append(time.perf_counter() - t0)
            plan = plans[0]
            T_ref = refs[(scenario, plan.mode)]
            row = {"scenario": scenario, "mode": plan.mode, "knots": K, "knot_spacing": plan.knot_spacing,
                   "T": plan.T, "plan_time_s": statistics.median(times), "T_reference": T_ref,
                   "vs_reference": plan.T / T_ref - 1}
            for squeeze in SQUEEZES:
                r = family.optimum(planner, plan, squeeze=squeeze)
                worst = family.check(planner, plan, r)
                row[squeeze] = {"T_family": r["T"], "status": r["status"], "iterations": r["iterations"],
                                "solve_s": r["time_s"], "N": r["N"], "limit_ratio_max": max(worst.values()),
                                "family_vs_reference": r["T"] / T_ref - 1, "plan_vs_family": plan.T / r["T"] - 1}
            rows.append(row)
            f, s = row["free"], row["spline"]
            print(f"{scenario:<24}{plan.mode:<10}K {K:>2}  T {plan.T:.5f} ({100 * row['vs_reference']:.2f} %)  "
                  f"family free {f['T_family']:.5f} ({100 * f['family_vs_reference']:.2f} %)  "
                  f"spline squeeze {s['T_family']:.5f} ({100 * s['family_vs_reference']:.2f} %)  "
                  f"plan {row['plan_time_s']:.2f} s", flush=True)
            write_results("family", rows)


if __name__ == "__main__":
    main()
