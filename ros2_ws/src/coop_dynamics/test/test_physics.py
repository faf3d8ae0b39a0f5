"""The closed-chain dynamics checked against physics, not against itself."""
import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import simpson

from coop_dynamics import load_distribution as ld
from coop_dynamics.closed_chain import (inverse_dynamics, internal_torques, object_wrench,
                                        start_internal_directions, torque_split)
from coop_dynamics.kinematics import SingularError, grasp_offsets_world, joint_rates
from coop_dynamics.model import arm_terms, build_arm_model, build_chain
from coop_dynamics.system import Arm, Joint, Link, planar_pose
from conftest import planar_poses, smooth_trajectory
from constrained import closed_chain_model

RULES = ["torque_optimal", "min_norm", "torque_qp"]


# --- the thesis's closed-form inertia of a planar 3R arm (4.41-4.47) ---------

def thesis_inertia(q, m, l, d, xg3, yg3, I):
    """M from the kinetic-energy coefficients a1..a6 (4.42-4.47), with
    E = sum a_i (velocity products), so M11 = 2 a1, M12 = a4, ...
    Erratum: (4.42) and (4.45) print cos(q3) in the m3 l1 l2 term where the
    derivation (4.35) gives cos(q2): |v3|^2 has 2 l1 l2 qd1 (qd1 + qd2) cos(q2)."""
    c2, c3 = math.cos(q[1]), math.cos(q[2])
    s3 = math.sin(q[2])
    c23, s23 = math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
    m1, m2, m3 = m
    l1, l2 = l
    d1, d2 = d
    k3 = xg3 * c3 - yg3 * s3
    k23 = xg3 * c23 - yg3 * s23
    r3 = xg3**2 + yg3**2
    a1 = 0.5 * (m1 * d1**2 + m2 * d2**2 + m2 * l1**2 + 2 * m2 * l1 * d2 * c2 + m3 * l1**2 + m3 * l2**2
                + 2 * m3 * l1 * l2 * c2 + 2 * m3 * l2 * k3 + 2 * m3 * l1 * k23 + m3 * r3 + sum(I))
    a2 = 0.5 * (m2 * d2**2 + m3 * l2**2 + 2 * m3 * l2 * k3 + m3 * r3 + I[1] + I[2])
    a3 = 0.5 * (m3 * r3 + I[2])
    a4 = (m2 * d2**2 + m2 * l1 * d2 * c2 + m3 * l2**2 + m3 * l1 * l2 * c2 + m3 * l1 * k23
          + 2 * m3 * l2 * k3 + m3 * r3 + I[1] + I[2])
    a5 = m3 * r3 + m3 * l1 * k23 + m3 * l2 * k3 + I[2]
    a6 = m3 * r3 + m3 * l2 * k3 + I[2]
    return np.array([[2 * a1, a4, a5], [a4, 2 * a2, a6], [a5, a6, 2 * a3]])


