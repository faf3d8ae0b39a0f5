"""The SQP's curvature of the mixed criteria, both ways: each request
planned with BFGS's model (``Defaults(curvature="bfgs")``) and with the
criterion's Gauss-Newton matrix (the default, ``Options.curvature``; planar
chains: ``planner._exchanges``), in one process, a warm-up and five plans
each; prints T, cost, iterations and the median planning time. Side by side
against an older revision: ``side_by_side.py``.

    python bench/gauss_newton.py SCENARIO[:CRITERION[:MODE]] ...

Measured (README, "Second-order information"): the planar time_torque rows
1.9-4.1x fewer iterations and 1.7-2.5x faster at the same cost (within 2e-5).
"""
import pathlib
import statistics
import sys
import time

from coop_dynamics.loading import load_config
from coop_planner.planner import Defaults, Planner, PlanRequest

REPO = pathlib.Path(__file__).resolve().parents[1]


def main(specs: list[str]) -> None:
    config = load_config(REPO / "config")
    for spec in specs:
        sc, cr, mo = (spec.split(":") + ["", ""])[:3]
        request = PlanRequest(scenario=sc, criterion=cr or None, mode=mo or None)
        for curvature in ("bfgs", "gauss_newton"):
            planner = Planner(config, Defaults(curvature=curvature))
            planner.plan(request)
            times = []
            for _ in range(5):
                t0 = time.perf_counter()
                plan = planner.plan(request)
                times.append(time.perf_counter() - t0)
            print(f"{curvature:12s} {spec:36s} T {plan.T:.7f}  cost {plan.cost:.7f}  iterations {plan.iterations:3d}  "
                  f"median {statistics.median(times):.3f} s", flush=True)


if __name__ == "__main__":
    if not sys.argv[1:]:
        raise SystemExit(__doc__)
    main(sys.argv[1:])
