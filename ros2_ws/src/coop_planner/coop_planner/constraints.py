"""Limits turned into bounds on the transfer time T of one shape (method.md sec. 4).

A shape q(lambda) run in time T has qd = q' / T, qdd = q'' / T^2 and, with a
linear load distribution, normalised torques psi = H / T^2 + G. Each kind of
limit gives an interval of admissible T, found in closed form over a lambda
grid; the admissible set is their intersection. Each function also says which
joint and which sample bind, so an infeasible shape can say why.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class Bound:
    """A bound on T (s) and where it comes from: joint column and grid index."""
    value: float
    joint: int = -1
    sample: int = -1


def velocity_bound(Qp: np.ndarray, qd_max: np.ndarray) -> Bound:
    """T >= T_v = max_j max_lambda |q'_j| / qd_max_j (thesis 5.16, corrected)."""
    r = np.abs(Qp) / qd_max
    k, j = np.unravel_index(int(np.argmax(r)), r.shape)
    return Bound(float(r[k, j]), int(j), int(k))


def acceleration_bound(Qpp: np.ndarray, qdd_max: np.ndarray) -> Bound:
    """T >= T_a = max_j sqrt(max_lambda |q''_j| / qdd_max_j) (thesis 5.18,
    corrected); joints without an acceleration limit (inf) do not bind."""
    r = np.abs(Qpp) / qdd_max
    k, j = np.unravel_index(int(np.argmax(r)), r.shape)
    return Bound(math.sqrt(float(r[k, j])), int(j), int(k))


@dataclasses.dataclass(frozen=True)
class TorqueInterval:
    """Admissible T from the torque limits: [lower, upper] (upper may be inf);
    empty when ``feasible`` is False, with ``joint``/``sample`` of the first
    (grid) entry that no T can satisfy, or of the two that conflict."""
    lower: Bound
    upper: Bound
    feasible: bool
    reason: str = ""


def torque_interval(H: np.ndarray, G: np.ndarray) -> TorqueInterval:
    """Every (sample, joint) needs -1 <= H u + G <= 1 with u = 1 / T^2 > 0: an
    interval of u each; intersect them. Where |G| > 1 gravity alone exceeds
    the limit and some inertia must help: that bounds T from above."""
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (-1.0 - G) / H
        b = (1.0 - G) / H
    lo = np.where(H > 0, a, np.where(H < 0, b, np.where(np.abs(G) <= 1.0, -np.inf, np.inf)))
    hi = np.where(H > 0, b, np.where(H < 0, a, np.where(np.abs(G) <= 1.0, np.inf, -np.inf)))
    k_lo = np.unravel_index(int(np.argmax(lo)), lo.shape)
    k_hi = np.unravel_index(int(np.argmin(hi)), hi.shape)
    u_lo, u_hi = max(float(lo[k_lo]), 0.0), float(hi[k_hi])
    if not u_hi > u_lo:
        if u_hi <= 0.0 or not np.isfinite(u_hi):
            k = k_hi
            reason = (f"joint column {k[1]} at grid sample {k[0]}: gravity alone needs "
                      f"{abs(G[k]):.3f} x its torque limit and no motion can relieve it")
        else:
            reason = (f"torque limits conflict: joint column {k_lo[1]} at sample {k_lo[0]} needs T <= "
                      f"{1 / math.sqrt(max(u_lo, 1e-300)):.4g} s, joint column {k_hi[1]} at sample "
                      f"{k_hi[0]} needs T >= {1 / math.sqrt(u_hi):.4g} s")
        return TorqueInterval(Bound(math.inf), Bound(0.0), False, reason)
    lower = Bound(0.0 if math.isinf(u_hi) else 1.0 / math.sqrt(u_hi), int(k_hi[1]), int(k_hi[0]))
    upper = Bound(math.inf if u_lo <= 0.0 else 1.0 / math.sqrt(u_lo), int(k_lo[1]), int(k_lo[0]))
    return TorqueInterval(lower, upper, True)
