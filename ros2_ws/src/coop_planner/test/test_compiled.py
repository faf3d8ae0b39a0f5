"""The compiled evaluator (coop_dynamics.symbolic) against the numeric path
(pinocchio, closed-form IK, numpy load distribution): values on every
planar preset at random shapes to 1e-9, exact derivatives against central
differences of the numeric path, the same plans, and its disk cache."""
import dataclasses
import pathlib

import numpy as np
import pytest

from coop_dynamics import symbolic
from coop_dynamics.kinematics import SingularError
from coop_dynamics.system import Config
from coop_planner.planner import PLANNING_RULE, Planner, PlanRequest
from coop_planner.problem import ShapeError
from coop_planner.spline import basis

from evaluators import CONFIG, initial_paths, problems, values_checked

PLANAR = [n for n, sc in CONFIG.scenarios.items() if CONFIG.systems[sc.system].planar]


@pytest.fixture(scope="module")
def planner():
    return Planner(CONFIG)


@pytest.mark.parametrize("name", PLANAR)
def test_values_equal_the_numeric_path(planner, name):
    assert values_checked(planner, name, ("Q", "Qp", "Qpp", "H", "G", "E", "elbow")) >= 3, name


@pytest.mark.parametrize("name", PLANAR)
def test_derivatives_equal_central_differences(planner, name):
    """D (the derivatives of q', q'', H, G, E, elbow and q in c, c', c'')
    against central differences of the numeric path, column by column."""
    fast, ref, s = problems(planner, name)
    for lam, c, cp, cpp in initial_paths(planner, s, ref):
        try:
            ref.samples(lam, c, cp, cpp)
        except ShapeError:
            continue
        got = fast.samples(lam, c, cp, cpp, internal=True)
        D = fast._derivatives(got)
        z = [c, cp, cpp]
        col = 0
        for o in range(3):
            for j in range(ref.dim):
                h = 1e-6 * max(1.0, float(np.abs(z[o][:, j]).max()))
                vals = []
                for sign in (1.0, -1.0):
                    moved = [a.copy() for a in z]
                    moved[o][:, j] += sign * h
                    s = ref.samples(lam, *moved, internal=True)
                    vals.append(np.hstack([s.Qp, s.Qpp, s.H, s.G, s.E.transpose(0, 2, 1).reshape(len(lam), -1),
                                           s.elbow, s.Q]))
                fd = (vals[0] - vals[1]) / (2 * h)
                scale = max(1.0, float(np.abs(fd).max()))
                assert np.abs(D[:, :, col] - fd).max() <= 1e-5 * scale, (name, o, j)
                col += 1
        return
    pytest.fail(f"{name}: no evaluable random path")


@pytest.mark.parametrize("name", ["demo", "seed_example1_dynamic", "seed_example2"])
def test_the_same_plans(planner, name):
    """Plans with the compiled evaluator and without it: the same T (the
    search takes the same steps: exact derivatives differ from the numeric
    path's finite differences only in the last digits)."""
    a = planner.plan(PlanRequest(scenario=name))
    b = Planner(CONFIG, compiled=False).plan(PlanRequest(scenario=name))
    assert a.T == pytest.approx(b.T, rel=1e-6)


