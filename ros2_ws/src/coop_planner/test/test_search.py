"""The search: on a problem with a known optimum (one joint, a double
integrator with only an acceleration limit: bang-bang is optimal,
T* = 2 sqrt(d / a_max); a C2 cubic spline's piecewise-linear acceleration
can only approach it, the switch takes one knot segment), and its
derivatives against finite differences."""
import math

import numpy as np
import pytest

from coop_planner.problem import JointSamples
from coop_planner.search import Options, Search
from coop_planner.spline import basis, moving_knot_spline


class DoubleIntegrator:
    """q = c: the spline is the joint itself."""

    def __init__(self, d: float, a_max: float):
        self.start, self.goal = np.zeros(1), np.array([d])
        self.dim = 1
        self.lower, self.upper = np.array([-d]), np.array([2 * d])
        self.qd_max, self.qdd_max = np.array([np.inf]), np.array([a_max])
        self.joint_names = ["q"]

    def samples(self, lam, c, cp, cpp, dynamic=True, near=None, internal=False):
        return JointSamples(lam, c, None, c, cp, cpp)

    def straight(self, K, fractions=None):
        s = np.linspace(0, 1, K + 2)[1:-1] if fractions is None else fractions
        return s[:, None] * self.goal

    def joint_interpolations(self, K, fractions=None):
        return []


@pytest.mark.parametrize("d,a_max", [(1.0, 2.0), (0.3, 15.0)])
def test_minimum_time_within_half_a_percent_of_bang_bang(d, a_max):
    p = DoubleIntegrator(d, a_max)
    res = Search(p, Options(knots=10, torque_limits=False, per_segment=16, max_iterations=400)).run()
    T_bb = 2 * math.sqrt(d / a_max)
    assert res.timing.binding == "acceleration"
    assert T_bb <= res.timing.T <= 1.005 * T_bb, (res.timing.T, T_bb)
    # and the straight-line start (a cubic in time, T = sqrt(6 d / a)) was far worse
    assert math.sqrt(6 * d / a_max) > 1.2 * res.timing.T


@pytest.mark.parametrize("timings,starts,perturbations", [(("even",), 1, False), (("even",), 2, True),
                                                          (("rest_to_rest", "even"), 2, False)])
def test_random_perturbations_are_ranked_only_where_too_few_base_shapes_hold(timings, starts, perturbations):
    """The double integrator has one base shape per start timing (its
    straight path): the random perturbations are timed, and can be
    polished, only where those are fewer than the starts asked for."""
    search = Search(DoubleIntegrator(1.0, 2.0), Options(knots=4, torque_limits=False, start_timings=timings,
                                                          starts=starts, max_iterations=60))
    ranked, rank = [], search._rank
    search._rank = lambda xs: ranked.append(len(xs)) or rank(xs)
    res = search.run()
    assert res.timing is not None and res.starts == starts
    base = len(timings)
    assert ranked == ([base, base + Options.random_candidates] if perturbations else [base])


def test_basis_reproduces_the_spline():
    rng = np.random.default_rng(1)
    lam = np.linspace(0, 1, 57)
    for zea in (False, True):
        y = rng.normal(size=(6, 3))
        sp = moving_knot_spline(y[0], y[-1], y[1:-1], zea)
        for B, k in zip(basis(4, lam, zea), range(3)):
            np.testing.assert_allclose(B @ y, sp(lam, k), atol=1e-10)


@pytest.mark.parametrize("scenario,criterion", [("demo", "min_time"), ("demo", "time_torque_power"),
                                                ("seed_example1", "time_torque"),
                                                ("ur5_box_lift_turn", "time_torque_power")])