def test_crba_equals_thesis_closed_form_inertia():
    rng = np.random.default_rng(1)
    m, l, d, I = (4.0, 3.0, 1.5), (0.4, 0.35), (0.18, 0.15), (0.05, 0.03, 0.004)
    xg3, yg3 = 0.07, 0.02
    links = (Link(0.4, (0.18, 0.0), 4.0, 0.05), Link(0.35, (0.15, 0.0), 3.0, 0.03),
             Link(0.15, (xg3, yg3), 1.5, 0.004))
    joints = tuple(Joint(f"j{i}", -3, 3, 1, math.inf, 1) for i in range(3))
    am = build_arm_model(Arm("a", planar_pose(0.3, -0.2, 0.4), links, joints, np.eye(4)), np.zeros(3))
    for _ in range(50):
        q = rng.uniform(-math.pi, math.pi, 3)
        M = pin.crba(am.model, am.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(M, thesis_inertia(q, m, l, d, xg3, yg3, I), rtol=0, atol=1e-12)


def test_thesis_misprint_is_real():
    """The printed a1 term (cos(q3) where cos(q2) belongs) disagrees with the
    suite's model (pinocchio's crba) off q2 = q3; the corrected one agrees."""
    m, l, d, I = (4.0, 3.0, 1.5), (0.4, 0.35), (0.18, 0.15), (0.05, 0.03, 0.004)
    links = (Link(0.4, (0.18, 0.0), 4.0, 0.05), Link(0.35, (0.15, 0.0), 3.0, 0.03), Link(0.15, (0.07, 0.0), 1.5, 0.004))
    joints = tuple(Joint(f"j{i}", -3, 3, 1, math.inf, 1) for i in range(3))
    am = build_arm_model(Arm("a", planar_pose(), links, joints, np.eye(4)), np.zeros(3))
    q = np.array([0.3, 0.2, 1.1])
    M = pin.crba(am.model, am.data, q)
    M_ok = thesis_inertia(q, m, l, d, 0.07, 0.0, I)
    printed = M_ok[0, 0] + 2 * m[2] * l[0] * l[1] * (math.cos(q[2]) - math.cos(q[1]))
    assert M[0, 0] == pytest.approx(M_ok[0, 0], abs=1e-12)
    assert abs(printed - M[0, 0]) > 0.1


# --- energy balance -----------------------------------------------------------

def total_energy(chain, Qs, Qds, X, V):
    E = np.zeros(len(X))
    for am, Q, Qd in zip(chain.arms, Qs, Qds):
        for k in range(len(Q)):
            E[k] += pin.computeKineticEnergy(am.model, am.data, Q[k], Qd[k])
            E[k] += pin.computePotentialEnergy(am.model, am.data, Q[k])
    obj = chain.system.object
    v, w = V[:, :3], V[:, 3:]
    E += 0.5 * obj.mass * np.sum(v * v, axis=1) - obj.mass * X[:, :3, 3] @ chain.system.gravity
    if chain.system.object_rotates:
        I_W = X[:, :3, :3] @ obj.inertia @ np.transpose(X[:, :3, :3], (0, 2, 1))
        E += 0.5 * np.einsum("ni,nij,nj->n", w, I_W, w)
    return E


@pytest.mark.parametrize("rule", RULES)
def test_energy_balance(preset, rule):
    chain, scenario = preset
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, scenario, N=2001)
    dyn = inverse_dynamics(chain, Qs, Qd, Qdd, rule=rule)
    power = sum(np.sum(tau * qd, axis=1) for tau, qd in zip(dyn.tau, Qd))
    E = total_energy(chain, Qs, Qd, X, V)
    work = simpson(power, x=t)
    scale = simpson(np.abs(power), x=t)
    assert scale > 1e-3                     # the trajectory does real work
    assert abs(work - (E[-1] - E[0])) < 1e-6 * scale
    # and at every instant: power = dE/dt (central differences, O(h^2))
    dE = np.gradient(E, t, edge_order=2)
    assert np.abs(power - dE)[5:-5].max() < 1e-4 * np.abs(power).max()


# --- constrained forward dynamics --------------------------------------------

def constrained(chain):
    model, cms = closed_chain_model(chain)
    data = model.createData()
    cmodels = pin.StdVec_RigidConstraintModel()
    cdatas = pin.StdVec_RigidConstraintData()
    for c in cms:
        cmodels.append(c)
        cdatas.append(c.createData())
    pin.initConstraintDynamics(model, data, cmodels, cdatas)
    return model, data, cmodels, cdatas


@pytest.mark.parametrize("rule", ["torque_optimal", "min_norm"])
def test_constrained_forward_dynamics_gives_back_the_accelerations(preset, rule):
    chain, scenario = preset
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, scenario, N=41, seed=3)
    dyn = inverse_dynamics(chain, Qs, Qd, Qdd, rule=rule)
    model, data, cmodels, cdatas = constrained(chain)
    prox = pin.ProximalSettings(1e-14, 1e-10, 200)
    for k in range(0, len(t), 4):
        q = np.concatenate([Q[k] for Q in Qs])
        v = np.concatenate([x[k] for x in Qd])
        tau = np.concatenate([x[k] for x in dyn.tau])
        a = pin.constraintDynamics(model, data, q, v, tau, cmodels, cdatas, prox)
        np.testing.assert_allclose(a, np.concatenate([x[k] for x in Qdd]), atol=1e-7, rtol=1e-7)


