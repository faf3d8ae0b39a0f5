"""One variant planned, as one row of the study's results.

Columns (deterministic: the same study gives bitwise the same rows on any
backend and worker count): ``id``; the varied keys (float64, NaN where an
explicit variant does not set one); ``success``; ``error`` (a
``coop_msgs/PlanError`` constant name, or the exception's type) and
``message``; ``T`` (s, NaN if none); ``criterion_value``; ``binding`` (the
limit that fixes T); ``partial``; ``peak_torque_ratio`` (largest
|torque| / limit of the closed-chain torques under the plan's load
distribution); ``max_internal_force`` (N); ``iterations``; ``evaluations``;
``min_clearance`` (m: the closest checked pair's distance, inf without
collision geometry) and ``closest_pair`` ("a | b").
Planning wall time goes to a separate ``timings`` record (it differs run to run).
"""
from __future__ import annotations

import math
import time

import numpy as np

from coop_dynamics.closed_chain import inverse_dynamics
from coop_planner.planner import Planner
from coop_planner.problem import PlanningError

from .variant import applied

def empty_row(variant, keys) -> dict:
    """A variant's row before it is planned (the values of a failure)."""
    row = {"id": variant.id, **{k: float(variant.values.get(k, math.nan)) for k in keys}}
    row.update(success=False, error="", message="", T=math.nan, criterion_value=math.nan, binding="",
               partial=False, peak_torque_ratio=math.nan, max_internal_force=math.nan, iterations=0,
               evaluations=0, min_clearance=math.nan, closest_pair="")
    return row


def dynamics_summary(chain, Q, Qd, Qdd, rule: str) -> dict:
    """Peak |torque| / limit and the largest internal force (N) of a motion's closed-chain dynamics."""
    dyn = inverse_dynamics(chain, Q, Qd, Qdd, rule=rule)
    return {"peak_torque_ratio": float(dyn.peak_ratio),
            "max_internal_force": max(float(np.linalg.norm(w[:, :3], axis=1).max()) for w in dyn.internal)}


def clearance_summary(distance: float, pair) -> dict:
    """The clearance columns of a plan: its closest pair's distance (m) and names."""
    return {"min_clearance": float(distance), "closest_pair": " | ".join(n for n in pair if n)}


def plan_row(config, base: dict, keys, variant) -> tuple[dict, dict]:
    """(row, timing) of one variant; never raises (a failure is a row)."""
    row = empty_row(variant, keys)
    t0 = time.perf_counter()
    try:
        cfg, req = applied(config, base, variant.values)
        planner = Planner(cfg)
        plan = planner.plan(req)
        row.update(success=True, T=float(plan.T), criterion_value=float(plan.cost), binding=plan.timing.binding,
                   partial=bool(plan.partial), iterations=int(plan.iterations), evaluations=int(plan.evaluations),
                   message=f"T = {plan.T:.4f} s", **clearance_summary(plan.min_clearance, plan.closest_pair),
                   **dynamics_summary(planner.chain(plan.system), plan.Q, plan.Qd, plan.Qdd, plan.distribution))
    except PlanningError as e:
        row.update(error=e.code, message=str(e))
    except Exception as e:             # a study goes on past any one variant
        row.update(error=type(e).__name__, message=str(e))
    return row, {"id": variant.id, "plan_time_s": time.perf_counter() - t0}