def test_chunks_and_padding_give_each_sample_its_own_values(planner):
    """More samples than a chunk, not a multiple of the padding: every
    output equals the function evaluated on each sample alone, bitwise
    (a sample's values do not depend on the others evaluated with it)."""
    fast, _, s = problems(planner, "demo")
    search = planner._search(s)
    lam = np.linspace(0.0, 1.0, 2 * symbolic.CHUNK + symbolic.PAD // 2 + 1)
    y = np.vstack([fast.start, search.knots_of(search.candidates()[1]), fast.goal])
    B = basis(search.o.knots, lam, search.o.zero_end_acceleration, search.o.knot_spacing)
    z = np.hstack([b @ y for b in B])
    def outputs(x):
        return list(fast.compiled(x, *fast._inputs))[:-1] + [fast.compiled.derivatives(x, *fast._inputs)]
    together = outputs(z)
    for n in (0, symbolic.CHUNK - 1, symbolic.CHUNK, len(lam) - 1):
        alone = outputs(z[n:n + 1])
        for name, a, b in zip(symbolic.OUTPUTS, together, alone):
            assert np.array_equal(a[n], b[0]), (name, n)
    assert len(together[0]) == len(lam)


@pytest.mark.parametrize("name", ["demo", "seed_example1_dynamic"])
def test_a_refined_grid_reuses_the_samples_it_holds(planner, name):
    """A shape on a refined grid given its samples on the coarser one
    (``known``, the final timing's rounds): every field bitwise equal to
    evaluating every sample; a different shape's samples are not reused."""
    s = planner.settings(PlanRequest(scenario=name))
    search = planner._search(s)
    a, b = (search.knots_of(x) for x in search.candidates()[:2])
    coarse = search.shape(a, np.linspace(0.0, 1.0, 41))
    lam = np.unique(np.concatenate([coarse.lam, np.linspace(0.0, 1.0, 97)]))
    fresh = search.shape(a, lam)
    evaluated, compiled = [], search.p.compiled

    class Counting:                                     # counts the samples whose values are evaluated
        def __getattr__(self, attr):
            return getattr(compiled, attr)

        def __call__(self, z, *args, **kw):
            evaluated.append(len(z))
            return compiled(z, *args, **kw)
    cases = ((a, coarse, len(lam) - len(coarse.lam)), (b, coarse, len(lam)), (a, fresh, 0))
    for knots, known, count in cases:                    # a refinement, another shape, the same grid
        want = search.shape(knots, lam)
        search.p.compiled = Counting()
        got = search.shape(knots, lam, known=known)
        search.p.compiled = compiled
        assert sum(evaluated) == count, (name, evaluated)       # samples the function evaluated
        evaluated.clear()
        for field in ("Q", "Qp", "Qpp", "H", "G", "elbow", "clearance", "pair"):
            assert np.array_equal(getattr(got, field), getattr(want, field)), (name, field)
        assert np.array_equal(search.p._derivatives(got), search.p._derivatives(want))


@pytest.mark.parametrize("name", ["demo", "seed_example1", "seed_example3"])
def test_the_kinematic_functions_are_the_full_ones_without_the_torques(planner, name):
    """The kinematic parts (what a plan without torques evaluates) give
    the full functions' q, q', q'', elbow and Jr, and their derivatives
    the full D's rows of q', q'', elbow and q, to rounding; a kinematic
    shape's exact derivatives have those fields and no torques'."""
    fast, _, s = problems(planner, name)
    search = planner._search(s)
    lam = np.linspace(0.0, 1.0, 37)
    y = np.vstack([fast.start, search.knots_of(search.candidates()[1]), fast.goal])
    B = basis(search.o.knots, lam, search.o.zero_end_acceleration, search.o.knot_spacing)
    z = np.hstack([b @ y for b in B])
    full, kin = fast.compiled(z, *fast._inputs), fast.compiled(z, *fast._inputs, kinematic=True)
    for i, field in enumerate(symbolic.OUTPUTS[:-1]):
        if field in ("H", "G", "E"):
            assert kin[i] is None, field
        else:
            np.testing.assert_allclose(kin[i], full[i], rtol=0, atol=1e-12, err_msg=field)
    D, Dk = fast.compiled.derivatives(z, *fast._inputs), fast.compiled.derivatives(z, *fast._inputs, kinematic=True)
    n, arms = full[0].shape[1], full[6].shape[1]
    rows = np.r_[0:2 * n, D.shape[1] - arms - n:D.shape[1]]          # q', q'' first; elbow, q last
    assert Dk.shape == (len(lam), len(rows), z.shape[1])
    np.testing.assert_allclose(Dk, D[:, rows], rtol=0, atol=1e-9 * max(1.0, float(np.abs(D).max())))
    c, cp, cpp = np.split(z, 3, axis=1)
    k = fast.samples(lam, c, cp, cpp, dynamic=False)
    d, ds = fast.samples(lam, c, cp, cpp), fast.derivatives(k)
    assert k.H is None and ds["H"] is None and ds["G"] is None and ds["E"] is None
    for field in ("Qp", "Qpp", "elbow"):
        np.testing.assert_allclose(ds[field], fast.derivatives(d)[field], rtol=0, atol=1e-9, err_msg=field)


def test_a_refined_grid_checks_the_rank_of_its_new_samples_and_names_them(planner):
    """The rank check of a refinement round sees only the new samples and
    names a singular one by its index on the whole grid."""
    fast, _, _ = problems(planner, "demo")
    width = sum(len(rows) * am.n for am, rows in zip(fast.chain.arms, fast.chain.grasp_rows))
    Jr = np.random.default_rng(3).normal(size=(12, width))
    Jr[7] = 0.0                                               # singular at sample 7
    new = np.zeros(12, bool)
    new[[2, 7, 9]] = True
    with pytest.raises(SingularError, match="sample 7:"):
        fast._check_ranks(Jr, new)
    new[7] = False                                            # held from a round that checked it
    fast._check_ranks(Jr, new)
    with pytest.raises(SingularError, match="sample 7:"):
        fast._check_ranks(Jr, np.ones(12, bool))


def test_physical_numbers_are_inputs(planner):
    """A heavier object changes the torques, not the compiled function: the
    same function gives the numeric path's torques for the changed system."""
    name = "demo"
    system = CONFIG.systems[CONFIG.scenarios[name].system]
    heavy = dataclasses.replace(system, object=dataclasses.replace(system.object, mass=5.0))
    changed = Planner(Config({**CONFIG.systems, system.name: heavy}, CONFIG.scenarios))
    assert changed.compiled(system.name) is planner.compiled(system.name)
    fast, ref, s = problems(changed, name)
    lam, c, cp, cpp = next(initial_paths(changed, s, ref))
    got, want = fast.samples(lam, c, cp, cpp), ref.samples(lam, c, cp, cpp)
    base = problems(planner, name)[1].samples(lam, c, cp, cpp)
    assert np.abs(want.G - base.G).max() > 1e-3                       # the mass shows
    assert np.abs(got.G - want.G).max() <= 1e-9 * np.abs(want.G).max()


def test_the_cache_is_keyed_and_never_stale(tmp_path, monkeypatch):
    """Built once into the cache directory, loaded from it after; its name
    carries a digest of the structure, this module's source and casadi's
    version, so a changed module (or casadi) never loads an old file."""
    monkeypatch.setenv("COOP_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(symbolic, "_LOADED", {})
    chain = Planner(CONFIG).chain(CONFIG.scenarios["seed_example2"].system)
    ev = symbolic.compiled(chain, PLANNING_RULE)
    files = sorted(tmp_path.glob("*.so"))
    assert ev is not None and len(files) == len(symbolic.PARTS) == 4   # values and derivatives, full and kinematic
    monkeypatch.setattr(symbolic, "_LOADED", {})
    mtimes = [f.stat().st_mtime_ns for f in files]
    assert symbolic.compiled(chain, PLANNING_RULE) is not None
    assert [f.stat().st_mtime_ns for f in files] == mtimes             # loaded, not rebuilt
    key = symbolic.structure(chain, PLANNING_RULE)
    before = symbolic._name(key)
    source = symbolic._SOURCE
    assert source == pathlib.Path(symbolic.__file__).read_bytes()     # the digest covers the module itself
    monkeypatch.setattr(symbolic, "_SOURCE", source + b"# changed")
    assert symbolic._name(key) != before                               # a changed module: another file
    monkeypatch.setattr(symbolic, "_SOURCE", source)
    monkeypatch.setattr(symbolic.ca, "__version__", "0.0.0")
    assert symbolic._name(key) != before                               # another casadi: another file


def test_an_unwritable_cache_builds_for_this_process(tmp_path, monkeypatch):
    """A cache directory that cannot be created (a file stands in its way):
    the function is built into a temporary directory and works."""
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("COOP_CACHE_DIR", str(blocker / "cache"))
    monkeypatch.setattr(symbolic, "_LOADED", {})
    chain = Planner(CONFIG).chain(CONFIG.scenarios["seed_example2"].system)
    assert symbolic.compiled(chain, PLANNING_RULE) is not None
    assert not (blocker / "cache").exists()


def test_without_a_compiler_the_numeric_path_is_used_and_said(monkeypatch, tmp_path):
    monkeypatch.setenv("COOP_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(symbolic, "_LOADED", {})
    monkeypatch.setattr(symbolic.shutil, "which", lambda name: None)
    chain = Planner(CONFIG).chain(CONFIG.scenarios["seed_example2"].system)
    with pytest.warns(UserWarning, match="no C compiler"):
        assert symbolic.compiled(chain, PLANNING_RULE) is None
    with pytest.warns(UserWarning, match="no C compiler"):
        plan = Planner(CONFIG).plan(PlanRequest(scenario="seed_example2"))   # planned numerically
    assert plan.T == pytest.approx(Planner(CONFIG, compiled=False).plan(PlanRequest(scenario="seed_example2")).T)