def test_planned_internal_wrenches_squeeze_without_moving_anything(preset):
    """The planner's internal directions: N(lambda) spans null(G) along the
    whole path (smoothly, from N0 at the start), and adding their torques
    E nu to any rule's torques leaves the motion unchanged under pinocchio's
    constrained forward dynamics (the squeeze is all the closed chain feels)."""
    chain, scenario = preset
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, scenario, N=41, seed=3)
    N0 = start_internal_directions(chain, X[0])
    G = ld.grasp_matrix(chain, X)
    r, m = G.shape[1:]
    assert N0.shape == (m, m - r)
    Nk = ld.internal_basis(G, ld.wrench_weights(chain, X), N0)
    np.testing.assert_allclose(np.einsum("nrm,nmi->nri", G, Nk), 0.0, atol=1e-12)
    np.testing.assert_allclose(Nk[0], N0, atol=1e-12)
    assert min(np.linalg.svd(Nk[k], compute_uv=False).min() for k in range(len(t))) > 0.1   # full rank
    assert np.abs(np.diff(Nk, axis=0)).max() < 0.2       # smooth: no sign or order flips
    dyn = inverse_dynamics(chain, Qs, Qd, Qdd, rule="torque_optimal")
    terms = [arm_terms(am, Q, dynamics=False) for am, Q in zip(chain.arms, Qs)]
    E = internal_torques(chain, X, [tm.J for tm in terms], N0)
    lim = np.concatenate([am.spec.limits("effort") for am in chain.arms])
    nu = np.random.default_rng(1).normal(0, 20.0, (len(t), m - r))
    squeezed = np.concatenate(dyn.tau, axis=1) + np.einsum("nji,ni->nj", E, nu) * lim
    model, data, cmodels, cdatas = constrained(chain)
    prox = pin.ProximalSettings(1e-14, 1e-10, 200)
    for k in range(0, len(t), 4):
        q = np.concatenate([Q[k] for Q in Qs])
        v = np.concatenate([x[k] for x in Qd])
        a = pin.constraintDynamics(model, data, q, v, squeezed[k], cmodels, cdatas, prox)
        np.testing.assert_allclose(a, np.concatenate([x[k] for x in Qdd]), atol=1e-7, rtol=1e-7)
    assert np.abs(squeezed - np.concatenate(dyn.tau, axis=1)).max() > 1.0   # it did squeeze


def test_forward_dynamics_detects_wrong_torques(config):
    """The check above can fail: 1 % more torque on one joint changes the motion."""
    chain = build_chain(config.system_of("demo"))
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, config.scenarios["demo"], N=5)
    dyn = inverse_dynamics(chain, Qs, Qd, Qdd)
    model, data, cmodels, cdatas = constrained(chain)
    tau = np.concatenate([x[2] for x in dyn.tau])
    tau[0] *= 1.01
    a = pin.constraintDynamics(model, data, np.concatenate([Q[2] for Q in Qs]),
                               np.concatenate([x[2] for x in Qd]), tau, cmodels, cdatas,
                               pin.ProximalSettings(1e-14, 1e-10, 200))
    assert np.abs(a - np.concatenate([x[2] for x in Qdd])).max() > 1e-3


# --- the object's equations and the arms' equations ---------------------------

@pytest.mark.parametrize("rule", RULES)
def test_object_newton_euler_and_arm_equations(preset, rule):
    chain, scenario = preset
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, scenario, N=101, seed=5)
    dyn = inverse_dynamics(chain, Qs, Qd, Qdd, rule=rule)
    obj = chain.system.object
    # Newton: sum of forces = m (a - g), with the object's motion from the spline
    F = sum(w[:, :3] for w in dyn.wrench)
    np.testing.assert_allclose(F[:, :2], obj.mass * (A[:, :3] - chain.system.gravity)[:, :2], atol=1e-9)
    # Euler about C: sum (n_a + r_a x f_a) = I wdot + w x I w  (planar: z)
    moment = sum(w[:, 3:] + np.cross(r, w[:, :3]) for w, r in zip(dyn.wrench, grasp_offsets_world(chain, X)))
    expected = object_wrench(chain, X, V, A)[:, 3:]
    if chain.system.object_rotates:
        np.testing.assert_allclose(moment[:, 2], expected[:, 2], atol=1e-9)
    else:
        np.testing.assert_allclose(moment[:, 2], 0.0, atol=1e-9)
    # each arm: Gamma = rnea (free arm) + J^T w
    for am, rows, Q, qd, qdd, tau, w in zip(chain.arms, chain.grasp_rows, Qs, Qd, Qdd, dyn.tau, dyn.wrench):
        for k in range(0, len(Q), 10):
            pin.computeJointJacobians(am.model, am.data, Q[k])
            pin.updateFramePlacements(am.model, am.data)
            J = pin.getFrameJacobian(am.model, am.data, am.tool, pin.LOCAL_WORLD_ALIGNED)
            expect = pin.rnea(am.model, am.data, Q[k], qd[k], qdd[k]) + J.T @ w[k]
            np.testing.assert_allclose(tau[k], expect, atol=1e-9)
    assert all(np.isfinite(x).all() for x in dyn.tau)


