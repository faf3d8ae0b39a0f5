"""The compiled evaluator of URDF arm pairs (coop_dynamics.symbolic_spatial)
against the numeric path (pinocchio, numeric IK, numpy load distribution):
values on both spatial presets at the search's initial shapes to 1e-9, the
exact derivatives (q's by the implicit-function theorem) against central
differences of the numeric path, the Newton joints against the numeric IK,
a refined grid's reuse, the same plans, and the cache key."""
import dataclasses

import numpy as np
import pytest

from coop_dynamics import symbolic_spatial
from coop_dynamics.closure import solve_ik
from coop_dynamics.ring import NearestRing
from coop_planner import problem
from coop_dynamics.system import Config
from coop_planner.planner import PLANNING_RULE, Planner, PlanRequest
from coop_planner.search import Options

from evaluators import CONFIG, initial_paths, problems, values_checked

SPATIAL = [n for n, sc in CONFIG.scenarios.items() if not CONFIG.systems[sc.system].planar]
FIELDS = ("Q", "Qp", "Qpp", "H", "G", "E")


def _close(a, b, rtol=1e-9) -> bool:
    return np.abs(a - b).max() <= rtol * max(1.0, np.abs(b).max())


@pytest.fixture(scope="module")
def planner():
    return Planner(CONFIG)


def test_both_presets_are_modelled(planner):
    assert SPATIAL
    for name in SPATIAL:
        chain = planner.chain(CONFIG.scenarios[name].system)
        assert symbolic_spatial.supported(chain, PLANNING_RULE)
        assert planner.compiled(chain.system.name) is not None


@pytest.mark.parametrize("name", SPATIAL)
def test_values_equal_the_numeric_path(planner, name):
    """Joints, rates, torque split and internal torques; no elbow (URDF arms)."""
    assert values_checked(planner, name, FIELDS + ("elbow",)) >= 3, name


@pytest.mark.parametrize("name", SPATIAL)
def test_derivatives_equal_central_differences(planner, name):
    """D (q', q'', H, G, E and q in c, c', c''; q's through the IK) against
    central differences of the numeric path, column by column."""
    fast, ref, s = problems(planner, name)
    lam, c, cp, cpp = next(initial_paths(planner, s, ref))
    D = fast._derivatives(fast.samples(lam, c, cp, cpp, internal=True))
    z = [c, cp, cpp]
    col = 0
    for o in range(3):
        for j in range(ref.dim):
            h = 1e-5
            vals = []
            for sign in (1.0, -1.0):
                moved = [a.copy() for a in z]
                moved[o][:, j] += sign * h
                m = ref.samples(lam, *moved, internal=True)
                vals.append(np.hstack([m.Qp, m.Qpp, m.H, m.G, m.E.transpose(0, 2, 1).reshape(len(lam), -1), m.Q]))
            fd = (vals[0] - vals[1]) / (2 * h)
            assert np.abs(D[:, :, col] - fd).max() <= 1e-5 * max(1.0, float(np.abs(fd).max())), (name, o, j)
            col += 1


@pytest.mark.parametrize("name", SPATIAL)
def test_newton_joints_equal_the_numeric_ik_and_a_far_start_falls_back(planner, name, monkeypatch):
    """Joints by Newton from another shape's joints equal the numeric IK's
    from the posture (1e-10 rad); from joints that are not near (another
    branch's distance) Newton starts from the nearest samples solved
    before, without the numeric IK, or, where none were, the numeric IK
    answers: the same joints either way."""
    fast, ref, s = problems(planner, name)
    paths = list(initial_paths(planner, s, ref))
    first = fast.samples(*paths[0])
    lam, c, cp, cpp = paths[1]
    want = ref.samples(lam, c, cp, cpp)
    got = fast.samples(lam, c, cp, cpp)
    assert np.abs(got.Q - want.Q).max() <= 1e-10
    z = np.hstack([c, cp, cpp])
    newton = fast.compiled.newton(z, first.Q, fast._inputs[0])
    assert newton is not None and np.abs(newton - want.Q).max() <= 1e-10
    far = (lam, first.Q + 1.0)                                            # a start 1 rad away
    numeric = []
    monkeypatch.setattr(problem, "solve_ik", lambda *a: numeric.append(1) or solve_ik(*a))
    assert np.abs(fast._spatial_joints(lam, z, far) - want.Q).max() <= 1e-10
    assert not numeric                                                    # from the solved samples
    fast._solved = NearestRing(8, fast._solved.weights, Q=(want.Q.shape[1],))          # none solved
    assert np.abs(fast._spatial_joints(lam, z, far) - want.Q).max() <= 1e-10
    assert numeric                                                        # none solved: the numeric IK
    start = fast.samples(lam[:1], c[:1], cp[:1], cpp[:1])
    assert np.array_equal(start.Q[0], got.Q[0])                          # converged joints stay bitwise


