"""The transfer time of one shape, in closed form (method.md sec. 4).

A shape on a lambda grid (``problem.JointSamples``) runs in any T; its limits
make an admissible interval I_ad = [max(T_v, T_a, T_l), T_r] and the criterion
picks the best T in it analytically (``criteria.Criterion.optimal_T``). Kinematic mode
ignores the torque limits (the thesis's examples); the torque-based criteria
still use H and G.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import criteria
from .limits import Bound

BINDINGS = ("none", "velocity", "acceleration", "torque", "criterion", "torque_upper")


@dataclasses.dataclass(frozen=True)
class Timing:
    """The time scaling of one shape. T, cost: the optimum (nan / inf when
    infeasible); T_lo, T_hi: I_ad (s); t_v, t_a, t_l, t_r: the bounds from each
    limit (t_l = 0, t_r = inf without torque limits); binding: what fixes T
    (one of BINDINGS) and where."""
    feasible: bool
    reason: str
    T: float
    cost: float
    T_lo: float
    T_hi: float
    t_v: Bound
    t_a: Bound
    t_l: Bound
    t_r: Bound
    binding: str
    binding_detail: str
    S: np.ndarray | None = None


def _where(b: Bound, names, lam) -> str:
    if b.joint < 0:
        return ""
    return f"joint {names[b.joint]} at lambda {lam[b.sample]:.3f}"


def time_scale(s, limit_list: list, criterion: criteria.Criterion, joint_names=None) -> Timing:
    """Bounds, admissible set and optimal T of the shape ``s`` (JointSamples)
    under the velocity and acceleration limits of ``limit_list``
    (``limits.of``) and its torque limit where it has one; the best T in
    I_ad by ``criterion``."""
    names = joint_names or [f"column {j}" for j in range(s.Qp.shape[1])]
    by_name = {lim.name: lim for lim in limit_list}
    velocity = by_name["velocity"]
    t_v, t_a = velocity.bound(s), by_name["acceleration"].bound(s)
    t_l, t_r = Bound(0.0), Bound(math.inf)
    if "torque" in by_name:
        ti = by_name["torque"].interval(s)
        if not ti.feasible:
            reason = ti.reason
            for j, n in enumerate(names):
                reason = reason.replace(f"joint column {j} ", f"joint {n} ")
            return Timing(False, "torque limits: " + reason, math.nan, math.inf, math.inf, 0.0,
                          t_v, t_a, ti.lower, ti.upper, "none", "")
        t_l, t_r = ti.lower, ti.upper
    lower = max((t_v, t_a, t_l), key=lambda b: b.value)
    T_lo, T_hi = lower.value, t_r.value
    if not T_hi >= T_lo:
        return Timing(False, f"the torque limits need T <= {T_hi:.4g} s ({_where(t_r, names, s.lam)}) "
                      f"but the {('velocity', 'acceleration', 'torque')[[t_v, t_a, t_l].index(lower)]} "
                      f"limits need T >= {T_lo:.4g} s ({_where(lower, names, s.lam)})",
                      math.nan, math.inf, T_lo, T_hi, t_v, t_a, t_l, t_r, "none", "")
    if not T_lo > 0.0:
        return Timing(False, "no limit bounds T from below (the shape does not move the joints)",
                      math.nan, math.inf, T_lo, T_hi, t_v, t_a, t_l, t_r, "none", "")
    P = s.Qp / velocity.qd_max if criterion.uses_rates else None
    S = criterion.coefficients(s.lam, s.H, s.G, P)
    T = criterion.optimal_T(S, T_lo, T_hi)
    if T == T_lo:
        binding = ("velocity", "acceleration", "torque")[[t_v, t_a, t_l].index(lower)]
        detail = _where(lower, names, s.lam)
    elif T == T_hi:
        binding, detail = "torque_upper", _where(t_r, names, s.lam)
    else:
        binding, detail = "criterion", f"stationary point of {criterion.name} inside [{T_lo:.4g}, {T_hi:.4g}] s"
    return Timing(True, "", T, criterion.value(S, T), T_lo, T_hi, t_v, t_a, t_l, t_r,
                  binding, detail, S)