def test_internal_wrenches_do_not_move_the_object(preset):
    chain, scenario = preset
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, scenario, N=51)
    dyn = inverse_dynamics(chain, Qs, Qd, Qdd, rule="torque_optimal")
    F = sum(w[:, :3] for w in dyn.internal)
    M = sum(w[:, 3:] + np.cross(r, w[:, :3]) for w, r in zip(dyn.internal, grasp_offsets_world(chain, X)))
    np.testing.assert_allclose(F, 0.0, atol=1e-9)
    np.testing.assert_allclose(M, 0.0, atol=1e-9)


# --- statics and symmetry -----------------------------------------------------

def test_statics_virtual_work(preset):
    """At rest, Gamma . qd = dU/dt for any motion the closed chain allows:
    the torques hold exactly the gravity load of arms and object."""
    chain, scenario = preset
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, scenario, N=21)
    zero = [np.zeros_like(q) for q in Qs]
    dyn = inverse_dynamics(chain, Qs, zero, zero)
    g = chain.system.gravity
    lhs = sum(np.sum(tau * qd, axis=1) for tau, qd in zip(dyn.tau, Qd))
    rhs = -chain.system.object.mass * V[:, :3] @ g
    for am, Q, qd in zip(chain.arms, Qs, Qd):
        rhs += np.array([pin.computeGeneralizedGravity(am.model, am.data, Q[k]) @ qd[k] for k in range(len(Q))])
    np.testing.assert_allclose(lhs, rhs, atol=1e-9)


def mirror_case(config):
    chain = build_chain(config.system_of("demo"))
    X = planar_poses(np.array([[0.0, 0.45, 0.0], [0.0, 0.55, 0.0]]))
    return chain, X


def test_mirror_symmetric_layout(config):
    """vertical_3r is mirror-symmetric about x = 0: an object on the axis, at
    rest or moving along it, gives mirrored torques (Gamma_right = -Gamma_left)
    and, under the minimum-norm rule, equal-share forces and no internal force."""
    chain, X = mirror_case(config)
    from coop_dynamics.closure import solve_ik
    Qs = solve_ik(chain, X, [-1, 1])
    np.testing.assert_allclose(Qs[1][:, 0], math.pi - Qs[0][:, 0], atol=1e-12)
    V = np.zeros((2, 6))
    A = np.zeros((2, 6))
    V[:, 1], A[:, 1] = 0.3, 1.7                       # vertical motion, on the axis
    Qd, Qdd, _ = joint_rates(chain, Qs, X, V, A)
    for rule in ("min_norm", "torque_optimal"):
        dyn = inverse_dynamics(chain, Qs, Qd, Qdd, rule=rule)
        np.testing.assert_allclose(dyn.tau[1], -dyn.tau[0], atol=1e-9)
        np.testing.assert_allclose(dyn.wrench[1][:, 0], -dyn.wrench[0][:, 0], atol=1e-9)
        np.testing.assert_allclose(dyn.wrench[1][:, 1], dyn.wrench[0][:, 1], atol=1e-9)
    dyn = inverse_dynamics(chain, Qs, Qd, Qdd, rule="min_norm")
    assert dyn.max_internal_force < 1e-9
    # each arm carries half the weight and inertia of the object
    m = chain.system.object.mass
    np.testing.assert_allclose(dyn.wrench[0][:, 1], 0.5 * m * (1.7 + 9.81), atol=1e-9)


