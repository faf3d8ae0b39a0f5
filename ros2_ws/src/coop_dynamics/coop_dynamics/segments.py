"""Distances between line segments, vectorised (numpy).

A capsule is the set of points within its radius of a segment, a sphere
that of a point (a segment of length zero), so the signed distance of two
such bodies is the distance of their segments less both radii: what coal
computes for these pairs (its capsule and sphere solvers are closed form;
crossing segments give minus the radii's sum), here for many pairs and
samples in one call. The closest points by the clamped parameters of
Ericson, *Real-Time Collision Detection* (2005), sec. 5.1.9.
"""
from __future__ import annotations

import numpy as np

EPS = 1e-12          # m^2: a squared length below this is a point


def segment_distances(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """(...,) distance (m) between the segments p1-q1 and p2-q2, each (..., 3)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    b = np.einsum("...i,...i->...", d1, d2)
    c = np.einsum("...i,...i->...", d1, r)
    f = np.einsum("...i,...i->...", d2, r)
    point1, point2 = a <= EPS, e <= EPS
    a_, e_ = np.where(point1, 1.0, a), np.where(point2, 1.0, e)          # safe divisors
    denom = a * e - b * b                                                # >= 0; 0 where parallel
    # s on the first segment's line closest to the second's (any s where parallel), clamped
    s = np.clip((b * f - c * e) / np.where(denom > 0.0, denom, 1.0), 0.0, 1.0) * (denom > 0.0)
    t = (b * s + f) / e_
    # t beyond the second segment: clamp it, then s for that end
    s = np.where(t < 0.0, np.clip(-c / a_, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a_, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    # a point: the other segment's closest point to it
    s, t = (np.where(point2, np.clip(-c / a_, 0.0, 1.0), s), np.where(point2, 0.0, t))
    s, t = (np.where(point1, 0.0, s), np.where(point1, np.clip(f / e_, 0.0, 1.0) * ~point2, t))
    gap = (p1 + s[..., None] * d1) - (p2 + t[..., None] * d2)
    return np.sqrt(np.einsum("...i,...i->...", gap, gap))
