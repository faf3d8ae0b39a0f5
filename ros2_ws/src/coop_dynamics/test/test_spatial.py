"""Spatial systems: the SE(3) coordinates, URDF arms against pinocchio's
full models, numeric IK along 3D paths, and its failures. (The physics
tests of test_physics.py run on the spatial presets too.)"""
import numpy as np
import pinocchio as pin
import pytest

from coop_dynamics.closure import IKError, endpoint_pose, ik_numeric, solve_ik, tool_targets
from coop_dynamics.coordinates import Coordinates, exp_so3, right_jacobian
from coop_dynamics.model import build_chain, tool_pose
from coop_dynamics.system import pose_matrix
from coop_dynamics.trajectories import smooth_trajectory


def path(lam):
    """A smooth 6D coordinate path and its two lambda-derivatives, turning by
    up to ~1.2 rad (through the small-angle branch near lambda = 0)."""
    w = np.array([1.0, 1.3, 0.7, 1.1, 0.9, 1.7])
    amp = np.array([0.2, -0.1, 0.3, 0.8, -0.6, 0.5])
    c = amp * np.sin(np.outer(lam, w))
    cp = amp * w * np.cos(np.outer(lam, w))
    cpp = -amp * w * w * np.sin(np.outer(lam, w))
    return c, cp, cpp


def test_rotation_chart_matches_pinocchio():
    r = np.random.default_rng(0).normal(size=(200, 3)) * np.repeat([1e-6, 0.05, 0.5, 2.5], 50)[:, None]
    R = exp_so3(r)
    J, _ = right_jacobian(r)
    for k in range(len(r)):
        np.testing.assert_allclose(R[k], pin.exp3(r[k]), atol=1e-14)
        np.testing.assert_allclose(J[k], pin.Jexp3(r[k]), atol=1e-12)


def test_twist_and_acceleration_are_the_derivatives_of_the_poses():
    """w and w' from the chart's closed forms against central differences of
    the poses, at two step sizes: the error falls by 4 (it is the O(h^2) of
    the differences, not of the formulas)."""
    co = Coordinates(False, True, pose_matrix(roll=0.3, pitch=-0.4, yaw=1.0)[:3, :3])
    lam = np.linspace(0.0, 1.0, 11)
    X, V, A = co.motion(*path(lam))
    errs = []
    for h in (1e-3, 5e-4):
        Xp, Vp, _ = co.motion(*path(lam + h))
        Xm, Vm, _ = co.motion(*path(lam - h))
        Rdot = (Xp[:, :3, :3] - Xm[:, :3, :3]) / (2 * h)
        W = np.einsum("nij,nkj->nik", Rdot, X[:, :3, :3])          # Rdot R^T = [w]x
        w = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
        wd = (Vp[:, 3:] - Vm[:, 3:]) / (2 * h)
        vd = (Xp[:, :3, 3] - Xm[:, :3, 3]) / (2 * h)
        errs.append((np.abs(w - V[:, 3:]).max(), np.abs(wd - A[:, 3:]).max(), np.abs(vd - V[:, :3]).max()))
    (w1, a1, v1), (w2, a2, v2) = errs
    assert w1 < 1e-5 and a1 < 1e-5 and v1 < 1e-5
    assert 3.5 < w1 / w2 < 4.5 and 3.5 < a1 / a2 < 4.5
    for k in range(len(lam)):
        np.testing.assert_allclose(co.of(X[k]), path(lam)[0][k], atol=1e-12)



@pytest.mark.parametrize("planar,rotates", [(False, True), (False, False), (True, True), (True, False)])
def test_twists_are_the_motion_of_each_coordinate(planar, rotates):
    """``twists(c)[:, :, j]``: the twist ``motion`` gives for c' = e_j."""
    co = Coordinates(planar, rotates, None if planar else pose_matrix(roll=0.3, pitch=-0.4, yaw=1.0)[:3, :3])
    rng = np.random.default_rng(4)
    c = rng.normal(0.0, 0.7, (9, co.dim))
    V = co.twists(c)
    assert V.shape == (9, 6, co.dim)
    for j in range(co.dim):
        e = np.zeros_like(c)
        e[:, j] = 1.0
        np.testing.assert_allclose(V[:, :, j], co.motion(c, e, np.zeros_like(c))[1], rtol=0, atol=1e-14)

