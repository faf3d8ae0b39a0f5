"""Closed-form optimal T against a brute-force scan of F(T) over I_ad."""
import math

import numpy as np
import pytest

from coop_planner import criteria


def direct_F(name, lam, H, G, P, mu, alpha, T):
    """F(T) integrated directly in time, independently of the S coefficients."""
    psi = H / T**2 + G
    if name == "time_torque":
        return mu * T + (1 - mu) / 2 * np.trapezoid(np.sum(psi**2, axis=1), lam * T)
    power = psi * P / T
    f = alpha * psi**2 + (1 - alpha) * power**2
    return mu * T + (1 - mu) / 2 * np.trapezoid(np.sum(f, axis=1), lam * T)


def random_shape(rng, N=201, n=4):
    lam = np.linspace(0, 1, N)
    H = np.outer(np.sin(2 * math.pi * lam), rng.normal(0, 1, n)) + np.outer(lam, rng.normal(0, 0.3, n))
    G = np.outer(np.ones(N), rng.normal(0, 0.4, n)) + np.outer(lam, rng.normal(0, 0.2, n))
    P = np.outer(np.sin(math.pi * lam), rng.normal(0, 1, n))
    return lam, H, G, P


@pytest.mark.parametrize("name", ["time_torque", "time_torque_power"])
@pytest.mark.parametrize("seed", range(6))
def test_closed_form_T_matches_brute_force(name, seed):
    rng = np.random.default_rng(seed)
    lam, H, G, P = random_shape(rng)
    mu, alpha = rng.uniform(0.05, 0.95), rng.uniform(0, 1)
    S = criteria.coefficients(name, lam, H, G, P, mu=mu, alpha=alpha)
    T_lo = rng.uniform(0.05, 0.6)
    T_hi = T_lo + rng.uniform(0.1, 3.0) if seed % 2 else math.inf
    T_star = criteria.optimal_T(name, S, T_lo, T_hi)
    scan = np.linspace(T_lo, min(T_hi, 6.0), 20001)
    F = np.array([criteria.value(name, S, T) for T in scan])
    # the S form equals direct integration in time
    for T in (T_lo, 1.3 * T_lo + 0.2):
        assert criteria.value(name, S, T) == pytest.approx(direct_F(name, lam, H, G, P, mu, alpha, T), rel=1e-10)
    assert criteria.value(name, S, T_star) <= F.min() + 1e-12
    assert T_star == pytest.approx(scan[np.argmin(F)], abs=2 * (scan[1] - scan[0]))


def test_min_time_is_the_lower_end():
    assert criteria.optimal_T("min_time", np.array([1.0]), 0.7, 2.0) == 0.7


def test_unknown_criterion_and_empty_interval():
    with pytest.raises(ValueError, match="unknown criterion 'fast'"):
        criteria.coefficients("fast", None, None, None)
    with pytest.raises(ValueError, match="empty admissible interval"):
        criteria.optimal_T("time_torque", np.array([1.0, 1.0, 0.0]), 2.0, 1.0)
