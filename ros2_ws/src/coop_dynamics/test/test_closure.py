"""Inverse kinematics and closure: closed forms, both branches, clear failures."""
import math

import numpy as np
import pytest

from coop_dynamics.closure import IKError, closure_residual, endpoint_pose, fit_ranges, ik_arm, solve_ik
from coop_dynamics.model import arm_terms, build_arm_model, build_chain, tool_pose
from coop_dynamics.system import Arm, Joint, Link, planar_pose
from conftest import smooth_trajectory


def planar_arm(n, tool=np.eye(4), lo=-math.pi, hi=math.pi, name="a"):
    links = tuple(Link(0.3 + 0.1 * i, (0.1, 0.0), 1.0, 0.01) for i in range(n))
    joints = tuple(Joint(f"j{i}", lo, hi, 1, math.inf, 1) for i in range(n))
    return build_arm_model(Arm(name, planar_pose(0.2, -0.1, 0.3), links, joints, tool), np.zeros(3))


@pytest.mark.parametrize("n,grasp", [(2, "point"), (3, "rigid")])
@pytest.mark.parametrize("branch", [1, -1])
def test_ik_round_trip_both_branches(n, grasp, branch):
    am = planar_arm(n, tool=planar_pose(0.05, 0.02, 0.4))
    rng = np.random.default_rng(n)
    for _ in range(30):
        q = rng.uniform(-2.5, 2.5, n)
        T = tool_pose(am, q)
        Q = ik_arm(am, grasp, T[None], branch)
        T2 = tool_pose(am, Q[0])
        np.testing.assert_allclose(T2[:2, 3], T[:2, 3], atol=1e-12)
        if grasp == "rigid":
            np.testing.assert_allclose(T2[:2, :2], T[:2, :2], atol=1e-12)
        other = ik_arm(am, grasp, T[None], -branch)
        assert not np.allclose(other, Q)               # two distinct elbow solutions


def test_ik_unreachable_and_joint_limits():
    am = planar_arm(2)
    T = planar_pose(5.0, 0.0)
    with pytest.raises(IKError, match=r"arm a, sample 0: tool point at distance .* reach is") as e:
        ik_arm(am, "point", T[None])
    assert e.value.kind == "unreachable"
    tight = planar_arm(2, lo=-0.5, hi=0.5)
    T = tool_pose(planar_arm(2), np.array([0.2, 2.0]))
    with pytest.raises(IKError, match=r"joint j1 needs .* its range is") as e:
        ik_arm(tight, "point", T[None], 1)
    assert e.value.kind == "joint_limit"


def test_stacked_range_fit_names_the_arm_and_joint_out_of_range():
    """``fit_ranges`` on both arms' stacked joints names the arm, the joint
    and the sample of the first joint out of range, in the second arm too."""
    arms = [planar_arm(2, lo=-0.5, hi=0.5), planar_arm(3, lo=-0.5, hi=0.5, name="b")]
    for j, (arm, joint) in enumerate([("a", "j0"), ("a", "j1"), ("b", "j0"), ("b", "j1"), ("b", "j2")]):
        Q = np.zeros((4, 5))
        Q[2, j] = 0.8
        with pytest.raises(IKError, match=rf"arm {arm}, sample 2: joint {joint} needs 0.8000 rad") as e:
            fit_ranges(arms, Q)
        assert e.value.kind == "joint_limit"


def test_ik_of_unsupported_arm_says_so():
    with pytest.raises(IKError, match="no IK for a planar 3-joint arm with a point grasp"):
        ik_arm(planar_arm(3), "point", np.eye(4)[None])


def test_closure_along_a_path_is_continuous_and_exact(preset):
    chain, scenario = preset
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, scenario, N=501)
    pos, rot = closure_residual(chain, [arm_terms(am, Q, dynamics=False).pose for am, Q in zip(chain.arms, Qs)])
    assert pos.max() < 1e-12 and rot.max() < 1e-12
    for Q in Qs:
        assert np.abs(np.diff(Q, axis=0)).max() < 0.05      # no branch jump, no 2 pi wrap
    # the joint velocities from closure match finite differences of the joints
    for Q, qd in zip(Qs, Qd):
        np.testing.assert_allclose(np.gradient(Q, t, axis=0)[2:-2], qd[2:-2], atol=1e-4)


def test_closure_residual_sees_a_gap(config):
    chain = build_chain(config.system_of("demo"))
    X = endpoint_pose(chain, config.scenarios["demo"].start)[None]
    Qs = solve_ik(chain, X, [-1, 1])
    Qs[1] = Qs[1] + np.array([[0.0, 0.0, 1e-3]])
    pos, rot = closure_residual(chain, [arm_terms(am, Q, dynamics=False).pose for am, Q in zip(chain.arms, Qs)])
    assert rot[0] == pytest.approx(1e-3, rel=1e-6)


@pytest.mark.parametrize("n,grasp", [(2, "point"), (3, "rigid")])
def test_numeric_ik_agrees_with_closed_form_along_a_path(n, grasp):
    from coop_dynamics.closure import ik_numeric
    am = planar_arm(n, tool=planar_pose(0.05, 0.02, 0.4))
    q_path = np.linspace([0.3, 1.2, -0.4][:n], [0.9, 0.6, 0.5][:n], 25)
    T = np.array([tool_pose(am, q) for q in q_path])
    closed = ik_arm(am, grasp, T, branch=1)
    numeric = ik_numeric(am, grasp, T, q0=q_path[0] + 0.05)
    np.testing.assert_allclose(numeric, closed, atol=1e-9)


def test_numeric_ik_redundant_arm_follows_the_path_continuously():
    """A 3-joint arm holding a point is redundant in the plane: the numeric IK
    reaches every point and moves the joints continuously (minimum-norm steps)."""
    from coop_dynamics.closure import ik_numeric
    am = planar_arm(3)
    pts = np.array([planar_pose(0.6 + 0.2 * s, 0.1 + 0.3 * s) for s in np.linspace(0, 1, 40)])
    Q = ik_numeric(am, "point", pts, q0=np.array([0.2, 0.5, 0.5]))
    got = np.array([tool_pose(am, q)[:2, 3] for q in Q])
    np.testing.assert_allclose(got, pts[:, :2, 3], atol=1e-10)
    assert np.abs(np.diff(Q, axis=0)).max() < 0.1


def test_numeric_ik_unreachable_names_arm_and_sample():
    from coop_dynamics.closure import ik_numeric
    am = planar_arm(3)
    pts = np.array([planar_pose(0.8, 0.0), planar_pose(3.0, 0.0)])
    with pytest.raises(IKError, match=r"arm a, sample 1: tool point at distance 2\.8\d* m from the arm's base, "
                       r"beyond its reach \(at most 1\.2000 m\)"):
        ik_numeric(am, "point", pts, q0=np.array([0.1, 0.2, 0.3]))
