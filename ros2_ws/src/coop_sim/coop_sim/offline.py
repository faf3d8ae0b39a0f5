"""Executing a planner's ``Plan`` in the simulation without ROS: what the
tests and the benchmark do (the node does the same from messages)."""
from __future__ import annotations

import time as _time

import numpy as np

from coop_dynamics.closed_chain import inverse_dynamics

from .controllers import Controllers, Gains, Tracking, default_gains, execute
from .follower import Trajectory
from .mjcf import SolverSettings
from .workcell import Workcell


def plan_trajectories(plan, start: float = 0.0, effort: list[np.ndarray] | None = None) -> list[Trajectory]:
    """One Trajectory per arm from a ``coop_planner.planner.Plan`` starting at
    ``start`` (s, simulated); feed-forward ``effort`` per arm (N.m at the
    plan's points), by default the plan's own (``Plan.effort``)."""
    E = plan.effort if effort is None else effort
    return [Trajectory(plan.t, Q, Qd, Qdd, None if E is None else E[a], start)
            for a, (Q, Qd, Qdd) in enumerate(zip(plan.Q, plan.Qd, plan.Qdd))]


def rule_torques(chain, plan, rule: str) -> list[np.ndarray]:
    """The closed-chain torques (per arm, N.m at the plan's points) under a load-distribution rule."""
    return inverse_dynamics(chain, plan.Q, plan.Qd, plan.Qdd, rule=rule).tau


def run_plan(chain, plan, gains_scale: float = 1.0, effort=None, frequency: float = 10.0,
             settings: SolverSettings = SolverSettings(), lead: float = 0.05) -> tuple[Tracking, float]:
    """Put the workcell at the plan's start, hold it ``lead`` s, execute the
    plan (PD gains ``default_gains(frequency)`` x ``gains_scale``; 0 = feed-forward
    only); returns the tracking and the wall time (s) of the run."""
    cell = Workcell(chain, settings)
    cell.set_state([Q[0] for Q in plan.Q])
    gains: Gains = default_gains(cell, frequency).scaled(gains_scale)
    ctl = Controllers(cell, gains)
    t0 = _time.perf_counter()
    tracking = execute(ctl, plan_trajectories(plan, lead, effort))
    return tracking, _time.perf_counter() - t0