@pytest.mark.parametrize("scenario", ["ur5_box_lift_turn", "baxter_box_transfer"])
def test_urdf_arm_matches_pinocchios_full_model(config, scenario):
    """Our reduced, placed, renamed arm against the URDF read whole by
    pinocchio: the same tool pose at random joints (other joints at 0)."""
    chain = build_chain(config.system_of(scenario))
    rng = np.random.default_rng(1)
    for am in chain.arms:
        spec = am.spec
        full = pin.buildModelFromUrdf(spec.urdf.path)
        data = full.createData()
        fid = full.getFrameId(spec.urdf.tip)
        for _ in range(5):
            q = rng.uniform(np.maximum(spec.limits("lower"), -3), np.minimum(spec.limits("upper"), 3))
            qf = pin.neutral(full)
            for name, v in zip(spec.urdf.joints, q):
                qf[full.idx_qs[full.getJointId(name)]] = v
            pin.framesForwardKinematics(full, data, qf)
            want = spec.base @ data.oMf[fid].homogeneous @ spec.tool
            np.testing.assert_allclose(tool_pose(am, q), want, atol=1e-12)
        # and the same gravity torques (inertias read and merged alike), away from the base
        q = np.array(spec.posture)
        qf = pin.neutral(full)
        for name, v in zip(spec.urdf.joints, q):
            qf[full.idx_qs[full.getJointId(name)]] = v
        full.gravity = pin.Motion(np.linalg.inv(spec.base[:3, :3]) @ chain.system.gravity, np.zeros(3))
        g_full = pin.computeGeneralizedGravity(full, data, qf)
        g = pin.computeGeneralizedGravity(am.model, am.data, q)
        idx = [full.idx_vs[full.getJointId(n)] for n in spec.urdf.joints]
        np.testing.assert_allclose(g, g_full[idx], atol=1e-9)


@pytest.mark.parametrize("scenario", ["ur5_box_lift_turn", "baxter_box_transfer"])
def test_numeric_ik_along_a_3d_path_is_exact_continuous_and_keeps_held_joints(config, scenario):
    chain = build_chain(config.system_of(scenario))
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, config.scenarios[scenario], N=301)
    for am, T, Q, qd in zip(chain.arms, tool_targets(chain, X), Qs, Qd):
        got = np.array([tool_pose(am, q) for q in Q])
        np.testing.assert_allclose(got, T, atol=1e-11)
        assert np.abs(np.diff(Q, axis=0)).max() < 0.05                  # no jump between samples
        held = am.spec.held
        assert np.all(Q[:, held] == np.array(am.spec.posture)[held])
        assert np.all(qd[:, held] == 0.0)
    # a smooth path: the joint rates are the derivatives of the joints
    for Q, qd in zip(Qs, Qd):
        np.testing.assert_allclose(np.gradient(Q, t, axis=0)[2:-2], qd[2:-2], atol=2e-4)


def test_unreachable_3d_pose_names_the_arm_and_the_sample(config):
    chain = build_chain(config.system_of("ur5_box_lift_turn"))
    X0 = endpoint_pose(chain, config.scenarios["ur5_box_lift_turn"].start)
    far = X0.copy()
    far[2, 3] += 1.5                                      # 1.5 m above: out of both arms' reach
    X = np.stack([X0, X0, far])
    with pytest.raises(IKError, match=r"arm left, sample 2: tool point at distance .* beyond its reach") as err:
        solve_ik(chain, X, [0, 0])
    assert err.value.kind == "unreachable" and err.value.sample == 2