@pytest.mark.parametrize("internal", [False, True], ids=["shape", "shape+internal_wrench"])
def test_sample_local_jacobians_match_finite_differences_in_the_knots(config, scenario, criterion, internal):
    """The search's derivatives (per-sample sensitivities chained through the
    spline basis; with the planned internal wrench, also in its spline
    values) against plain forward differences of whole shapes."""
    from coop_dynamics.closure import endpoint_pose, scenario_branches
    from coop_dynamics.model import build_chain
    from coop_planner.problem import ClosedChainProblem
    sc = config.scenarios[scenario]
    chain = build_chain(config.system_of(scenario))
    p = ClosedChainProblem(chain, endpoint_pose(chain, sc.start), endpoint_pose(chain, sc.goal),
                           scenario_branches(chain, sc))
    s = Search(p, Options(criterion=criterion, knots=3, torque_limits=True, per_segment=6, mu=0.4, alpha=0.3))
    rng = np.random.default_rng(0)
    x = s.scaled(p.straight(3)) + rng.normal(0, 0.003, 3 * p.dim)
    if internal:            # both parts, whatever gravity does: the derivatives hold either way
        s.nu_parts, s.nu_scale = 2, np.array([0.3, 2.0])
        x = np.concatenate([x, rng.normal(0, 0.2, 2 * 5 * p.n_internal)])
    T = 0.7
    J = s.constraint_jacobian(x, T)
    grad = s.cost_gradient(x, T)
    h = 1e-6
    g0 = s._g(s.evaluate(x)[0], T)
    F0 = s._cost(s.evaluate(x)[0], T)
    for i in range(len(x)):
        xi = x.copy()
        xi[i] += h
        si = s.evaluate(xi)[0]
        fd = (s._g(si, T) - g0) / h
        np.testing.assert_allclose(J[:, i], fd, rtol=1e-3, atol=1e-4 * max(1.0, np.abs(fd).max()))
        assert abs(grad[i] - (s._cost(si, T) - F0) / h) <= 1e-3 * max(1.0, abs(grad[i]))
    dT = 1e-6
    np.testing.assert_allclose(J[:, -1], (s._g(s.evaluate(x)[0], T + dT) - g0) / dT, rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("parts", [0, 1, 2])
def test_decision_is_the_inverse_of_knots_of_and_nu_of(config, parts):
    """The exchange step restarts from a plan's (knots, internal): the
    decision vector they come from, exactly."""
    from coop_dynamics.closure import endpoint_pose, scenario_branches
    from coop_dynamics.model import build_chain
    from coop_planner.problem import ClosedChainProblem
    sc = config.scenarios["demo"]
    chain = build_chain(config.system_of("demo"))
    p = ClosedChainProblem(chain, endpoint_pose(chain, sc.start), endpoint_pose(chain, sc.goal),
                           scenario_branches(chain, sc))
    s = Search(p, Options(knots=3))
    rng = np.random.default_rng(1)
    x = rng.uniform(0.2, 0.8, 3 * p.dim)
    if parts:
        s.nu_parts, s.nu_scale = parts, np.array([0.3, 2.0])
        x = np.concatenate([x, rng.normal(0, 0.5, parts * 5 * p.n_internal)])
    np.testing.assert_allclose(s.decision(s.knots_of(x), s.nu_of(x)), x, rtol=0, atol=1e-14)


@pytest.mark.parametrize("settle", [0, 8, 12])
def test_the_squeeze_polish_is_judged_only_after_its_settle_iterations(config, settle):
    """``Options.squeeze_settle_iterations``: with a stall test that every
    iterate passes (stall_rtol unbounded), the squeeze polish of
    seed_example3's dynamic plan (its shape searched first, without it)
    ends at the first iteration after both its settle iterations and the
    stall window (``Options.stall_iterations``)."""
    import dataclasses
    from coop_planner.planner import Planner, PlanRequest
    planner = Planner(config)
    search = planner._search(planner.settings(PlanRequest(scenario="seed_example3", mode="dynamic")))
    search.o = dataclasses.replace(search.o, internal_forces=False)
    search.run()
    search.o = dataclasses.replace(search.o, stall_rtol=math.inf, squeeze_settle_iterations=settle)
    before = search.iterations
    search.refine_internal()
    assert search.iterations - before == max(settle, search.o.stall_iterations) + 1


def test_refine_on_adds_the_samples_and_never_returns_worse(config):
    """seed_example2 (dynamic): the exchange step's search grid holds the
    added samples, and its best shape is no worse on that grid than the
    shape it started from."""
    from coop_planner.planner import Planner, PlanRequest
    planner = Planner(config)
    search = planner._search(planner.settings(PlanRequest(scenario="seed_example2", mode="dynamic")))
    res = search.run()
    extra = np.linspace(0.05, 0.95, 37)
    x0 = search.decision(res.knots, res.internal)
    out = search.refine_on(extra, res.knots, res.internal)
    assert np.isin(extra, search.lam).all()
    start_cost = search.timing(search.shape(res.knots, internal=res.internal)).cost
    assert out.timing.cost <= start_cost * (1 + 1e-12)
    assert len(x0) == search.n_knot + search.nu_parts * (search.o.knots + 2) * search.p.n_internal


@pytest.mark.parametrize("d,a_max", [(1.0, 2.0), (0.3, 15.0)])
def test_both_solvers_reach_the_same_double_integrator_optimum(d, a_max):
    """The SQP (DAQP's QPs) and scipy's SLSQP, the same method with another
    QP solver, from the same starts: the same T to 1e-6."""
    Ts = [Search(DoubleIntegrator(d, a_max), Options(criterion="min_time", torque_limits=False, knots=6,
                                                     solver=solver)).run().timing.T
          for solver in ("sqp", "slsqp")]
    assert Ts[0] == pytest.approx(Ts[1], rel=1e-6)


@pytest.mark.parametrize("scenario,mode", [("seed_example1", "kinematic"), ("seed_example2", "dynamic")])
def test_both_solvers_plan_the_same_closed_chain_transfer(config, scenario, mode):
    """A preset's plan (the squeeze polish and the exchange step included)
    by either solver, the SQP without its bound on T's steps (SLSQP has
    none; with it seed_example1 ends in another local optimum, 1.9e-4
    above), the squeeze polish run until the solver converges (the stall
    test, from its 13th iteration, stops the two at different points of
    its crawl: seed_example2 dynamic 2.1e-5 apart): the same T to 1e-5
    (each converges to its own rounding of the same local optimum)."""
    from coop_planner.planner import Defaults, Planner, PlanRequest
    Ts = [Planner(config, Defaults(solver=solver, t_keep=0.0, squeeze_settle_iterations=Options.max_iterations)).plan(
        PlanRequest(scenario=scenario, mode=mode)).T for solver in ("sqp", "slsqp")]
    assert Ts[0] == pytest.approx(Ts[1], rel=1e-5)


def test_an_unknown_solver_is_refused():
    with pytest.raises(ValueError, match="unknown solver 'ipopt'; solvers: sqp, slsqp"):
        Search(DoubleIntegrator(1.0, 2.0), Options(solver="ipopt"))


@pytest.mark.parametrize("t_keep", [-0.1, 1.0])
def test_a_bound_on_t_outside_its_range_is_refused(t_keep):
    with pytest.raises(ValueError, match=r"accepted: 0 <= t_keep < 1 \(0: no bound\)"):
        Search(DoubleIntegrator(1.0, 2.0), Options(t_keep=t_keep))


@pytest.mark.parametrize("scenario", ["demo", "seed_example1_around_post", "ur5_over_barrier"])
def test_the_ranking_measures_clearance_only_until_it_has_its_starts(config, scenario, monkeypatch):
    """``Search._rank`` measures the clearance in cost order until
    ``Options.starts`` shapes hold it, and ranks the same starts as every
    shape evaluated in full (the clearance makes a shape infeasible, never
    cheaper): a post and a barrier in the way, or nothing."""
    from coop_planner.planner import Planner, PlanRequest
    planner = Planner(config)
    settings = planner.settings(PlanRequest(scenario=scenario))
    lazy, full = planner._search(settings), planner._search(settings)
    xs = lazy.candidates()
    every = sorted(((t.cost, x) for x in xs for _, t in [full.evaluate(x)] if t is not None and t.feasible),
                   key=lambda r: r[0])[:lazy.o.starts]
    measured = []
    measure = type(lazy.p).measure_clearance
    monkeypatch.setattr(type(lazy.p), "measure_clearance", lambda p, s, *a: measured.append(1) or measure(p, s, *a))
    ranked = lazy._rank(xs)
    assert [(c, x.tobytes()) for c, x, _ in ranked] == [(c, x.tobytes()) for c, x in every]
    timed = [t for x in xs for _, t in [full.evaluate(x)] if t is not None]
    misses = sum(1 for t in timed if not t.feasible and t.reason.startswith("collision"))
    holding = sum(1 for t in timed if t.feasible) + misses          # every limit but the clearance
    assert len(measured) <= min(lazy.o.starts + misses, holding), (len(measured), misses, holding)
    if scenario == "demo":                                          # nothing in the way: only the starts
        assert len(measured) == lazy.o.starts < holding
    if every:
        assert lazy.best[0] == every[0][0]
    else:                                                           # blocked: every shape measured
        assert lazy.best is None and len(measured) == misses == holding


@pytest.mark.parametrize("join_radius", [-0.01, math.inf, math.nan])
def test_a_join_radius_outside_its_range_is_refused(join_radius):
    with pytest.raises(ValueError, match=r"accepted: a finite value >= 0 \(0: never join\)"):
        Search(DoubleIntegrator(1.0, 2.0), Options(join_radius=join_radius))


def test_an_iterate_joins_an_earlier_optimum_only_near_it_nearly_feasible_and_no_better():
    """``Search._joins``: within join_radius (RMS of the scaled knot values),
    the largest violation at most JOIN_VIOLATION, and no better than the
    optimum by more than stall_rtol by either cost (the iterate's, its
    shape's at the closed-form T); never with join_radius 0."""
    from coop_planner.search import JOIN_VIOLATION
    p = DoubleIntegrator(1.0, 2.0)
    s = Search(p, Options(knots=4, torque_limits=False, join_radius=0.03))
    xo = s.scaled(p.straight(4))
    x = xo + 0.02
    c = s.evaluate(x)[1].cost                              # the shape's cost at its closed-form T
    rtol, ok = s.o.stall_rtol, np.array([0.2, -0.5 * JOIN_VIOLATION])
    assert s._joins(x, c, ok, [(c, xo)])
    assert s._joins(x, c * 1.5, ok, [(c * (1 + 0.5 * rtol), xo)])
    assert not s._joins(x, c * (1 - 2 * rtol), ok, [(c, xo)])       # the iterate is better: polishes on
    assert not s._joins(x, c * 1.5, ok, [(c * (1 + 2 * rtol), xo)])  # its shape is better: polishes on
    assert not s._joins(x, c, np.array([0.2, -2 * JOIN_VIOLATION]), [(c, xo)])
    assert not s._joins(xo + 0.031, c, ok, [(0.5 * c, xo)])        # outside the radius
    assert s._joins(xo + 0.029, c, ok, [(0.5 * c, xo)])
    assert not s._joins(x, c, ok, [])
    assert s._joins(x, c, ok, [(0.5 * c, xo + 0.5), (c, xo)])      # any earlier optimum
    s.o.join_radius = 0.0
    assert not s._joins(x, c, ok, [(c, xo)])


@pytest.mark.parametrize("start_timings", [(), ("evenly",), ("even", "rest")])
def test_unknown_or_no_start_timings_are_refused(start_timings):
    with pytest.raises(ValueError, match="start_timings"):
        Search(DoubleIntegrator(1.0, 2.0), Options(start_timings=start_timings))


def test_the_ranking_takes_the_faster_of_both_start_timings(config):
    """The initial shapes come in both timings (``Options.start_timings``)
    and the ranking picks by closed-form cost: where the accelerations bind
    (demo) a rest-to-rest shape starts (14 iterations against 29 from even
    ones alone), where only velocities do (seed_example3 with 4 uniform
    knots, its evenly timed joint interpolation 1.63 s against 2.26 s rest
    to rest) an even one, whose plan is 1.6 % faster than the rest-to-rest
    starts' alone. Either way within the search's stall resolution (1e-4,
    ``Options.stall_rtol``) of the better timing alone (demo: +1.5e-5
    against the even starts' optimum, reached in twice the iterations)."""
    from coop_planner.planner import Defaults, Planner, PlanRequest
    timings = {"both": ("rest_to_rest", "even"), "rest": ("rest_to_rest",), "even": ("even",)}
    for req in (PlanRequest(scenario="demo"), PlanRequest(scenario="seed_example3", knots=4, knot_spacing="uniform")):
        plans = {k: Planner(config, Defaults(start_timings=v)).plan(req) for k, v in timings.items()}
        assert plans["both"].cost <= min(plans["rest"].cost, plans["even"].cost) * (1 + Options.stall_rtol), \
            {k: p.cost for k, p in plans.items()}
        if req.scenario == "demo":
            assert plans["both"].iterations < 0.6 * plans["even"].iterations
        else:
            assert plans["both"].T < plans["rest"].T * (1 - 0.01)


@pytest.mark.parametrize("start_timings,saved", [(("even",), 5), (("rest_to_rest", "even"), 3)])
def test_a_second_start_that_joins_the_first_optimum_stops_there(config, start_timings, saved):
    """demo's two ranked starts end in one optimum; the second stops once it
    has joined it: fewer iterations, the same T (the first start's shape).
    Measured: 40 -> 29 iterations from evenly timed starts, 19 -> 14 from
    rest-to-rest ones (``Options.start_timings``), which begin nearer the
    optimum and so have less to save."""
    from coop_planner.planner import Defaults, Planner, PlanRequest
    plans = [Planner(config, Defaults(join_radius=r, start_timings=start_timings)).plan(PlanRequest(scenario="demo"))
             for r in (0.0, 0.03)]
    assert plans[1].iterations < plans[0].iterations - saved, [p.iterations for p in plans]
    assert plans[1].T == pytest.approx(plans[0].T, rel=1e-6)


def _perturbed_shape(config, scenario, mode, criterion, internal: bool, seed: int):
    """(search, x, rng) of the planner's own search of a request: x the
    straight path's knots perturbed (scaled), with both parts of a planned
    internal wrench appended where ``internal`` (as ``refine_internal``
    sets them); rng the seeded generator, to draw on."""
    from coop_planner.planner import Planner, PlanRequest
    planner = Planner(config)
    search = planner._search(planner.settings(PlanRequest(scenario=scenario, mode=mode, criterion=criterion)))
    rng = np.random.default_rng(seed)
    x = search.scaled(search.p.straight(search.o.knots)) + rng.normal(0, 0.003, search.n_knot)
    if internal:
        search.nu_parts, search.nu_scale = 2, np.array([0.3, 2.0])
        x = np.concatenate([x, rng.normal(0, 0.2, 2 * (search.o.knots + 2) * search.p.n_internal)])
    return search, x, rng


@pytest.mark.parametrize("scenario,mode,criterion,internal", [
    ("demo", None, None, False), ("demo", None, "time_torque_power", True), ("seed_example2", "dynamic", None, True),
    ("seed_example1_around_post", None, "time_torque", False)])
def test_the_exact_constraint_jacobian_is_the_probes_differences(config, scenario, mode, criterion, internal):
    """On the planner's own compiled (planar) problems, with their collision
    geometry (the post near the straight line: clearance rows in use) and,
    where planned, the internal wrench: each limit's
    ``derivative`` from the compiled derivatives against its rows
    differenced on the first-order probes (the path it replaces: they
    differ by the probes' step, 1e-7 relative, on the quadratic rows) and
    against whole shapes moved in x."""
    search, x, rng = _perturbed_shape(config, scenario, mode, criterion, internal, seed=2)
    s0 = search.evaluate(x)[0]
    assert s0 is not None and search.p.derivatives(s0) is not None          # compiled: exact derivatives
    assert (s0.clearance is not None) == (scenario != "seed_example2")      # demo, seed_example1: geometry
    if scenario == "seed_example1_around_post":             # the straight line meets the post: rows in use
        assert (s0.clearance < search.p.target + search.p.margin).sum() >= 5
    T = 1.3 * search.timing(s0).T
    J = search.constraint_jacobian(x, T)
    probes = Search._row_derivatives
    try:
        Search._row_derivatives = lambda self, s: None
        J_probes = search.constraint_jacobian(x, T)
    finally:
        Search._row_derivatives = probes
    scale = np.abs(J_probes).max()
    np.testing.assert_allclose(J, J_probes, rtol=1e-5, atol=1e-6 * scale)
    g0, h = search._g(s0, T), 1e-6
    for i in rng.choice(len(x), 6, replace=False):
        xi = x.copy()
        xi[i] += h
        fd = (search._g(search.evaluate(xi)[0], T) - g0) / h
        np.testing.assert_allclose(J[:, i], fd, rtol=1e-3, atol=1e-4 * max(1.0, np.abs(fd).max()))


@pytest.mark.parametrize("scenario,mode,internal", [
    ("demo", None, False), ("seed_example2", "dynamic", True), ("seed_example1_around_post", None, True)])
def test_the_jacobian_operator_is_its_matrix(config, scenario, mode, internal):
    """What the SQP reads of the rows' Jacobian without forming it
    (``row_jacobian.EpigraphJacobian``: J d, J' lam, chosen rows) equals
    the dense matrix's, the internal wrench's columns and T's (in the
    solver's units, ``t_scale``) included; T's column against the rows
    moved in T."""
    search, x, rng = _perturbed_shape(config, scenario, mode, None, internal, seed=5)
    s0 = search.evaluate(x)[0]
    T, t_scale = 1.3 * search.timing(s0).T, 0.7
    op = search.constraint_operator(x, T, t_scale=t_scale)
    J = op.dense()
    assert J.shape == op.shape == (len(search._g(s0, T)), len(x) + 1)
    assert (op.internal is not None) == internal
    if internal:
        assert np.abs(J[:, search.n_knot:-1]).max() > 0          # the internal wrench moves the torque rows
    d = rng.normal(size=J.shape[1])
    np.testing.assert_allclose(op.dot(d), J @ d, rtol=1e-12, atol=1e-12 * np.abs(J).max() * np.abs(d).max())
    lam = np.where(rng.uniform(size=J.shape[0]) < 0.05, rng.uniform(size=J.shape[0]), 0.0)
    np.testing.assert_allclose(op.tdot(lam), J.T @ lam, rtol=1e-12, atol=1e-12 * np.abs(J).max())
    idx = rng.choice(J.shape[0], 40, replace=False)
    assert np.array_equal(op.rows(idx), J[idx]) and op.rows(idx).flags.c_contiguous
    assert op.rows(np.empty(0, int)).shape == (0, J.shape[1])            # no row near active: a QP on none
    assert np.array_equal(op.tdot(np.zeros(J.shape[0])), np.zeros(J.shape[1]))   # no multiplier (an interior optimum)
    h = 1e-6 * T
    fd = (search._g(s0, T + h) - search._g(s0, T - h)) / (2 * h)
    np.testing.assert_allclose(J[:, -1] / t_scale, fd, rtol=1e-6, atol=1e-8 * np.abs(fd).max())


@pytest.mark.parametrize("scenario,mode,criterion,internal", [
    ("demo", None, "time_torque", False), ("demo", None, "time_torque_power", True),
    ("seed_example2", "dynamic", "time_torque", True), ("seed_example1_around_post", None, "time_torque_power", False)])
def test_the_exact_cost_gradient_is_the_probes_differences(config, scenario, mode, criterion, internal):
    """The criterion's gradient from the compiled derivatives
    (``Criterion.integrand_derivatives``) against the integrands
    differenced on the first-order probes (the path it replaces) and
    against whole shapes moved in x."""
    search, x, rng = _perturbed_shape(config, scenario, mode, criterion, internal, seed=4)
    s0 = search.evaluate(x)[0]
    assert search._exact(s0) is not None                     # compiled: exact derivatives
    exact = search._dens_derivative(s0)
    probes = search._local(s0, search._dens)
    np.testing.assert_allclose(exact, probes, rtol=1e-5, atol=1e-6 * np.abs(probes).max())
    T = 1.3 * search.timing(s0).T
    grad, F0, h = search.cost_gradient(x, T), search._cost(s0, T), 1e-6
    for i in rng.choice(len(x), 6, replace=False):
        xi = x.copy()
        xi[i] += h
        assert abs(grad[i] - (search._cost(search.evaluate(xi)[0], T) - F0) / h) <= 1e-3 * max(1.0, abs(grad[i]))


@pytest.mark.parametrize("scenario,mode,criterion,internal", [
    ("demo", None, "time_torque", False), ("demo", None, "time_torque_power", True),
    ("seed_example2", "dynamic", "time_torque", True), ("vertical_3r_time_torque", None, None, True)])
def test_the_residuals_jacobian_gives_the_cost_gradient(config, scenario, mode, criterion, internal):
    """The mixed criteria as sums of squares in the search's variables
    (``Search.residual_jacobian``: F = mu T + 1/2 sum_n w_n |r_n|^2, J
    through the spline basis, the internal wrench's splines and T in the
    solver's units): F from the residuals is the search's cost, J' W r + mu
    is its exact gradient (``cost_gradient``, tested against whole shapes
    moved), and the Gauss-Newton Hessian (``cost_hessian``) is J' W J, symmetric
    positive semi-definite, in the polish's scaling (F / t_scale in T / t_scale)."""
    search, x, _ = _perturbed_shape(config, scenario, mode, criterion, internal, seed=6)
    s0 = search.evaluate(x)[0]
    T, t_scale = 1.3 * search.timing(s0).T, 0.6
    r, J = search.residual_jacobian(x, T, t_scale)
    assert J.shape == r.shape + (len(x) + 1,)
    mu = search.criterion.mu
    assert mu * T + 0.5 * search.w @ np.sum(r * r, axis=1) == pytest.approx(search._cost(s0, T), rel=1e-12)
    grad = search.cost_gradient(x, T)
    from_residuals = np.einsum("n,nra,nr->a", search.w, J, r) + np.r_[np.zeros(len(x)), mu * t_scale]
    np.testing.assert_allclose(from_residuals, np.r_[grad[:-1], grad[-1] * t_scale], rtol=1e-9,
                               atol=1e-10 * np.abs(grad).max())
    H = search.cost_hessian(x, T, t_scale)
    np.testing.assert_allclose(H, np.einsum("n,nra,nrb->ab", search.w, J, J) / t_scale, rtol=1e-10,
                               atol=1e-13 * np.abs(H).max())
    np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-13 * np.abs(H).max())
    assert np.linalg.eigvalsh(H).min() >= -1e-9 * np.abs(H).max()
    if internal:                       # the squeeze's columns move the residuals
        assert np.abs(J[:, :, search.n_knot:-1]).max() > 0


