"""Published points against a trajectory controller's interpolation (issue
17), per preset: the number of points, and the peaks over the limits of the
velocity and acceleration that joint_trajectory_controller's quintic through
them gives at 1 kHz (and of the linearly interpolated feed-forward efforts
on the squeezing preset), beside the same for points at the fixed 10 ms
period as published before. Adds the columns to the default rows of
bench/results/planner.json (seed 0: the same plans, bitwise). Targets:
interpolated velocity and acceleration within 0.5 % of the limits.
"""
import json
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "ros2_ws" / "src" / "coop_planner" / "test"))

from test_points import interpolation_ratios  # noqa: E402  (the test's independent quintic)
from benchio import write_results  # noqa: E402
from coop_dynamics.closed_chain import inverse_dynamics  # noqa: E402
from coop_dynamics.loading import load_config  # noqa: E402
from coop_planner.planner import Planner, PlanRequest, sample_times  # noqa: E402

EFFORT = {"seed_example1_dynamic"}       # feed-forward measured where the plan squeezes


def effort_ratio(planner, plan):
    """Peak |linear interpolation of the points' efforts| / limit, at 1 kHz."""
    chain = planner.chain(plan.system)
    tq = np.arange(0.0, plan.T, 1e-3)
    E = np.hstack(plan.effort)
    lin = np.stack([np.interp(tq, plan.t, E[:, j]) for j in range(E.shape[1])], axis=1)
    emax = np.concatenate([am.spec.limits("effort") for am in chain.arms])
    Q, Qd, Qdd, _ = planner.resample(plan, tq)
    need = np.hstack(inverse_dynamics(chain, Q, Qd, Qdd, rule=plan.distribution).tau)
    return float((np.abs(lin) / emax).max()), float((np.abs(lin - need) / emax).max())


def main():
    config = load_config(ROOT / "config")
    path = ROOT / "bench" / "results" / "planner.json"
    rows = json.loads(path.read_text())
    print(f"{'scenario':<26}{'points':>7}{'fixed':>7}{'v/lim':>8}{'a/lim':>8}{'fixed v':>9}{'fixed a':>9}{'effort':>8}")
    for r in rows:
        sc = config.scenarios[r["scenario"]]
        defaults = (r.get("acceleration_limit") is None and r["knots"] == sc.plan.knots and r["mode"] == sc.plan.mode
                    and r["criterion"] == sc.plan.criterion)
        if not defaults:
            continue
        planner = Planner(config)
        effort = r["scenario"] in EFFORT
        plan = planner.plan(PlanRequest(scenario=r["scenario"], effort=effort or None))
        assert plan.T == r["T"], (r["scenario"], plan.T, r["T"])
        ours = interpolation_ratios(planner, plan, plan.t, *(np.hstack(x) for x in (plan.Q, plan.Qd, plan.Qdd)))
        t = sample_times(plan.T, 0.01)
        Q, Qd, Qdd, _ = planner.resample(plan, t)
        fixed = interpolation_ratios(planner, plan, t, *(np.hstack(x) for x in (Q, Qd, Qdd)))
        r.update({"points": len(plan.t), "points_fixed_period": len(t),
                  "interp_velocity_ratio": ours["velocity"], "interp_acceleration_ratio": ours["acceleration"],
                  "interp_position_error": ours["position_error"],
                  "fixed_period_interp_velocity_ratio": fixed["velocity"],
                  "fixed_period_interp_acceleration_ratio": fixed["acceleration"]})
        if effort:
            r["interp_effort_ratio"], r["interp_effort_error"] = effort_ratio(planner, plan)
        print(f"{r['scenario']:<26}{r['points']:>7}{len(t):>7}{ours['velocity']:>8.4f}{ours['acceleration']:>8.4f}"
              f"{fixed['velocity']:>9.4f}{fixed['acceleration']:>9.4f}"
              f"{r.get('interp_effort_ratio', float('nan')):>8.4f}", flush=True)
    write_results("planner", rows)


if __name__ == "__main__":
    main()
