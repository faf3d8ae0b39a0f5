"""The SQP's curvature of the mixed criteria, both ways: each request
planned with BFGS's model (``Defaults(curvature="bfgs")``) and with the
criterion's Gauss-Newton matrix (the default, ``Options.curvature``; planar
chains: ``planner._exchanges``), in one process, a warm-up and five plans
each; prints T, cost, iterations and the median planning time. Side by side
against an older revision: ``side_by_side.py``.

    python bench/gauss_newton.py [--moved N] SCENARIO[:CRITERION[:MODE]] ...

--moved N: instead, the request's goal moved MOVE_M in N seeded directions
(in the plane for planar chains), each goal planned once each way: per goal
both costs and times, then the relative cost changes' range and median and
both median times.

Measured (README, "Second-order information"): the planar time_torque rows
1.9-4.1x fewer iterations and 1.7-2.5x faster at the same cost (within 2e-5).
"""
import pathlib
import statistics
import sys
import time

import numpy as np

from bench_replan import pose
from coop_dynamics.loading import load_config
from coop_planner.planner import Defaults, Planner, PlanRequest

REPO = pathlib.Path(__file__).resolve().parents[1]
CURVATURES = ("bfgs", "gauss_newton")
MOVE_M = 0.02


def request_of(spec: str, **kw) -> PlanRequest:
    sc, cr, mo = (spec.split(":") + ["", ""])[:3]
    return PlanRequest(scenario=sc, criterion=cr or None, mode=mo or None, **kw)


def timed(planner: Planner, request: PlanRequest):
    t0 = time.perf_counter()
    plan = planner.plan(request)
    return plan, time.perf_counter() - t0


def preset(planners: dict, spec: str) -> None:
    request = request_of(spec)
    for curvature, planner in planners.items():
        planner.plan(request)
        runs = [timed(planner, request) for _ in range(5)]
        plan = runs[-1][0]
        print(f"{curvature:12s} {spec:36s} T {plan.T:.7f}  cost {plan.cost:.7f}  iterations {plan.iterations:3d}  "
              f"median {statistics.median(t for _, t in runs):.3f} s", flush=True)


def moved(planners: dict, spec: str, n: int) -> None:
    first = next(iter(planners.values()))
    s = first.settings(request_of(spec))
    planar = first.chain(s.scenario.system).system.planar
    start, goal = pose(s.start), pose(s.goal)
    rng = np.random.default_rng(1)
    rel, times = [], {c: [] for c in planners}
    for i in range(n):
        d = rng.normal(size=3)
        d[2] = 0.0 if planar else d[2]
        request = request_of(spec, start=start, goal=(tuple(np.add(goal[0], MOVE_M * d / np.linalg.norm(d))), goal[1]))
        got = {c: timed(p, request) for c, p in planners.items()}
        for c, (_, t) in got.items():
            times[c].append(t)
        (bfgs, tb), (gn, tg) = got["bfgs"], got["gauss_newton"]
        rel.append(gn.cost / bfgs.cost - 1)
        print(f"  {spec} goal {i}: cost {bfgs.cost:.7f} -> {gn.cost:.7f} ({rel[-1]:+.1e}), {tb:.3f} -> {tg:.3f} s",
              flush=True)
    print(f"{spec}, {n} goals moved {MOVE_M * 100:g} cm: cost change {min(rel):+.1e} .. {max(rel):+.1e} "
          f"(median {statistics.median(rel):+.1e}), median time {statistics.median(times['bfgs']):.3f} -> "
          f"{statistics.median(times['gauss_newton']):.3f} s", flush=True)


def main(args: list[str]) -> None:
    n = 0
    if "--moved" in args:
        i = args.index("--moved")
        n, args = int(args[i + 1]), args[:i] + args[i + 2:]
    if not args:
        raise SystemExit(__doc__)
    config = load_config(REPO / "config")
    planners = {c: Planner(config, Defaults(curvature=c)) for c in CURVATURES}
    for spec in args:
        moved(planners, spec, n) if n else preset(planners, spec)


if __name__ == "__main__":
    main(sys.argv[1:])