# --- the H / T^2 + G split ----------------------------------------------------

@pytest.mark.parametrize("rule", ["torque_optimal", "min_norm"])
def test_torque_split_is_exact(preset, rule):
    chain, scenario = preset
    # a shape in normalised time: T = 1 trajectory
    lam, X, Vp, Ap, Qs, Qp, Qpp = smooth_trajectory(chain, scenario, T=1.0, N=41)
    terms = [arm_terms(am, Q, dynamics=False) for am, Q in zip(chain.arms, Qs)]
    H, G = torque_split(chain, Qs, Qp, Qpp, terms, X, Vp, Ap, rule=rule)
    for T in (0.3, 1.0, 2.7):
        dyn = inverse_dynamics(chain, Qs, [q / T for q in Qp], [q / T**2 for q in Qpp], rule=rule)
        psi = np.concatenate(dyn.ratio, axis=1)
        np.testing.assert_allclose(psi, H / T**2 + G, atol=1e-10)


def test_torque_split_refuses_nonlinear_rule(preset):
    chain, scenario = preset
    lam, X, Vp, Ap, Qs, Qp, Qpp = smooth_trajectory(chain, scenario, T=1.0, N=5)
    with pytest.raises(ValueError, match="not linear"):
        torque_split(chain, Qs, Qp, Qpp, None, X, Vp, Ap, rule="torque_qp")


# --- the rules themselves -----------------------------------------------------

def test_torque_optimal_minimises_normalised_torques(preset):
    chain, scenario = preset
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, scenario, N=31)
    opt = inverse_dynamics(chain, Qs, Qd, Qdd, rule="torque_optimal")
    mn = inverse_dynamics(chain, Qs, Qd, Qdd, rule="min_norm")
    cost = lambda d: sum(np.sum(r * r, axis=1) for r in d.ratio)
    assert np.all(cost(opt) <= cost(mn) + 1e-12)


def test_torque_qp_reports_infeasibility_and_fixes_what_it_can(config):
    """Within the limits the QP keeps the torque-optimal distribution; just
    beyond them (torque-optimal peaks above 1) it moves the internal forces
    to stay feasible; far beyond what any distribution can do it says so."""
    chain = build_chain(config.system_of("demo"))
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, config.scenarios["demo"], N=21)

    def run(scale, rule):
        return inverse_dynamics(chain, Qs, [q * math.sqrt(scale) for q in Qd],
                                [q * scale for q in Qdd], rule=rule)
    qp, opt = run(1.0, "torque_qp"), run(1.0, "torque_optimal")
    assert qp.rule == "torque_qp" and opt.feasible and qp.feasible and not qp.qp_infeasible.any()
    np.testing.assert_allclose(np.concatenate(qp.tau, 1), np.concatenate(opt.tau, 1), atol=1e-9)
    qp, opt = run(40.0, "torque_qp"), run(40.0, "torque_optimal")
    assert not opt.feasible and qp.feasible and not qp.qp_infeasible.any()
    qp, opt = run(400.0, "torque_qp"), run(400.0, "torque_optimal")
    assert qp.qp_infeasible.any() and not qp.feasible
    assert qp.peak_ratio < opt.peak_ratio
    # the QP's torques still satisfy the object's equations
    F = sum(w[:, :3] for w in qp.wrench)
    np.testing.assert_allclose(F, qp.object_wrench[:, :3], atol=1e-8)


# --- singular configurations and unrealisable grasps --------------------------

def test_singular_configuration_names_arm_and_sample(config):
    chain = build_chain(config.system_of("seed_example1"))
    Q1 = np.array([[0.1, 0.5], [0.1, 0.2], [0.1, 0.0], [0.1, -0.1]])   # sample 2: stretched
    Q2 = Q1.copy()
    z = np.zeros_like(Q1)
    with pytest.raises(SingularError, match=r"arm arm1, sample 2: singular"):
        inverse_dynamics(chain, [Q1, Q2], [z, z], [z, z])


def test_rigid_grasp_on_two_joint_arm_is_refused(config):
    from coop_dynamics.kinematics import check_rank
    chain = build_chain(config.system_of("seed_example1"))
    t = arm_terms(chain.arms[0], np.array([[0.3, 1.0]]))
    with pytest.raises(SingularError, match="arm arm1.*2 joints cannot realise 3 grasp constraints"):
        check_rank("arm1", t.J[:, [0, 1, 5], :])


