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


# -- the symbolic models the references are built on, against pinocchio ------------------------------

import numpy as np  # noqa: E402

import collocation_spatial  # noqa: E402
from coop_dynamics.closed_chain import inverse_dynamics  # noqa: E402
from coop_dynamics.loading import load_config  # noqa: E402
from coop_planner.planner import Planner  # noqa: E402


@pytest.fixture(scope="module")
def planner():
    return Planner(load_config(REPO / "config"))


@pytest.mark.parametrize("system", ["seed_example1", "vertical_3r"])
def test_planar_symbolic_dynamics_equal_pinocchio(planner, system):
    assert collocation.check_against_pinocchio(planner.chain(system)) < 1e-10


@pytest.mark.parametrize("system", ["two_ur5", "baxter"])
def test_spatial_symbolic_kinematics_and_dynamics_equal_pinocchio(planner, system):
    err = collocation_spatial.check_against_pinocchio(planner.chain(system))
    assert max(err.values()) < 1e-10, err


@pytest.mark.parametrize("scenario", ["ur5_box_lift_turn", "baxter_box_transfer"])
def test_spatial_node_equations_hold_on_the_libraries_closed_chain_motion(planner, scenario):
    """The transcription's node equations on a closed-chain motion computed
    by the library (the straight object path, its IK, pinocchio's dynamics
    and the torque-optimal wrenches): closure and the object's Newton-Euler
    residuals vanish, the torques are the library's."""
    from coop_dynamics.closure import scenario_branches
    from coop_planner.problem import ClosedChainProblem
    from coop_planner.search import Options, Search
    sc = planner.config.scenarios[scenario]
    chain = planner.chain(sc.system)
    problem = ClosedChainProblem(chain, sc.start.pose, sc.goal.pose, scenario_branches(chain, sc))
    out = Search(problem, Options(knots=4)).shape(problem.straight(4), np.linspace(0.0, 1.0, 7))
    T = 1.3                                                        # any duration: a lambda -> t scaling
    Q, Qd, Qdd = problem.arm_joints(out.Q), problem.arm_joints(out.Qp / T), problem.arm_joints(out.Qpp / T ** 2)
    dyn = inverse_dynamics(chain, Q, Qd, Qdd)
    arms = [collocation_spatial.SpatialArm(am) for am in chain.arms]
    held = [Q[a][0] for a in (0, 1)]
    node, free = collocation_spatial.node_function(chain, arms, held)
    order = (chain.ref, 1 - chain.ref)
    args = [x[:, free[a]].T for a in order for x in (Q[a], Qd[a], Qdd[a])]
    closure, newton, tau0, tau1 = (np.array(v) for v in node.map(len(out.Q))(
        *args, np.hstack([dyn.wrench[a] for a in order]).T))
    assert np.abs(closure).max() < 1e-9
    assert np.abs(newton).max() < 1e-9
    for a, tau in ((0, tau0), (1, tau1)):
        assert np.abs(tau.T - dyn.tau[a]).max() < 1e-9 * max(1.0, np.abs(dyn.tau[a]).max())
