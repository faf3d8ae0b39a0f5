"""The first plan after start-up, in a fresh process (issue 16): what a
restarted planning node pays before its first answer, against the same
request planned again in that process.

    python bench/first_plan.py SCENARIO [--cache DIR]

Prints one JSON object: import_s (the planner's modules), setup_s (the
configuration loaded, a Planner made), first_plan_s (the first request:
the chain built, its compiled function loaded from the disk cache or built
into it, the plan), second_plan_s (the same request again), one_off_s =
first_plan_s - second_plan_s. ``--cache DIR`` sets COOP_CACHE_DIR (an empty
directory measures the build; by default the user's cache, as a node restart
finds it).
"""
import json
import os
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    scenario = argv[1]
    if "--cache" in argv:
        os.environ["COOP_CACHE_DIR"] = argv[argv.index("--cache") + 1]
    t0 = time.perf_counter()
    from coop_dynamics.loading import load_config
    from coop_planner.planner import Planner, PlanRequest
    t1 = time.perf_counter()
    planner = Planner(load_config(ROOT / "config"))
    t2 = time.perf_counter()
    first = planner.plan(PlanRequest(scenario=scenario))
    t3 = time.perf_counter()
    second = planner.plan(PlanRequest(scenario=scenario))
    t4 = time.perf_counter()
    assert first.T == second.T, (first.T, second.T)
    print(json.dumps({"scenario": scenario, "import_s": t1 - t0, "setup_s": t2 - t1, "first_plan_s": t3 - t2,
                      "second_plan_s": t4 - t3, "one_off_s": (t3 - t2) - (t4 - t3), "T": first.T}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