def _bounded_ls_by_enumeration(G, A, b, W):
    """The exact minimiser of ||A w + b||^2 s.t. G w = W, |A w + b| <= 1 (one
    sample): every assignment of the inequalities to lower bound / upper
    bound / free, the equality-constrained minimiser of each, the best
    feasible one (a convex QP's optimum minimises its own active face)."""
    import itertools
    r, m = G.shape
    best, best_f = None, np.inf
    for signs in itertools.product((-1, 0, 1), repeat=A.shape[0]):
        act = [i for i, s in enumerate(signs) if s]
        E = np.vstack([G, A[act]]) if act else G
        e = np.concatenate([W, [signs[i] - b[i] for i in act]])
        if np.linalg.matrix_rank(E) < len(E):
            continue
        K = np.block([[2 * A.T @ A, E.T], [E, np.zeros((len(E), len(E)))]])
        try:
            sol = np.linalg.solve(K, np.concatenate([-2 * A.T @ b, e]))
        except np.linalg.LinAlgError:
            continue
        w = sol[:m]
        psi = A @ w + b
        f = float(psi @ psi)
        if np.abs(psi).max() <= 1 + 1e-9 and f < best_f:
            best, best_f = w, f
    return best


def test_torque_qp_is_the_bounded_least_squares_optimum(config, monkeypatch):
    """Where the torque-optimal torques exceed the limits, torque_qp's
    wrenches are the exact optimum of the bounded problem (against an
    exhaustive active-set enumeration), to 1e-7 of the normalised torques,
    and reported infeasible exactly where no wrench keeps the limits."""
    from coop_dynamics import load_distribution as ld
    chain = build_chain(config.system_of("demo"))
    t, X, V, A_, Qs, Qd, Qdd = smooth_trajectory(chain, config.scenarios["demo"], N=21)
    seen = {}
    real = ld.torque_qp
    monkeypatch.setattr(ld, "torque_qp", lambda G, A, b, W: seen.update(G=G, A=A, b=b, W=W) or real(G, A, b, W))
    inverse_dynamics(chain, Qs, [q * math.sqrt(60.0) for q in Qd], [q * 60.0 for q in Qdd], rule="torque_qp")
    G, A, b, W = seen["G"], seen["A"], seen["b"], seen["W"]
    w, infeasible = real(G, A, b, W)
    w0 = ld.torque_optimal(G, A, b[..., None], W[..., None])[..., 0]
    over = np.flatnonzero(np.abs(np.einsum("nim,nm->ni", A, w0) + b).max(axis=1) > 1.0)
    assert len(over) >= 5 and 0 < infeasible.sum() < len(over)
    for k in over:
        exact = _bounded_ls_by_enumeration(G[k], A[k], b[k], W[k])
        assert (exact is None) == infeasible[k]            # infeasible exactly where no wrench fits
        if exact is not None:
            np.testing.assert_allclose(A[k] @ w[k] + b[k], A[k] @ exact + b[k], atol=1e-7)


@pytest.mark.parametrize("scenario", ["seed_example1", "seed_example2", "seed_example3", "demo",
                                      "ur5_box_lift_turn", "baxter_box_transfer"])
