"""Cubic splines in normalised time lambda in [0, 1] with moving knots.

K interior knots sit at fixed lambda_k; their values are the decision
variables, the start and goal values are fixed (thesis 5.1.2, appendix E).
The abscissae are uniform, lambda_k = k / (K + 1) (the thesis's), or
``cosine``: lambda_k = (1 - cos(pi k / (K + 1))) / 2, closer together near
the ends. Why the option: the spline starts and ends at rest, so its speed
ramps up over the first segment and down over the last; where nothing
limits the acceleration (the seed presets) the optimum ramps at once, and
the time lost is about half an end segment (10 % with 4 uniform knots,
measured 8-12 %). Cosine abscissae shorten the end segments (0.7 % of lambda
with 8 knots). Clamped: zero end velocities. With ``zero_end_acceleration`` two
auxiliary knots at lambda_1 / 2 and (lambda_K + 1) / 2 take the values that
also make the end accelerations zero (the spline is linear in its values, so
they come from one 2 x 2 solve per coordinate). Built on scipy's CubicSpline.
"""
from __future__ import annotations

import functools

import numpy as np
from scipy.interpolate import CubicSpline

SPACINGS = ("uniform", "cosine")


def knot_lambdas(K: int, spacing: str = "uniform") -> np.ndarray:
    """The K + 2 knot abscissae from 0 to 1: uniform k/(K+1), or cosine
    (1 - cos(pi k/(K+1)))/2."""
    if spacing == "uniform":
        return np.linspace(0.0, 1.0, K + 2)
    if spacing == "cosine":
        lam = 0.5 * (1.0 - np.cos(np.pi * np.arange(K + 2) / (K + 1)))
        lam[0], lam[-1] = 0.0, 1.0
        return lam
    raise ValueError(f"unknown knot spacing {spacing!r}; spacings: {', '.join(SPACINGS)}")


def rest_to_rest(lam: np.ndarray) -> np.ndarray:
    """The path fraction at lambda of a motion from rest to rest at constant
    acceleration then deceleration: 2 lambda^2, then 1 - 2 (1 - lambda)^2.
    Knots placed along a path at these fractions make a shape that speeds
    up and slows down as a fast motion does; evenly placed (fraction =
    lambda), the clamped ends must reach the middle's speed within one
    segment."""
    lam = np.asarray(lam, float)
    return np.where(lam < 0.5, 2.0 * lam ** 2, 1.0 - 2.0 * (1.0 - lam) ** 2)


def _spline(lam, y):
    """Clamped (zero first derivative at both ends) spline through (lam, y)."""
    zero = np.zeros(y.shape[1:])
    return CubicSpline(lam, y, axis=0, bc_type=((1, zero), (1, zero)))


def moving_knot_spline(start, goal, knots, zero_end_acceleration: bool = False,
                       spacing: str = "uniform") -> CubicSpline:
    """Spline through start (d,), the interior knot values knots (K, d) and
    goal (d,), with zero end velocities (and accelerations if asked)."""
    start, goal = np.atleast_1d(np.asarray(start, float)), np.atleast_1d(np.asarray(goal, float))
    knots = np.asarray(knots, float).reshape(-1, start.size)
    lam = knot_lambdas(len(knots), spacing)
    y = np.vstack([start, knots, goal])
    if not zero_end_acceleration:
        return _spline(lam, y)
    la, lb = lam[1] / 2.0, (lam[-2] + 1.0) / 2.0
    lam_x = np.concatenate([[0.0, la], lam[1:-1], [lb, 1.0]])

    def with_aux(a, b):
        return _spline(lam_x, np.vstack([y[:1], a, y[1:-1], b, y[-1:]]))
    zero = np.zeros_like(start)
    base = with_aux(zero, zero)
    # sensitivities of the end accelerations to a unit auxiliary value
    # (the same for every coordinate: the spline is linear in its values)
    e = np.zeros((len(lam_x), 1))
    ea, eb = e.copy(), e.copy()
    ea[1], eb[-2] = 1.0, 1.0
    sa, sb = _spline(lam_x, ea), _spline(lam_x, eb)
    M = np.array([[sa(0.0, 2)[0], sb(0.0, 2)[0]], [sa(1.0, 2)[0], sb(1.0, 2)[0]]])
    rhs = -np.vstack([base(0.0, 2), base(1.0, 2)])
    a, b = np.linalg.solve(M, rhs)
    return with_aux(a, b)


def evaluate(spline: CubicSpline, lam: np.ndarray):
    """Values, first and second derivatives with respect to lambda: three (N, d) arrays."""
    return spline(lam), spline(lam, 1), spline(lam, 2)


def dense_grid(K: int, per_segment: int, spacing: str = "uniform") -> np.ndarray:
    """A lambda grid with ``per_segment`` intervals in each knot segment: it
    contains every knot (where the piecewise-linear second derivative peaks)."""
    lam = knot_lambdas(K, spacing)
    parts = [np.linspace(lam[i], lam[i + 1], per_segment + 1)[:-1] for i in range(len(lam) - 1)]
    return np.concatenate(parts + [[1.0]])


def basis(K: int, lam: np.ndarray, zero_end_acceleration: bool = False, spacing: str = "uniform"):
    """The spline is linear in its values y = (start, K knots, goal): returns
    B0, B1, B2 (N, K + 2) with c = B0 @ y, c' = B1 @ y, c'' = B2 @ y on the
    grid lam (for the search's hot path: one matrix product per shape)."""
    return evaluate(_basis_spline(K, zero_end_acceleration, spacing), np.asarray(lam, dtype=float))


@functools.lru_cache(maxsize=64)
def _basis_spline(K: int, zero_end_acceleration: bool, spacing: str) -> CubicSpline:
    """The K + 2 basis splines (the spline of each unit value) as one
    spline: built once per knot layout (scipy's CubicSpline setup costs 10x
    an evaluation), evaluated on every grid (read-only: shared by threads)."""
    eye = np.eye(K + 2)
    return moving_knot_spline(eye[0], eye[-1], eye[1:-1], zero_end_acceleration, spacing)
