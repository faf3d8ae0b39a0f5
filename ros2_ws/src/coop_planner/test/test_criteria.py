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
    crit = criteria.of(name, mu, alpha)
    S = crit.coefficients(lam, H, G, P)
    T_lo = rng.uniform(0.05, 0.6)
    T_hi = T_lo + rng.uniform(0.1, 3.0) if seed % 2 else math.inf
    T_star = crit.optimal_T(S, T_lo, T_hi)
    scan = np.linspace(T_lo, min(T_hi, 6.0), 20001)
    F = np.array([crit.value(S, T) for T in scan])
    # the S form equals direct integration in time
    for T in (T_lo, 1.3 * T_lo + 0.2):
        assert crit.value(S, T) == pytest.approx(direct_F(name, lam, H, G, P, mu, alpha, T), rel=1e-10)
    assert crit.value(S, T_star) <= F.min() + 1e-12
    assert T_star == pytest.approx(scan[np.argmin(F)], abs=2 * (scan[1] - scan[0]))


def test_min_time_is_the_lower_end():
    crit = criteria.of("min_time")
    assert crit.optimal_T(crit.coefficients(None, None, None), 0.7, 2.0) == 0.7
    assert not crit.uses_torques and criteria.of("time_torque").uses_torques
    assert criteria.of("time_torque_power").uses_rates and not criteria.of("time_torque").uses_rates


def test_the_criteria_by_name():
    assert criteria.NAMES == ("min_time", "time_torque", "time_torque_power")
    for name in criteria.NAMES:
        crit = criteria.of(name, 0.3, 0.6)
        assert crit.name == name and (crit.mu, crit.alpha) == (0.3, 0.6)
        assert len(crit.exponents) == len(crit.integrands(np.ones((5, 2)), np.ones((5, 2)), np.ones((5, 2)))[0])


def test_unknown_criterion_and_empty_interval():
    with pytest.raises(ValueError, match="unknown criterion 'fast'"):
        criteria.of("fast")
    for name in criteria.NAMES:
        with pytest.raises(ValueError, match="empty admissible interval"):
            criteria.of(name).optimal_T(np.array([1.0, 1.0, 0.0, 0.0]), 2.0, 1.0)


@pytest.mark.parametrize("name", criteria.NAMES)
def test_integrand_derivatives_are_the_integrands_differences(name):
    """Each criterion's exact d dens / dz (from those of H, G, P) against
    central differences of its integrands along each of Z random
    directions: dens is a polynomial of degree 4 at most, so a central
    difference is exact up to h^2 times its third derivative."""
    rng = np.random.default_rng(3)
    _, H, G, P = random_shape(rng, N=31, n=3)
    Z = 5
    dH, dG, dP = (rng.normal(size=H.shape + (Z,)) for _ in range(3))
    crit = criteria.of(name, 0.35, 0.6)
    D = crit.integrand_derivatives(H, G, P, dH, dG, dP)
    assert D.shape == (len(H), len(crit.exponents), Z)
    h = 1e-5
    for z in range(Z):
        up = crit.integrands(H + h * dH[..., z], G + h * dG[..., z], P + h * dP[..., z])[1]
        down = crit.integrands(H - h * dH[..., z], G - h * dG[..., z], P - h * dP[..., z])[1]
        np.testing.assert_allclose(D[..., z], (up - down) / (2 * h), rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("name", ["time_torque", "time_torque_power"])
def test_the_residuals_sum_to_the_criterion_and_their_derivatives_are_their_differences(name):
    """F = mu T + 1/2 int |r|^2 d lambda (the mixed criteria's sums of
    squares: ``Criterion.residuals``) against F integrated directly in
    time; d r / dz and d r / dT against central differences (r is linear in
    H and G, bilinear with P: exact to rounding in z; smooth in T)."""
    rng = np.random.default_rng(5)
    lam, H, G, P = random_shape(rng, N=41, n=3)
    Z, T = 4, 0.8
    dH, dG, dP = (rng.normal(size=H.shape + (Z,)) for _ in range(3))
    crit = criteria.of(name, 0.35, 0.6)
    r, dr, dr_dT = crit.residuals(H, G, P, T, dH, dG, dP)
    R = 3 if name == "time_torque" else 6
    assert r.shape == dr_dT.shape == (len(lam), R) and dr.shape == (len(lam), R, Z)
    F = crit.mu * T + 0.5 * criteria.trapezoid_weights(lam) @ np.sum(r * r, axis=1)
    assert F == pytest.approx(direct_F(name, lam, H, G, P, crit.mu, crit.alpha, T), rel=1e-12)
    h = 1e-6
    for z in range(Z):
        up = crit.residuals(H + h * dH[..., z], G + h * dG[..., z], P + h * dP[..., z], T, dH, dG, dP)[0]
        down = crit.residuals(H - h * dH[..., z], G - h * dG[..., z], P - h * dP[..., z], T, dH, dG, dP)[0]
        np.testing.assert_allclose(dr[..., z], (up - down) / (2 * h), rtol=1e-7, atol=1e-8)
    up, down = (crit.residuals(H, G, P, T + s, dH, dG, dP)[0] for s in (h, -h))
    np.testing.assert_allclose(dr_dT, (up - down) / (2 * h), rtol=1e-7, atol=1e-8)
    # P fixed (dP None): the rates' residuals move with H and G alone
    np.testing.assert_allclose(crit.residuals(H, G, P, T, dH, dG, None)[1],
                               crit.residuals(H, G, P, T, dH, dG, np.zeros_like(dP))[1], rtol=0, atol=0)


def test_minimum_time_has_no_residuals():
    """F = T is no sum of squares: no Gauss-Newton curvature (the SQP keeps BFGS)."""
    _, H, G, P = random_shape(np.random.default_rng(0), N=5, n=2)
    d = np.zeros(H.shape + (1,))
    assert criteria.of("min_time").residuals(H, G, P, 1.0, d, d, d) is None