def test_the_published_wrenches_balance(config, scenario):
    """The object wrench as published is what the grasps apply (each grasp
    wrench moved to the centre of mass, summed: force and moment), and with
    the bearing part it is the object's Newton-Euler wrench; on the presets
    whose gravity is along the joint axes the bearing part is the weight."""
    sc = config.scenarios[scenario]
    chain = build_chain(config.system_of(scenario))
    t, X, V, A, Qs, Qd, Qdd = smooth_trajectory(chain, sc, N=15)
    dyn = inverse_dynamics(chain, Qs, Qd, Qdd, rule="torque_qp")
    C = X[:, :3, 3]
    F = sum(w[:, :3] for w in dyn.wrench)
    from coop_dynamics.kinematics import grasp_offsets_world
    M = sum(w[:, 3:] + np.cross(r, w[:, :3]) for w, r in zip(dyn.wrench, grasp_offsets_world(chain, X)))
    scale = 1.0 + np.abs(dyn.object_wrench).max()
    np.testing.assert_allclose(F, dyn.object_wrench[:, :3], atol=1e-9 * scale)
    np.testing.assert_allclose(M, dyn.object_wrench[:, 3:], atol=1e-9 * scale)
    np.testing.assert_allclose(dyn.object_wrench + dyn.bearing_wrench, object_wrench(chain, X, V, A), atol=1e-12 * scale)
    g = chain.system.gravity
    if chain.system.planar and abs(g[2]) > 0:           # horizontal plane: the weight goes to the bearings
        np.testing.assert_allclose(dyn.bearing_wrench[:, 2], -chain.system.object.mass * g[2], rtol=1e-12)
        assert np.abs(F[:, 2]).max() == 0.0
    if not chain.system.planar:
        assert np.abs(dyn.bearing_wrench).max() == 0.0


def test_rank_conditions_equal_the_svd_and_flag_singular_jacobians():
    """The 2 x 2 closed form against numpy's SVD (1e-14 absolute, 1e-5
    relative near rank loss), exact zeros where a Jacobian is singular;
    other shapes by SVD."""
    from coop_dynamics.kinematics import rank_conditions
    rng = np.random.default_rng(5)
    for n in (2, 3):
        J = rng.normal(size=(2000, n, n))
        J[:3] = 0.0                                           # no joint moves the tool
        J[3:6, 1] = 2.5 * J[3:6, 0]                           # rows dependent: singular
        J[6:1000, 1] = 2.5 * J[6:1000, 0] + 1e-7 * rng.normal(size=(994, n))     # rcond ~1e-8
        s = np.linalg.svd(J, compute_uv=False)
        want = s[:, -1] / np.maximum(s[:, 0], 1e-300)
        got = rank_conditions(J)
        assert np.abs(got - want).max() <= 1e-14
        assert np.all(got[:3] == 0.0) and np.all(got[3:6] <= 1e-15)
        assert np.abs(got[6:] / want[6:] - 1).max() <= 1e-5


def test_singular_samples_are_those_the_svd_finds():
    """The determinant pre-check clears only samples the SVD clears too:
    on Jacobians whose reciprocal condition numbers straddle the floor
    (1e-9 .. 1e-3, and exact rank loss), the samples flagged and their
    numbers are the SVD's, on square 2 x 2 .. 6 x 6 and wide ones."""
    from coop_dynamics.kinematics import SINGULAR_RCOND, singular_samples
    rng = np.random.default_rng(8)
    for r, n in ((2, 2), (3, 3), (6, 6), (3, 4)):
        U = np.linalg.qr(rng.normal(size=(3000, r, r)))[0]
        V = np.linalg.qr(rng.normal(size=(3000, n, n)))[0][..., :r]
        s = np.sort(rng.uniform(0.2, 3.0, size=(3000, r)), axis=1)[:, ::-1].copy()
        s[:, -1] = s[:, 0] * 10.0 ** rng.uniform(-9, -3, size=3000)
        s[:10, -1] = 0.0
        J = U @ (s[:, :, None] * V.transpose(0, 2, 1))
        sv = np.linalg.svd(J, compute_uv=False)
        want = sv[:, -1] / sv[:, 0]
        bad, rcond = singular_samples(J)
        assert np.array_equal(bad, np.flatnonzero(~(want > SINGULAR_RCOND)))
        assert 50 < bad.size < 2950
        assert np.abs(rcond - want[bad]).max() <= 1e-12


def test_unwrap_takes_whole_turns_out_like_numpy():
    from coop_dynamics.closure import unwrap
    rng = np.random.default_rng(6)
    smooth = np.cumsum(rng.normal(0.0, 0.4, size=(400, 3)), axis=0)
    wrapped = np.arctan2(np.sin(smooth), np.cos(smooth))
    assert np.abs(unwrap(wrapped) - np.unwrap(wrapped, axis=0)).max() <= 1e-12
    assert np.abs(unwrap(wrapped) - (smooth - (smooth[0] - wrapped[0]))).max() <= 1e-12
    calm = wrapped[:5] * 0.01
    assert unwrap(calm) is calm                               # nothing wraps: no copy