def test_minimum_time_has_no_cost_hessian(config):
    """F = T: the SQP keeps BFGS (``cost_hessian`` None)."""
    search, x, _ = _perturbed_shape(config, "demo", None, "min_time", False, seed=1)
    s0 = search.evaluate(x)[0]
    assert search.cost_hessian(x, search.timing(s0).T) is None


@pytest.mark.parametrize("scenario,shape", [("ur5_box_lift_turn", "plan"), ("ur5_over_barrier", "plan"),
                                            ("seed_example1_around_post", "plan"), ("ur5_over_barrier", "straight"),
                                            ("seed_example1_around_post", "straight")])
def test_the_exact_clearance_derivative_is_the_probes_differences(config, plan_of, scenario, shape):
    """The clearance rows' derivative (``problem.clearance_derivative``:
    from the closest pairs' witness points where they are apart,
    differenced where they penetrate) against the clearance differenced on
    the probes that move c (the path it replaces): on the plan's shape
    moved a little (every pair apart) and on the straight path (through
    the barrier and the post: pairs in penetration), with pairs within the
    margin at several samples. (Not baxter_box_transfer: its box rests flat
    on the table at the ends, a face on a face, where the distance has no
    derivative to compare: ``test_collision`` compares the smooth cases.)"""
    from coop_planner.planner import Planner, PlanRequest
    planner = Planner(config)
    search = planner._search(planner.settings(PlanRequest(scenario=scenario)))
    rng = np.random.default_rng(5)
    knots = plan_of(scenario).knot_values if shape == "plan" else search.p.straight(search.o.knots)
    x = search.scaled(knots) + rng.normal(0, 1e-3, search.n_knot)
    s0 = search.evaluate(x)[0]
    near = s0.pair >= 0
    assert near.sum() >= 3 and (s0.clearance[near] > 0).all() == (shape == "plan")
    exact = search.p.clearance_derivative(s0)
    assert exact is not None
    probe = search.p.clearance_derivative
    try:
        search.p.clearance_derivative = lambda s: None
        probes = search._clearance_derivative(s0)
    finally:
        search.p.clearance_derivative = probe
    np.testing.assert_allclose(exact, probes, rtol=1e-4, atol=1e-6 * max(1.0, np.abs(probes).max()))
