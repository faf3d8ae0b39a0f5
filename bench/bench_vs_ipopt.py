"""Planning time against IPOPT's own solve of the collocation (issue 16's
ratio target: planning <= 0.1 x IPOPT's wall time on the collocation
problem as ``collocation.py`` builds it, from the straight path, the NLP
built beforehand: a planner that plans many times builds its NLP once).

Per planar preset's defaults with a minimum-time collocation (not
vertical_3r_time_torque, whose default weighs torques too, nor
seed_example1_around_post: the collocation models no obstacle), and
seed_example2 and seed_example3 in dynamic mode (the issue names the
first, the planner benchmark reports both):
the planner's median of REPEATS plans of the request (one planner,
prepared, after a warm-up plan: a planning node's case), then IPOPT's own
``t_wall_total`` (``collocation.solve(..., ipopt=...)``) on each grid of
GRIDS from the straight object path (``bench_planner.straight_guess``),
and the ratios. N = 240 is ``collocation.py``'s default (the converged
reference's finest grid, ~4,000 variables on the 2-joint pairs); N = 60
(~1,000) the size of "IPOPT on ~1,000 variables" that the issue's figures
(0.3-1.0 s) match. Writes bench/results/vs_ipopt.json.

    python bench/bench_vs_ipopt.py
"""
from __future__ import annotations

import platform
import statistics
import time

import collocation
from bench_planner import straight_guess
from benchio import ROOT, write_results
from coop_dynamics.loading import load_config
from coop_planner.planner import Planner, PlanRequest

REPEATS = 5
GRIDS = (60, 240)
REQUESTS = [("demo", None), ("seed_example1", None), ("seed_example1_dynamic", None), ("seed_example2", None),
            ("seed_example2", "dynamic"), ("seed_example3", None), ("seed_example3", "dynamic")]


def plan_time(planner: Planner, request: PlanRequest) -> tuple:
    """(the plan, the median wall time of REPEATS plans after a warm-up)."""
    plan = planner.plan(request)
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        planner.plan(request)
        times.append(time.perf_counter() - t0)
    return plan, statistics.median(times)


def main() -> None:
    planner = Planner(load_config(ROOT / "config"))
    planner.prepare()
    rows = []
    for scenario, mode in REQUESTS:
        plan, plan_s = plan_time(planner, PlanRequest(scenario=scenario, mode=mode))
        guess = straight_guess(planner, plan)
        row = {"scenario": scenario, "mode": plan.mode, "T": plan.T, "plan_time_s": plan_s, "grids": []}
        for N in GRIDS:
            stats = {}
            T, _, status = collocation.solve(planner, guess, N=N, ipopt=stats)
            row["grids"].append({"N": N, "T": T, "status": status, "ipopt_s": stats["t_wall_total"],
                                 "iterations": stats["iter_count"], "ratio": plan_s / stats["t_wall_total"]})
        rows.append(row)
        print(f"{scenario:24s}{plan.mode:10s} plan {plan_s:.3f} s  " + "  ".join(
            f"N={g['N']}: IPOPT {g['ipopt_s']:.3f} s ({g['iterations']} it, {g['status']}), ratio {g['ratio']:.3f}"
            for g in row["grids"]), flush=True)
    write_results("vs_ipopt", {"machine": platform.node(), "repeats": REPEATS, "rows": rows})


if __name__ == "__main__":
    main()
