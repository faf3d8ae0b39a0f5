"""The generated MuJoCo model against the suite's pinocchio models: each arm's
mass matrix, gravity torques and tool pose at random joints, and the object."""
import numpy as np
import mujoco
import pinocchio as pin
import pytest

from coop_dynamics.model import build_chain, tool_pose
from coop_sim.mjcf import mjcf
from coop_sim.workcell import Workcell

SYSTEMS = ["vertical_3r", "seed_example1", "seed_example2", "seed_example3", "two_ur5", "baxter"]


def _random_joints(chain, rng):
    Q = []
    for am in chain.arms:
        lo, hi = am.spec.limits("lower"), am.spec.limits("upper")
        q = rng.uniform(np.maximum(lo, -3.0), np.minimum(hi, 3.0))
        if am.spec.held.any():                       # held joints sit at the posture
            q[am.spec.held] = np.asarray(am.spec.posture)[am.spec.held]
        Q.append(q)
    return Q


@pytest.mark.parametrize("system", SYSTEMS)
def test_arms_match_pinocchio(config, system):
    chain = build_chain(config.systems[system])
    cell = Workcell(chain)
    m, d = cell.model, cell.data
    rng = np.random.default_rng(7)
    M = np.zeros((m.nv, m.nv))
    for _ in range(5):
        Q = _random_joints(chain, rng)
        for a in range(len(chain.arms)):
            d.qpos[cell.qadr[cell.arm_hinges[a]]] = Q[a][cell.arm_index[a]]
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        for a, am in enumerate(chain.arms):
            dofs, idx = cell.dadr[cell.arm_hinges[a]], cell.arm_index[a]
            M_pin = pin.crba(am.model, am.data, Q[a])
            M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
            np.testing.assert_allclose(M[np.ix_(dofs, dofs)], M_pin[np.ix_(idx, idx)], atol=1e-9, rtol=0)
            g_pin = pin.computeGeneralizedGravity(am.model, am.data, Q[a])
            np.testing.assert_allclose(d.qfrc_bias[dofs], g_pin[idx], atol=1e-9, rtol=0)
            site = m.site(f"{am.spec.name}/tool").id
            T = tool_pose(am, Q[a])
            np.testing.assert_allclose(d.site_xpos[site], T[:3, 3], atol=1e-9, rtol=0)
            np.testing.assert_allclose(d.site_xmat[site].reshape(3, 3), T[:3, :3], atol=1e-9, rtol=0)
        # the arms are separate trees: no inertia couples them
        arm0, arm1 = cell.dadr[cell.arm_hinges[0]], cell.dadr[cell.arm_hinges[1]]
        assert np.all(M[np.ix_(arm0, arm1)] == 0.0)


@pytest.mark.parametrize("system", SYSTEMS)
def test_object_and_motors(config, system):
    chain = build_chain(config.systems[system])
    cell = Workcell(chain)
    m = cell.model
    obj = chain.system.object
    body = cell.obj_body
    assert m.body_mass[body] == pytest.approx(obj.mass, abs=1e-12)
    # MuJoCo stores the principal inertia and its frame: rebuild the tensor
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.body_iquat[body])
    R = R.reshape(3, 3)
    np.testing.assert_allclose(R @ np.diag(m.body_inertia[body]) @ R.T, obj.inertia, atol=1e-12)
    np.testing.assert_allclose(m.body_ipos[body], 0.0, atol=1e-15)
    lim = np.array([chain.arms[a].spec.joints[i].effort for a, i, _ in cell.hinges])
    np.testing.assert_array_equal(m.actuator_ctrlrange[cell.uadr], np.stack([-lim, lim], axis=1))
    assert np.all(m.actuator_ctrllimited[cell.uadr] == 1)
    kinds = {int(mujoco.mjtEq.mjEQ_WELD): "rigid", int(mujoco.mjtEq.mjEQ_CONNECT): "point"}
    assert [kinds[int(t)] for t in m.eq_type] == [g.type for g in chain.system.grasps]
    np.testing.assert_allclose(m.opt.gravity, chain.system.gravity)
    held = sum(int(am.spec.held.sum()) for am in chain.arms)
    assert m.nu == sum(am.n for am in chain.arms) - held


def test_mjcf_is_loadable_from_a_file(config, tmp_path):
    """The text a user writes to a file (to open it in MuJoCo's viewer) loads as it is."""
    path = tmp_path / "two_ur5.xml"
    path.write_text(mjcf(build_chain(config.systems["two_ur5"])))
    m = mujoco.MjModel.from_xml_path(str(path))
    assert m.nu == 12 and m.neq == 2
