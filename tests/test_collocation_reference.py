"""The benchmark's optimality reference (bench/collocation.py) against
problems whose optimum is known in closed form, with the same transcription
it uses for the closed chain: a converged reference, not a flattering one."""
import math
import sys

import pytest

from conftest import REPO

sys.path.insert(0, str(REPO / "bench"))
import collocation  # noqa: E402


@pytest.mark.parametrize("d,a_max", [(1.0, 2.0), (0.3, 15.0)])
def test_acceleration_limited_double_integrator_converges_to_bang_bang(d, a_max):
    T_bb = 2 * math.sqrt(d / a_max)
    Ts = [collocation.double_integrator(d, N, a_max=a_max) for N in collocation.GRIDS]
    assert all(status == "solved" for _, status in Ts)
    Ts = [T for T, _ in Ts]
    assert all(T >= T_bb * (1 - 1e-9) for T in Ts)                 # a grid's T is an upper estimate
    assert Ts == sorted(Ts, reverse=True)                          # falling with N
    assert Ts[-1] <= T_bb * 1.001                                  # within 0.1 % at the finest grid


@pytest.mark.parametrize("d,v_max", [(1.0, 2.0), (0.4, 3.5)])
def test_velocity_only_error_falls_like_one_over_n_and_the_extrapolation_removes_it(d, v_max):
    """With no acceleration limit the optimum jumps to full speed, which a
    grid approaches within about a step: T(N) / T* - 1 ~ 1 / N."""
    T_star = d / v_max
    Ts = {}
    for N in collocation.GRIDS:
        T, status = collocation.double_integrator(d, N, v_max=v_max)
        assert status == "solved"
        Ts[N] = T
        assert 0.8 <= N * (T / T_star - 1) <= 1.25, (N, T, T_star)
    n1, n2 = collocation.GRIDS[-2:]
    T_ext = (n2 * Ts[n2] - n1 * Ts[n1]) / (n2 - n1)
    assert abs(T_ext / T_star - 1) < 1e-4
    # and the old N = 50 reference was off by about 2 %
    T50, _ = collocation.double_integrator(d, 50, v_max=v_max)
    assert T50 / T_star - 1 > 0.015


def test_a_solve_that_does_not_converge_gives_no_time():
    T, status = collocation.double_integrator(1.0, 60, v_max=-1.0)   # infeasible bounds
    assert math.isnan(T) and status != "solved"
