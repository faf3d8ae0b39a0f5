"""Plans executed in MuJoCo: closed-loop tracking of every preset, the
feed-forward torques alone, the thesis's saturation case, the grasp wrenches
against the dynamics', and holding between motions.

Bounds (README, "Simulation"): closed loop (PD at 10 Hz, critically
damped) on plans whose torques fit their limits: object <= 0.5 mm, joints <=
2e-3 rad (measured: 0.05-0.21 mm, <= 9.1e-4 rad); feed-forward only: object
<= 2 mm over the transfer (measured 0.19-1.02 mm; it grows with the step: a
torque held over each 1 ms step)."""
import numpy as np
import pytest

from coop_dynamics.closed_chain import inverse_dynamics
from coop_sim.controllers import Controllers, default_gains
from coop_sim.offline import plan_trajectories, rule_torques, run_plan
from coop_sim.workcell import Workcell

OBJECT_BOUND = 0.5e-3
JOINT_BOUND = 2e-3
FEED_FORWARD_BOUND = 2e-3
DYNAMIC = ["demo", "vertical_3r_time_torque", "seed_example1_dynamic", "ur5_box_lift_turn", "baxter_box_transfer"]
KINEMATIC = ["seed_example1", "seed_example2", "seed_example3"]
DYNAMIC_VARIANT = {"seed_example1": ("seed_example1_dynamic", None)}     # the preset of that transfer


def _torques(planner, plan):
    """The plan's own load distribution at its points (what effort=True publishes)."""
    return rule_torques(planner.chain(plan.system), plan, plan.distribution)


@pytest.mark.parametrize("scenario", DYNAMIC)
def test_dynamic_plans_track_closed_loop(planner, plan_of, scenario):
    plan = plan_of(scenario)
    tr, _ = run_plan(planner.chain(plan.system), plan, 1.0, _torques(planner, plan))
    assert not tr.replaced and tr.steps >= round(plan.T / 1e-3)
    assert tr.object_position < OBJECT_BOUND
    assert max(tr.joint_error) < JOINT_BOUND


@pytest.mark.parametrize("scenario", KINEMATIC)
def test_kinematic_plans_saturate_the_motors_and_their_dynamic_plans_track(planner, plan_of, scenario):
    """The thesis's examples limit velocities only: their torques exceed the
    limits (the dynamics node says so), the saturating motors cannot follow:
    they saturate at least for as long as the plan asks more torque than
    they have (then on, PD fights the error the shortfall left), and the
    object leaves its path by centimetres. The same transfers planned in
    dynamic mode track."""
    plan = plan_of(scenario)
    chain = planner.chain(plan.system)
    E = _torques(planner, plan)
    demand = inverse_dynamics(chain, plan.Q, plan.Qd, plan.Qdd, rule=plan.distribution)
    assert demand.peak_ratio > 1.05
    over = np.max([np.abs(r).max(axis=1) for r in demand.ratio], axis=0) > 1.0
    over_time = np.trapezoid(over.astype(float), plan.t) / plan.T      # share of the motion beyond a limit
    tr, _ = run_plan(chain, plan, 1.0, E)
    assert over_time > 0.01 and tr.saturated >= over_time * tr.steps
    assert tr.object_position > 10e-3
    dyn = plan_of(*DYNAMIC_VARIANT.get(scenario, (scenario, "dynamic")))
    tr, _ = run_plan(chain, dyn, 1.0, _torques(planner, dyn))
    assert tr.object_position < OBJECT_BOUND and max(tr.joint_error) < JOINT_BOUND


def test_feed_forward_alone_carries_the_object_and_a_2_percent_error_shows(planner, plan_of):
    plan = plan_of("demo")
    chain = planner.chain(plan.system)
    E = _torques(planner, plan)
    exact, _ = run_plan(chain, plan, 0.0, E)
    assert exact.object_position < FEED_FORWARD_BOUND
    wrong, _ = run_plan(chain, plan, 0.0, [E[0] * 1.02, E[1]])
    assert wrong.object_position > 5 * exact.object_position


