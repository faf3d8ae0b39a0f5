"""Benchmark of the search's solver (issue 16): per planar preset, the
default plan with the SQP (``coop_planner.sqp``: SLSQP's method with DAQP for
its QPs, the default) and with scipy's SLSQP (the same method with its own
least-squares QP solver), planned alternately in one run (medians of
REPEATS): T both ways, iterations, planning times and their ratio, and the
time spent in the solver's QPs per iteration (the SQP's measured; SLSQP's
is its Fortran routine, which also updates its BFGS matrix and steps its line search). Spatial
presets too (their QPs are small; the ratio shows what the solver is worth
there). The SQP without its bound on T's steps (``Options.t_keep`` = 0,
which SLSQP has not): the same method both ways, the QP solver the only
difference. Writes bench/results/solver.json.

    python bench/bench_solver.py
"""
from __future__ import annotations

import platform
import statistics
import time

from scipy.optimize import _slsqp_py

from coop_dynamics.loading import load_config
from coop_planner import sqp
from coop_planner.planner import Defaults, Planner, PlanRequest

from bench_compiled import CASES, timed
from benchio import write_results

REPEATS = 5
SPATIAL = [("ur5_box_lift_turn", {}), ("baxter_box_transfer", {})]


class QPClock:
    """Wall time inside each solver's QP routine while active."""

    def __init__(self):
        self.s = 0.0
        self._wrapped = [(sqp, "_qp"), (_slsqp_py, "slsqp")]
        self._orig = [getattr(m, n) for m, n in self._wrapped]

    def __enter__(self):
        for (m, n), f in zip(self._wrapped, self._orig):
            setattr(m, n, self._timed(f))
        return self

    def __exit__(self, *exc):
        for (m, n), f in zip(self._wrapped, self._orig):
            setattr(m, n, f)

    def _timed(self, f):
        def run(*a, **k):
            t0 = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                self.s += time.perf_counter() - t0
        return run


def main():
    config = load_config()
    planners = {name: Planner(config, Defaults(solver=name, t_keep=0.0)) for name in ("sqp", "slsqp")}
    rows = []
    for name, kw in CASES + SPATIAL:
        req = PlanRequest(scenario=name, **kw)
        for p in planners.values():
            p.plan(req)                                  # compiled functions, URDFs and maps loaded
        walls, qp, plans = {k: [] for k in planners}, {k: [] for k in planners}, {}
        for _ in range(REPEATS):                         # alternate: the machine's load hits both alike
            for k, p in planners.items():
                with QPClock() as clock:
                    plans[k], w = timed(p, req)
                walls[k].append(w)
                qp[k].append(clock.s / max(plans[k].iterations, 1))
        a, b = plans["sqp"], plans["slsqp"]
        row = {"scenario": name, "mode": a.mode, "knots": a.knots, "T": a.T, "T_slsqp": b.T,
               "T_relative_difference": a.T / b.T - 1.0, "iterations": a.iterations, "iterations_slsqp": b.iterations,
               "plan_time_s": statistics.median(walls["sqp"]), "plan_time_slsqp_s": statistics.median(walls["slsqp"]),
               "qp_per_iteration_s": statistics.median(qp["sqp"]),
               "qp_per_iteration_slsqp_s": statistics.median(qp["slsqp"])}
        row["speedup"] = row["plan_time_slsqp_s"] / row["plan_time_s"]
        rows.append(row)
        print(f"{name} {a.mode}: T {a.T:.5f} (SLSQP {b.T:.5f}), {a.iterations} / {b.iterations} iterations, plan "
              f"{row['plan_time_s']:.3f} s vs {row['plan_time_slsqp_s']:.3f} s (x{row['speedup']:.2f}); QP per "
              f"iteration {row['qp_per_iteration_s'] * 1e3:.2f} ms vs {row['qp_per_iteration_slsqp_s'] * 1e3:.2f} ms",
              flush=True)
    write_results("solver", {"machine": platform.node(), "repeats": REPEATS, "rows": rows})


if __name__ == "__main__":
    main()
