"""The criteria and their optimal transfer time in closed form (method.md sec. 4;
thesis 1.54-1.62, 5.24-5.42).

With psi = H / T^2 + G (normalised torques) and p = q' / qd_max, over the
admissible interval I_ad = [T_lo, T_hi]:

- minimum time: F = T, optimum T_lo;
- time + torque, mu in (0, 1): F = mu T + (1-mu)/2 int_0^T sum psi^2 dt
  = S1 T + S2 / T^3 + S3 / T;
- time + torque + power, alpha in [0, 1]:
  F = mu T + (1-mu)/2 int_0^T sum [alpha psi^2 + (1-alpha) (psi qd/qd_max)^2] dt
  = S1 T + S2 / T^5 + S3 / T^3 + S4 / T.

Integrals over lambda use the trapezoidal rule on the evaluation grid.
"""
from __future__ import annotations

import math

import numpy as np

NAMES = ("min_time", "time_torque", "time_torque_power")


def integrands(name: str, H, G, P=None, mu: float = 0.5, alpha: float = 0.5):
    """The S coefficients as constants plus integrals over lambda:
    S = const + int_0^1 dens(lambda) d lambda, dens (N, len(S)) summed over
    joints (the search differentiates them sample by sample)."""
    if name == "min_time":
        return np.array([1.0]), np.zeros((len(H) if H is not None else 0, 1))
    if name == "time_torque":
        dens = np.stack([(1 - mu) / 2 * np.sum(G * G, axis=1), (1 - mu) / 2 * np.sum(H * H, axis=1),
                         (1 - mu) * np.sum(H * G, axis=1)], axis=1)
        return np.array([mu, 0.0, 0.0]), dens
    if name == "time_torque_power":
        P2 = P * P
        dens = np.stack([alpha * (1 - mu) / 2 * np.sum(G * G, axis=1),
                         (1 - mu) * (1 - alpha) / 2 * np.sum(P2 * H * H, axis=1),
                         (1 - mu) * (alpha / 2 * np.sum(H * H, axis=1) + (1 - alpha) * np.sum(P2 * H * G, axis=1)),
                         (1 - mu) * (alpha * np.sum(H * G, axis=1) + (1 - alpha) / 2 * np.sum(P2 * G * G, axis=1))],
                        axis=1)
        return np.array([mu, 0.0, 0.0, 0.0]), dens
    raise ValueError(f"unknown criterion {name!r}; criteria: {', '.join(NAMES)}")


def trapezoid_weights(lam: np.ndarray) -> np.ndarray:
    """w with int f = sum_k w_k f_k (trapezoidal rule on the grid lam)."""
    d = np.diff(lam)
    w = np.zeros(len(lam))
    w[:-1] += d / 2
    w[1:] += d / 2
    return w


def coefficients(name: str, lam, H, G, P=None, mu: float = 0.5, alpha: float = 0.5) -> np.ndarray:
    """The S coefficients of a criterion: F(T) = sum_i S_i T^(e_i) with
    exponents EXPONENTS[name]. H, G, P: (N, n) arrays on the grid lam;
    integrals over lambda by the trapezoidal rule."""
    const, dens = integrands(name, H, G, P, mu, alpha)
    if name == "min_time":
        return const
    return const + trapezoid_weights(lam) @ dens


EXPONENTS = {"min_time": (1,), "time_torque": (1, -3, -1), "time_torque_power": (1, -5, -3, -1)}


def value(name: str, S: np.ndarray, T: float) -> float:
    """F(T) of a criterion with coefficients S."""
    return float(sum(s * T**e for s, e in zip(S, EXPONENTS[name])))


def _stationary(name: str, S: np.ndarray) -> list[float]:
    """Positive stationary points of F(T)."""
    if name == "time_torque":
        S1, S2, S3 = S
        return [math.sqrt((S3 + math.sqrt(S3 * S3 + 12 * S1 * S2)) / (2 * S1))] if S2 > 0 else []
    if name == "time_torque_power":
        S1, S2, S3, S4 = S
        # dF/dT = 0  <=>  S1 u^3 - S4 u^2 - 3 S3 u - 5 S2 = 0, u = T^2
        roots = np.roots([S1, -S4, -3 * S3, -5 * S2])
        return [math.sqrt(r.real) for r in roots if abs(r.imag) < 1e-12 * max(1.0, abs(r)) and r.real > 0]
    return []


def optimal_T(name: str, S: np.ndarray, T_lo: float, T_hi: float = math.inf) -> float:
    """The T in [T_lo, T_hi] that minimises F: compare F at the admissible
    stationary points and at the finite ends of the interval."""
    if not T_hi >= T_lo:
        raise ValueError(f"empty admissible interval [{T_lo}, {T_hi}]")
    if name == "min_time":
        return T_lo
    cands = [T for T in _stationary(name, S) if T_lo <= T <= T_hi]
    cands += [T for T in (T_lo, T_hi) if math.isfinite(T) and T > 0]
    return min(cands, key=lambda T: value(name, S, T))
