"""The criteria and their optimal transfer time in closed form (method.md sec. 4;
thesis 1.54-1.62, 5.24-5.42), one class per criterion.

With psi = H / T^2 + G (normalised torques) and p = q' / qd_max, over the
admissible interval I_ad = [T_lo, T_hi]:

- minimum time: F = T, optimum T_lo;
- time + torque, mu in (0, 1): F = mu T + (1-mu)/2 int_0^T sum psi^2 dt
  = S1 T + S2 / T^3 + S3 / T;
- time + torque + power, alpha in [0, 1]:
  F = mu T + (1-mu)/2 int_0^T sum [alpha psi^2 + (1-alpha) (psi qd/qd_max)^2] dt
  = S1 T + S2 / T^5 + S3 / T^3 + S4 / T.

Every criterion is F(T) = sum_i S_i T^(e_i) (``exponents``) with S from a
shape's H, G (and P = q' / qd_max): constants plus integrals over lambda,
by the trapezoidal rule on the evaluation grid. ``of(name, mu, alpha)``
gives a criterion by its name on the wire.

The mixed criteria are also sums of squares, F = mu T + 1/2 int |r|^2 d lambda
with residuals r per sample and joint (time + torque: r = sqrt(1-mu) T^(1/2) psi;
the power term adds sqrt((1-mu)(1-alpha)) T^(-1/2) psi p):
``residuals`` gives them and their derivatives, whose products are the
Gauss-Newton approximation of F's Hessian (``Search.cost_hessian``).
"""
from __future__ import annotations

import math

import numpy as np


def trapezoid_weights(lam: np.ndarray) -> np.ndarray:
    """w with int f = sum_k w_k f_k (trapezoidal rule on the grid lam)."""
    d = np.diff(lam)
    w = np.zeros(len(lam))
    w[:-1] += d / 2
    w[1:] += d / 2
    return w


class Criterion:
    """F(T) = sum_i S_i T^(e_i). mu, alpha: the weights (unused where a
    criterion has none). uses_torques: F depends on the shape (through H,
    G; minimum time does not); uses_rates: it also weighs P = q' / qd_max."""
    name = ""
    exponents: tuple[int, ...] = ()
    uses_torques = True
    uses_rates = False

    def __init__(self, mu: float = 0.5, alpha: float = 0.5):
        self.mu, self.alpha = mu, alpha

    def integrands(self, H, G, P=None) -> tuple[np.ndarray, np.ndarray]:
        """The S coefficients as constants plus integrals over lambda:
        S = const + int_0^1 dens(lambda) d lambda, dens (N, len(S)) summed over
        joints (the search differentiates them sample by sample)."""
        raise NotImplementedError

    def integrand_derivatives(self, H, G, P, dH, dG, dP) -> np.ndarray:
        """d dens / dz (N, len(S), Z): the integrands' (``integrands``)
        derivatives in Z variables per sample, exactly, from those of H, G
        and P (dH, dG, dP: (N, n, Z); dP unused where a criterion weighs no
        rates)."""
        raise NotImplementedError

    def residuals(self, H, G, P, T: float, dH, dG, dP) -> tuple[np.ndarray, ...] | None:
        """(r (N, R), d r / dz (N, R, Z), d r / dT (N, R)): the residuals with
        F = mu T + 1/2 int_0^1 sum_R r^2 d lambda and their derivatives,
        from those of H, G and P in Z variables per sample (dH, dG, dP:
        (N, n, Z); dP None where P does not move); None where F is not
        such a sum (minimum time: F = T). int J'J is F's Gauss-Newton
        Hessian."""
        return None

    def coefficients(self, lam, H, G, P=None) -> np.ndarray:
        """The S coefficients of a shape: H, G, P (N, n) arrays on the grid
        lam; integrals over lambda by the trapezoidal rule."""
        const, dens = self.integrands(H, G, P)
        return const + trapezoid_weights(lam) @ dens

    def value(self, S: np.ndarray, T: float) -> float:
        """F(T) with coefficients S."""
        return float(sum(s * T**e for s, e in zip(S, self.exponents)))

    def stationary(self, S: np.ndarray) -> list[float]:
        """Positive stationary points of F(T)."""
        return []

    def optimal_T(self, S: np.ndarray, T_lo: float, T_hi: float = math.inf) -> float:
        """The T in [T_lo, T_hi] that minimises F: compare F at the admissible
        stationary points and at the finite ends of the interval."""
        if not T_hi >= T_lo:
            raise ValueError(f"empty admissible interval [{T_lo}, {T_hi}]")
        cands = [T for T in self.stationary(S) if T_lo <= T <= T_hi]
        cands += [T for T in (T_lo, T_hi) if math.isfinite(T) and T > 0]
        return min(cands, key=lambda T: self.value(S, T))


class MinTime(Criterion):
    """F = T."""
    name = "min_time"
    exponents = (1,)
    uses_torques = False

    def integrands(self, H, G, P=None):
        return np.array([1.0]), np.zeros((len(H) if H is not None else 0, 1))

    def integrand_derivatives(self, H, G, P, dH, dG, dP) -> np.ndarray:
        return np.zeros((len(H), 1, dH.shape[2]))

    def coefficients(self, lam, H, G, P=None) -> np.ndarray:
        return np.array([1.0])

    def optimal_T(self, S: np.ndarray, T_lo: float, T_hi: float = math.inf) -> float:
        if not T_hi >= T_lo:
            raise ValueError(f"empty admissible interval [{T_lo}, {T_hi}]")
        return T_lo


