"""The published points against a trajectory controller's interpolation:
joint_trajectory_controller's quintic through positions, velocities and
accelerations (here an independent one: the 6 x 6 Hermite system solved per
segment), evaluated at 1 kHz, must keep every velocity and acceleration limit
within 0.5 % and stay within 1e-4 rad of the plan's own continuous motion;
the fixed-period points did not (the check fails on them)."""
import numpy as np
import pytest

from coop_dynamics.closed_chain import inverse_dynamics
from coop_planner.planner import sample_times
from coop_planner.points import quintic

PRESETS = ["demo", "vertical_3r_time_torque", "seed_example1", "seed_example1_dynamic", "seed_example2",
           "seed_example3", "ur5_box_lift_turn", "baxter_box_transfer"]


def hermite5(t0, t1, p0, v0, a0, p1, v1, a1, t):
    """Position, velocity, acceleration of the quintic with those end values,
    by solving its coefficients from the six end conditions."""
    h = t1 - t0
    M = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                  [1, h, h ** 2, h ** 3, h ** 4, h ** 5], [0, 1, 2 * h, 3 * h ** 2, 4 * h ** 3, 5 * h ** 4],
                  [0, 0, 2, 6 * h, 12 * h ** 2, 20 * h ** 3]])
    c = np.linalg.solve(M, np.vstack([p0, v0, a0, p1, v1, a1]))          # (6, n)
    s = np.asarray(t) - t0
    P = np.stack([s ** k for k in range(6)], axis=1) @ c
    V = np.stack([k * s ** (k - 1) if k else 0 * s for k in range(6)], axis=1) @ c
    A = np.stack([k * (k - 1) * s ** (k - 2) if k > 1 else 0 * s for k in range(6)], axis=1) @ c
    return P, V, A


def interpolate(t, Q, Qd, Qdd, tq):
    """The controller's motion at times tq through points (t, Q, Qd, Qdd)."""
    seg = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, len(t) - 2)
    out = [np.zeros((len(tq), Q.shape[1])) for _ in range(3)]
    for k in np.unique(seg):
        m = seg == k
        for o, x in zip(out, hermite5(t[k], t[k + 1], Q[k], Qd[k], Qdd[k], Q[k + 1], Qd[k + 1], Qdd[k + 1], tq[m])):
            o[m] = x
    return out


def interpolation_ratios(planner, plan, t, Q, Qd, Qdd):
    """Peak |interpolated| / limit of velocity and acceleration, and the largest
    deviation from the plan (position rad; velocity, acceleration / limit)."""
    tq = np.arange(0.0, plan.T, 1e-3)
    Pi, Vi, Ai = interpolate(t, Q, Qd, Qdd, tq)
    Pp, Vp, Ap, _ = planner.resample(plan, tq)
    Pp, Vp, Ap = (np.hstack(x) for x in (Pp, Vp, Ap))
    chain = planner.chain(plan.system)
    vmax = np.concatenate([am.spec.limits("velocity") for am in chain.arms])
    amax = np.concatenate([am.spec.limits("acceleration") for am in chain.arms])
    scale = np.where(np.isfinite(amax), amax, np.abs(Ap).max(axis=0))
    fin = np.isfinite(amax)
    return {"velocity": float((np.abs(Vi) / vmax).max()),
            "acceleration": float((np.abs(Ai[:, fin]) / amax[fin]).max()) if fin.any() else 0.0,
            "position_error": float(np.abs(Pi - Pp).max()),
            "velocity_error": float((np.abs(Vi - Vp) / vmax).max()),
            "acceleration_error": float((np.abs(Ai - Ap) / scale).max())}


def test_the_controllers_quintic_is_the_hermite_quintic():
    rng = np.random.default_rng(3)
    p0, v0, a0, p1, v1, a1 = rng.normal(size=(6, 4, 3))
    t0, t1 = np.full(4, 0.2), np.full(4, 0.23)
    t = np.full(4, 0.2137)
    for ours, ref in zip(quintic(t0, t1, p0, v0, a0, p1, v1, a1, t),
                         zip(*[hermite5(0.2, 0.23, p0[i], v0[i], a0[i], p1[i], v1[i], a1[i], [0.2137])
                               for i in range(4)])):
        np.testing.assert_allclose(ours, np.vstack(ref), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("scenario", PRESETS)
def test_interpolated_points_keep_the_limits_and_the_plan(planner, plan_of, scenario):
    plan = plan_of(scenario)
    r = interpolation_ratios(planner, plan, plan.t, *(np.hstack(x) for x in (plan.Q, plan.Qd, plan.Qdd)))
    assert r["velocity"] <= 1.005 and r["acceleration"] <= 1.005, r
    assert r["position_error"] <= 1e-4, r
    assert r["velocity_error"] <= 0.005 and r["acceleration_error"] <= 0.005, r
    # the fixed period stays the largest spacing
    assert np.diff(plan.t).max() <= 0.01 + 1e-12 and plan.t[0] == 0.0 and plan.t[-1] == plan.T


@pytest.mark.parametrize("scenario,limit", [("seed_example2", "velocity"), ("demo", "acceleration")])
def test_the_check_fails_on_fixed_period_points(planner, plan_of, scenario, limit):
    """The points at the fixed 10 ms period, as published before: the same
    interpolation leaves the plan and a limit."""
    plan = plan_of(scenario)
    t = sample_times(plan.T, 0.01)
    Q, Qd, Qdd, _ = planner.resample(plan, t)
    r = interpolation_ratios(planner, plan, t, *(np.hstack(x) for x in (Q, Qd, Qdd)))
    assert r[limit] > 1.005 or r[f"{limit}_error"] > 0.005, r


def test_feed_forward_efforts_interpolate_within_the_limits(planner, plan_of):
    """seed_example1_dynamic squeezes the object: the efforts are torque_qp's
    torques at the points, and linear interpolation between points (what the
    controller does) stays within 0.5 % of the limits of the torques the
    same rule needs at every ms."""
    plan = plan_of("seed_example1_dynamic", effort=True)
    assert plan.distribution == "torque_qp" and plan.effort is not None
    chain = planner.chain(plan.system)
    tq = np.arange(0.0, plan.T, 1e-3)
    Q, Qd, Qdd, _ = planner.resample(plan, tq)
    need = np.hstack(inverse_dynamics(chain, Q, Qd, Qdd, rule=plan.distribution).tau)
    E = np.hstack(plan.effort)
    lin = np.stack([np.interp(tq, plan.t, E[:, j]) for j in range(E.shape[1])], axis=1)
    emax = np.concatenate([am.spec.limits("effort") for am in chain.arms])
    assert (np.abs(lin) / emax).max() <= 1.005
    assert (np.abs(lin - need) / emax).max() <= 0.005
    # and they are that rule's torques at the points themselves
    at_points = inverse_dynamics(chain, plan.Q, plan.Qd, plan.Qdd, rule=plan.distribution).tau
    np.testing.assert_allclose(E, np.hstack(at_points), atol=1e-9)