def test_a_pose_within_reach_but_not_within_the_joint_ranges_does_not_converge(config):
    """The elbow confined to [0, 0.3] rad: the start pose needs 1.93 rad; the
    projected steps cannot get there, and the IK says so."""
    import dataclasses
    chain = build_chain(config.system_of("ur5_box_lift_turn"))
    am = chain.arms[0]
    joints = list(am.spec.joints)
    joints[2] = dataclasses.replace(joints[2], lower=0.0, upper=0.3)
    narrow = dataclasses.replace(am, spec=dataclasses.replace(am.spec, joints=tuple(joints)))
    T = tool_targets(chain, endpoint_pose(chain, config.scenarios["ur5_box_lift_turn"].start)[None])[0]
    with pytest.raises(IKError, match=r"arm left, sample 0: numeric IK did not converge"):
        ik_numeric(narrow, "rigid", T, np.array([0.0, -1.0, 0.2, 0.0, 1.0, 0.0]), planar=False)


def test_a_jump_between_samples_is_a_branch_switch(config):
    """Two samples half a turn apart about the tool axis: the IK can solve
    each, but not continuously; it says so instead of jumping."""
    chain = build_chain(config.system_of("ur5_box_lift_turn"))
    am = chain.arms[0]
    T0 = tool_pose(am, np.array(am.spec.posture))
    T1 = T0 @ pose_matrix(yaw=2.5)
    with pytest.raises(IKError, match=r"jumps .* rad between samples 0 and 1") as err:
        ik_numeric(am, "rigid", np.stack([T0, T1]), np.array(am.spec.posture), planar=False)
    assert err.value.kind == "branch"


@pytest.mark.parametrize("x", [1e308, np.inf, np.nan])
def test_absurd_targets_are_unreachable_not_nan_joints(config, x):
    """(Found by the service fuzzer: a 1e308 m start made the iteration
    overflow to NaN joints, which passed a NaN >= tol test.)"""
    chain = build_chain(config.system_of("baxter_box_transfer"))
    am = chain.arms[0]
    T = tool_pose(am, np.array(am.spec.posture))
    T[0, 3] = x
    with pytest.raises(IKError, match="beyond its reach") as err:
        ik_numeric(am, "rigid", T[None], np.array(am.spec.posture), planar=False)
    assert err.value.kind == "unreachable"


def test_a_chain_can_start_at_an_inner_link(config, tmp_path):
    """Baxter's left arm from its arm mount (root: left_arm_mount, placed
    where the mount is on the robot) is the same arm as from the robot's base."""
    import yaml
    from coop_dynamics.loading import load_system_file
    from conftest import CONFIG_DIR
    chain = build_chain(config.systems["baxter"])
    am = chain.arms[0]
    full = pin.buildModelFromUrdf(am.spec.urdf.path)
    data = full.createData()
    pin.framesForwardKinematics(full, data, pin.neutral(full))
    M = data.oMf[full.getFrameId("left_arm_mount")]
    rpy = pin.rpy.matrixToRpy(M.rotation)
    doc = yaml.safe_load((CONFIG_DIR / "systems" / "baxter.yaml").read_text())
    arm = doc["system"]["arms"][0]
    arm["root"] = "left_arm_mount"
    arm["base"] = dict(zip(("x", "y", "z"), map(float, M.translation))) | \
        dict(zip(("roll", "pitch", "yaw"), map(float, rpy)))
    f = tmp_path / "mount.yaml"
    f.write_text(yaml.safe_dump(doc))
    system, _ = load_system_file(f, CONFIG_DIR)
    mounted = build_chain(system).arms[0]
    assert mounted.spec.joint_names == am.spec.joint_names
    for q in np.random.default_rng(2).uniform(-1, 1, (5, 7)):
        np.testing.assert_allclose(tool_pose(mounted, q), tool_pose(am, q), atol=1e-12)
    np.testing.assert_allclose(pin.computeGeneralizedGravity(mounted.model, mounted.data, q),
                               pin.computeGeneralizedGravity(am.model, am.data, q), atol=1e-9)