class TimeTorque(Criterion):
    """F = mu T + (1-mu)/2 int_0^T sum psi^2 dt = S1 T + S2 / T^3 + S3 / T."""
    name = "time_torque"
    exponents = (1, -3, -1)

    def integrands(self, H, G, P=None):
        mu = self.mu
        dens = np.stack([(1 - mu) / 2 * np.sum(G * G, axis=1), (1 - mu) / 2 * np.sum(H * H, axis=1),
                         (1 - mu) * np.sum(H * G, axis=1)], axis=1)
        return np.array([mu, 0.0, 0.0]), dens

    def integrand_derivatives(self, H, G, P, dH, dG, dP) -> np.ndarray:
        w = 1 - self.mu
        GdG, HdH = _dot(G, dG), _dot(H, dH)
        return w * np.stack([GdG, HdH, _dot(G, dH) + _dot(H, dG)], axis=1)

    def residuals(self, H, G, P, T, dH, dG, dP):
        """r = sqrt(1-mu) (G T^(1/2) + H T^(-3/2)) per joint."""
        return _psi_residual(math.sqrt(1 - self.mu), H, G, T, dH, dG, 0.5)

    def stationary(self, S: np.ndarray) -> list[float]:
        S1, S2, S3 = S
        return [math.sqrt((S3 + math.sqrt(S3 * S3 + 12 * S1 * S2)) / (2 * S1))] if S2 > 0 else []


class TimeTorquePower(Criterion):
    """F = mu T + (1-mu)/2 int_0^T sum [alpha psi^2 + (1-alpha) (psi p / T)^2] dt
    = S1 T + S2 / T^5 + S3 / T^3 + S4 / T."""
    name = "time_torque_power"
    exponents = (1, -5, -3, -1)
    uses_rates = True

    def integrands(self, H, G, P=None):
        mu, alpha = self.mu, self.alpha
        P2 = P * P
        dens = np.stack([alpha * (1 - mu) / 2 * np.sum(G * G, axis=1),
                         (1 - mu) * (1 - alpha) / 2 * np.sum(P2 * H * H, axis=1),
                         (1 - mu) * (alpha / 2 * np.sum(H * H, axis=1) + (1 - alpha) * np.sum(P2 * H * G, axis=1)),
                         (1 - mu) * (alpha * np.sum(H * G, axis=1) + (1 - alpha) / 2 * np.sum(P2 * G * G, axis=1))],
                        axis=1)
        return np.array([mu, 0.0, 0.0, 0.0]), dens

    def integrand_derivatives(self, H, G, P, dH, dG, dP) -> np.ndarray:
        w, a = 1 - self.mu, self.alpha
        P2 = P * P
        PdP = P[:, :, None] * dP                    # d(P^2) / 2
        GdG, HdH, cross = _dot(G, dG), _dot(H, dH), _dot(G, dH) + _dot(H, dG)
        return w * np.stack([
            a * GdG,
            (1 - a) * (_dot(H * H, PdP) + _dot(P2 * H, dH)),
            a * HdH + (1 - a) * (2 * _dot(H * G, PdP) + _dot(P2, _times(G, dH) + _times(H, dG))),
            a * cross + (1 - a) * (_dot(G * G, PdP) + _dot(P2 * G, dG))], axis=1)

    def residuals(self, H, G, P, T, dH, dG, dP):
        """r = (sqrt((1-mu) alpha) (G T^(1/2) + H T^(-3/2)),
        sqrt((1-mu)(1-alpha)) P (G T^(-1/2) + H T^(-5/2))) per joint: R = 2 n."""
        w, a = 1 - self.mu, self.alpha
        torque = _psi_residual(math.sqrt(w * a), H, G, T, dH, dG, 0.5)
        rate, rate_z, rate_T = _psi_residual(math.sqrt(w * (1 - a)), H, G, T, dH, dG, -0.5)    # without its P
        rate_z = P[:, :, None] * rate_z + (rate[:, :, None] * dP if dP is not None else 0.0)
        return tuple(np.concatenate(pair, axis=1) for pair in zip(torque, (P * rate, rate_z, P * rate_T)))

    def stationary(self, S: np.ndarray) -> list[float]:
        S1, S2, S3, S4 = S
        # dF/dT = 0  <=>  S1 u^3 - S4 u^2 - 3 S3 u - 5 S2 = 0, u = T^2
        roots = np.roots([S1, -S4, -3 * S3, -5 * S2])
        return [math.sqrt(r.real) for r in roots if abs(r.imag) < 1e-12 * max(1.0, abs(r)) and r.real > 0]


def _psi_residual(c: float, H, G, T: float, dH, dG, e: float) -> tuple[np.ndarray, ...]:
    """(r, d r / dz, d r / dT) of r = c T^e psi = c (G T^e + H T^(e-2)) (N, n)."""
    return (c * (G * T ** e + H * T ** (e - 2)), c * (dG * T ** e + dH * T ** (e - 2)),
            c * (e * G * T ** (e - 1) + (e - 2) * H * T ** (e - 3)))


def _dot(X: np.ndarray, dY: np.ndarray) -> np.ndarray:
    """sum_j X[n, j] dY[n, j, z]: (N, Z)."""
    return np.einsum("nj,njz->nz", X, dY)


def _times(X: np.ndarray, dY: np.ndarray) -> np.ndarray:
    """X[n, j] dY[n, j, z]: (N, n, Z)."""
    return X[:, :, None] * dY


CRITERIA = {c.name: c for c in (MinTime, TimeTorque, TimeTorquePower)}
NAMES = tuple(CRITERIA)


def of(name: str, mu: float = 0.5, alpha: float = 0.5) -> Criterion:
    """The criterion called ``name`` (``NAMES``) with weights mu, alpha."""
    if name not in CRITERIA:
        raise ValueError(f"unknown criterion {name!r}; criteria: {', '.join(NAMES)}")
    return CRITERIA[name](mu, alpha)