def test_a_refined_grid_reuses_the_samples_it_holds(planner):
    """A refinement of a shape's grid evaluates only its new samples and
    gives every field the fresh evaluation's values (the new samples' joints
    by Newton from the coarse grid's: 1e-12)."""
    name = SPATIAL[0]
    search = planner._search(planner.settings(PlanRequest(scenario=name)))
    knots = search.knots_of(search.candidates()[0])
    coarse = search.shape(knots, np.linspace(0.0, 1.0, 21))
    lam = np.unique(np.concatenate([coarse.lam, np.linspace(0.0, 1.0, 57)]))
    want = search.shape(knots, lam)
    evaluated, compiled = [], search.p.compiled

    class Counting:
        def __getattr__(self, attr):
            return getattr(compiled, attr)

        def __call__(self, z, *args):
            evaluated.append(len(z))
            return compiled(z, *args)
    search.p.compiled = Counting()
    got = search.shape(knots, lam, known=coarse)
    search.p.compiled = compiled
    assert sum(evaluated) == len(lam) - len(coarse.lam)
    held = np.isin(lam, coarse.lam)
    assert np.array_equal(got.Q[held], coarse.Q)
    for field in ("Q", "Qp", "Qpp", "H", "G"):
        assert _close(getattr(got, field), getattr(want, field), 1e-10), field


@pytest.mark.parametrize("name", SPATIAL)
def test_the_same_plans_or_faster_ones(planner, name):
    """Plans with the compiled functions and without: the same T to the
    search's tolerance (exact derivatives against finite differences) where
    no clearance shapes the plan; where one does (the search's steps then
    differ: the numeric path differences the clearance on coarser probes)
    no slower, to the resolution of the search's stopping rule
    (``Options.stall_rtol``: both paths reach ur5_over_barrier's optimum,
    1.0328 s, within it). Both plans hold every limit (the planner's dense
    check)."""
    a = planner.plan(PlanRequest(scenario=name))
    b = Planner(CONFIG, compiled=False).plan(PlanRequest(scenario=name))
    if CONFIG.scenarios[name].environment:
        assert a.T <= b.T * (1 + Options().stall_rtol)
    else:
        assert a.T == pytest.approx(b.T, rel=1e-5)


def test_the_cache_key_covers_the_systems_numbers(planner):
    """The arms' and the object's numbers are constants of the compiled
    expressions: a heavier object is another key (another library), the
    same system the same key."""
    name = CONFIG.scenarios[SPATIAL[0]].system
    system = CONFIG.systems[name]
    heavy = dataclasses.replace(system, object=dataclasses.replace(system.object, mass=system.object.mass + 1.0))
    changed = Planner(Config({**CONFIG.systems, name: heavy}, CONFIG.scenarios))
    key = symbolic_spatial.key(planner.chain(name), PLANNING_RULE)
    assert symbolic_spatial.key(Planner(CONFIG).chain(name), PLANNING_RULE) == key
    assert symbolic_spatial.key(changed.chain(name), PLANNING_RULE) != key


def test_chains_it_does_not_model_use_the_numeric_path(planner):
    """A linear rule only; planar chains are symbolic's."""
    chain = planner.chain(CONFIG.scenarios[SPATIAL[0]].system)
    assert symbolic_spatial.compiled(chain, "torque_qp") is None
    assert symbolic_spatial.compiled(planner.chain(CONFIG.scenarios["demo"].system), PLANNING_RULE) is None