def test_a_start_between_two_steps_changes_nothing(planner, plan_of):
    """A trajectory's start (its header.stamp) falls anywhere within a 1 ms
    step: the step that holds it carries the new feed-forward for its part
    of the step only. On the feed-forward alone, where nothing corrects a
    shifted impulse, the object's error is the same for every phase
    (measured: 0.766-0.768 mm over seven phases; with the effort sampled at
    one instant it was 0.77-4.2 mm)."""
    plan = plan_of("seed_example1_dynamic")
    chain = planner.chain(plan.system)
    E = _torques(planner, plan)
    errors = [run_plan(chain, plan, 0.0, E, lead=0.05 + phase)[0].object_position for phase in (0.0, 0.17e-3, 0.5e-3)]
    assert max(errors) - min(errors) < 0.02 * min(errors)


def test_the_plans_load_distribution_tracks_where_the_torque_optimal_rule_saturates(planner, plan_of):
    """Seed example 1 (dynamic) squeezes the object to keep its torque limits
    (torque_qp); the torque-optimal rule's torques of the same motion exceed
    them, the motors clip them and the object leaves its path."""
    plan = plan_of("seed_example1_dynamic")
    chain = planner.chain(plan.system)
    assert plan.distribution == "torque_qp"
    qp, opt = rule_torques(chain, plan, "torque_qp"), rule_torques(chain, plan, "torque_optimal")
    limits = [am.spec.limits("effort") for am in chain.arms]
    assert max(float(np.abs(t / l).max()) for t, l in zip(qp, limits)) <= 1 + 1e-6
    assert max(float(np.abs(t / l).max()) for t, l in zip(opt, limits)) > 1.1
    ff_qp, _ = run_plan(chain, plan, 0.0, qp)
    ff_opt, _ = run_plan(chain, plan, 0.0, opt)
    assert ff_qp.object_position < FEED_FORWARD_BOUND and ff_qp.saturated == 0
    assert ff_opt.object_position > 10e-3 and ff_opt.saturated > 0
    cl_qp, _ = run_plan(chain, plan, 1.0, qp)
    cl_opt, _ = run_plan(chain, plan, 1.0, opt)
    assert cl_qp.object_position < OBJECT_BOUND
    assert cl_opt.saturated > 3 * cl_qp.saturated and cl_opt.object_position > 2 * cl_qp.object_position


@pytest.mark.parametrize("scenario", ["demo", "ur5_box_lift_turn"])
def test_grasp_wrenches_are_the_dynamics_wrenches(planner, plan_of, scenario):
    """With the plan's torques applied, MuJoCo's constraint forces at the
    grasps are the wrenches the closed-chain dynamics assigned (the torques
    fix the internal force too). Measured: 1.5 % (demo), 1.3 % (UR5) of the peak."""
    plan = plan_of(scenario)
    chain = planner.chain(plan.system)
    dyn = inverse_dynamics(chain, plan.Q, plan.Qd, plan.Qdd, rule=plan.distribution)
    cell = Workcell(chain)
    cell.set_state([Q[0] for Q in plan.Q])
    ctl = Controllers(cell, default_gains(cell))
    trs = plan_trajectories(plan, 0.0, dyn.tau)
    for a, tr in enumerate(trs):
        ctl.load(a, tr)
    errs, scale = [], max(float(np.abs(w).max()) for w in dyn.wrench)
    for k in range(1, len(plan.t) - 1, 5):
        while cell.time < plan.t[k] - 1e-9:
            ctl.step()
        sim = cell.grasp_wrenches()          # the constraint forces of the step that ended at ~t_k
        errs.append(max(float(np.abs(s - w[k]).max()) for s, w in zip(sim, dyn.wrench)))
    assert max(errs) < 0.03 * scale, (max(errs), scale)


def test_the_arms_hold_the_object_between_motions(planner, plan_of):
    plan = plan_of("demo")
    chain = planner.chain(plan.system)
    cell = Workcell(chain)
    cell.set_state([Q[0] for Q in plan.Q])
    X0 = cell.object_pose()
    ctl = Controllers(cell, default_gains(cell))
    while cell.time < 2.0:
        ctl.step()
    assert np.linalg.norm(cell.object_pose()[:3, 3] - X0[:3, 3]) < 1e-4
    assert np.abs(cell.data.qvel).max() < 1e-4
