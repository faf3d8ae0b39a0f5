"""The limits a plan keeps, one class per kind (method.md sec. 4).

A shape q(lambda) run in time T has qd = q' / T, qdd = q'' / T^2 and, with a
linear load distribution, normalised torques psi = H / T^2 + G. Each limit
of a shape (``problem.JointSamples`` on a lambda grid) is, per sample, a set
of rows A / T^2 + B <= 1 (``rows``: the search's epigraph is their
concatenation, in the order of ``of``'s list); ``ratios`` gives its use at T
against the limit (<= 1 holds; what the final grid's checks and the exchange
step look at); the velocity, acceleration and torque limits also bound T in
closed form over the grid (``bound`` / ``interval``: the admissible T is
their intersection, ``timescale``), each saying which joint and which sample
bind, so an infeasible shape can say why. Limits that do not scale with T
(the elbow's margin from the workspace's edge, the clearance) are rows with
A = 0. A new kind of limit is one more class with ``name``, ``rows`` and
``ratios`` (None where it does not scale with T), and, for the search's
exact constraint Jacobian, ``derivative(s, ds)``: its rows' derivatives
(dA, dB), each (N, M, 3 d), in the samples' local variables (c, c', c'')
from the fields' derivatives ``ds`` (``problem.derivatives``: Qp, Qpp, H,
G, elbow, each (N, columns, 3 d); clearance: a function giving (N, 3 d),
called only where needed: ``Search._clearance_derivative``); a limit
without it (or a shape without derivatives) has its rows differenced on
probes.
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


# -- the limits as classes: rows of the epigraph, ratios at T -------------------------------
class Velocity:
    """|q'_j| / T <= qd_max_j (rad/s): rows (q' / qd_max)^2 / T^2 <= 1."""
    name = "velocity"

    def __init__(self, qd_max: np.ndarray):
        self.qd_max = qd_max

    def bound(self, s) -> Bound:
        return velocity_bound(s.Qp, self.qd_max)

    def rows(self, s):
        return (s.Qp / self.qd_max) ** 2, np.zeros_like(s.Qp)

    def derivative(self, s, ds):
        dA = 2 * (s.Qp / self.qd_max ** 2)[:, :, None] * ds["Qp"]
        return dA, np.zeros_like(dA)

    def ratios(self, s, T: float) -> np.ndarray:
        return np.abs(s.Qp) / (self.qd_max * T)


class Acceleration:
    """|q''_j| / T^2 <= qdd_max_j (rad/s^2; inf: none): rows +-q'' / qdd_max
    of the limited joints."""
    name = "acceleration"

    def __init__(self, qdd_max: np.ndarray):
        self.qdd_max = qdd_max
        self.cols = np.flatnonzero(np.isfinite(qdd_max))

    def bound(self, s) -> Bound:
        return acceleration_bound(s.Qpp, self.qdd_max)

    def rows(self, s):
        a = s.Qpp[:, self.cols] / self.qdd_max[self.cols]
        return np.hstack([a, -a]), np.zeros((len(a), 2 * a.shape[1]))

    def derivative(self, s, ds):
        da = ds["Qpp"][:, self.cols] / self.qdd_max[self.cols, None]
        dA = np.concatenate([da, -da], axis=1)
        return dA, np.zeros_like(dA)

    def ratios(self, s, T: float) -> np.ndarray:
        return np.abs(s.Qpp) / (self.qdd_max * T * T)


class Torque:
    """|H / T^2 + G| <= 1 (torques normalised by their limits): rows +-H,
    +-G (the +H block first, then -H: ``row_jacobian.InternalColumns`` relies on it)."""
    name = "torque"

    def interval(self, s) -> TorqueInterval:
        return torque_interval(s.H, s.G)

    def rows(self, s):
        return np.hstack([s.H, -s.H]), np.hstack([s.G, -s.G])

    def derivative(self, s, ds):
        return (np.concatenate([ds["H"], -ds["H"]], axis=1), np.concatenate([ds["G"], -ds["G"]], axis=1))

    def ratios(self, s, T: float) -> np.ndarray:
        return np.abs(s.H / (T * T) + s.G)


class Elbow:
    """Planar arms keep each elbow ``margin`` (rad) from stretched or folded
    (the workspace's edge, a singularity): (cos elbow / cos margin)^2 <= 1."""
    name = "elbow"

    def __init__(self, margin: float):
        self.margin = margin

    def rows(self, s):
        if s.elbow is None:
            return None
        return np.zeros_like(s.elbow), (s.elbow / math.cos(self.margin)) ** 2

    def derivative(self, s, ds):
        if s.elbow is None:
            return None
        dB = 2 * (s.elbow / math.cos(self.margin) ** 2)[:, :, None] * ds["elbow"]
        return np.zeros_like(dB), dB

    def ratios(self, s, T: float) -> None:
        return None                     # does not scale with T

    def holds(self, s) -> bool:
        return s.elbow is None or not np.abs(s.elbow).max() > math.cos(self.margin)

    @property
    def reason(self) -> str:
        return (f"an arm comes within {math.degrees(self.margin):.0f} degrees of its stretched or folded "
                "configuration (the edge of its workspace)")


class Clearance:
    """Every checked pair keeps the problem's ``target`` (m; read at each
    call: a replan may widen it): 1 - (d - target) / margin <= 1, flat beyond
    target + margin (pairs that far do not shape a plan)."""
    name = "clearance"

    def __init__(self, problem):
        self.p = problem

    def rows(self, s):
        if s.clearance is None:
            return None
        p = self.p
        d = np.minimum(s.clearance, p.target + p.margin)[:, None]
        return np.zeros_like(d), 1.0 - (d - p.target) / p.margin

    def derivative(self, s, ds):
        if s.clearance is None:
            return None
        p = self.p
        near = s.clearance < p.target + p.margin          # the rows' flat part has no derivative
        if not near.any():
            dB = np.zeros((len(s.clearance), 1, ds["Qp"].shape[2]))
        else:
            dB = -(near[:, None] * ds["clearance"]() / p.margin)[:, None, :]
        return np.zeros_like(dB), dB

    def ratios(self, s, T: float) -> None:
        return None                     # does not scale with T


def of(problem, torque_limits: bool, elbow_margin: float) -> list:
    """The limits of a search on ``problem`` (anything with qd_max, qdd_max
    and, where it checks collisions, target and margin), in epigraph order."""
    out = [Velocity(problem.qd_max), Acceleration(problem.qdd_max)]
    if torque_limits:
        out.append(Torque())
    return out + [Elbow(elbow_margin), Clearance(problem)]
