"""The compiled clearance functions (coop_dynamics.compiled_clearance):
their cache key is the collision model's structure (a moved or resized
obstacle keeps the compiled files, one more obstacle builds others), the
file names change with the modules' sources and casadi's version, and
without a C compiler the model measures by coal, saying so, to the same
distances. (Against coal and finite differences: test_collision.)"""
import pathlib

import numpy as np
import pytest

from coop_dynamics import compiled_clearance, swept_spheres, symbolic
from coop_dynamics.collision import OBJECT, CollisionModel
from coop_dynamics.loading import load_config
from coop_dynamics.model import build_chain
from coop_dynamics.system import Obstacle
from twist_differences import along_twists

CONFIG = pathlib.Path(__file__).resolve().parents[4] / "config"


@pytest.fixture(scope="module")
def around_post():
    config = load_config(CONFIG)
    sc = config.scenarios["seed_example1_around_post"]
    return build_chain(config.systems[sc.system]), tuple(sc.environment)


def _moved(o: Obstacle, dx: float, radius: float) -> Obstacle:
    pose = o.pose.copy()
    pose[0, 3] += dx
    return Obstacle(o.name, ("cylinder", (radius, o.shape[1][1])), pose)


def test_the_key_is_the_structure(around_post, tmp_path, monkeypatch):
    chain, env = around_post
    monkeypatch.setenv("COOP_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(compiled_clearance, "_LOADED", {})
    model = CollisionModel(chain, env)
    files = sorted(tmp_path.glob("swept_*.so"))
    assert model._compiled is not None and len(files) == len(compiled_clearance.PARTS)
    mtimes = [f.stat().st_mtime_ns for f in files]
    monkeypatch.setattr(compiled_clearance, "_LOADED", {})
    moved = CollisionModel(chain, (_moved(env[0], 0.05, 0.04),))
    assert moved._compiled is not None
    assert sorted(tmp_path.glob("swept_*.so")) == files and [f.stat().st_mtime_ns for f in files] == mtimes
    assert not np.array_equal(compiled_clearance.numbers(moved), compiled_clearance.numbers(model))
    CollisionModel(chain, env + (_moved(env[0], -0.2, 0.03),))        # one more obstacle: another structure
    assert len(list(tmp_path.glob("swept_*.so"))) == 2 * len(compiled_clearance.PARTS)


def test_the_names_cover_the_sources_and_casadi(around_post, monkeypatch):
    chain, env = around_post
    key = compiled_clearance.structure(CollisionModel(chain, env, closed_forms=False))
    before = compiled_clearance._name(key)
    source = compiled_clearance._SOURCE
    assert source == (pathlib.Path(compiled_clearance.__file__).read_bytes()
                      + pathlib.Path(swept_spheres.__file__).read_bytes())
    monkeypatch.setattr(compiled_clearance, "_SOURCE", source + b"# changed")
    assert compiled_clearance._name(key) != before
    monkeypatch.setattr(compiled_clearance, "_SOURCE", source)
    monkeypatch.setattr(compiled_clearance.ca, "__version__", "0.0.0")
    assert compiled_clearance._name(key) != before


def test_without_a_compiler_coal_measures_and_says_so(around_post, tmp_path, monkeypatch):
    chain, env = around_post
    monkeypatch.setenv("COOP_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(compiled_clearance, "_LOADED", {})
    monkeypatch.setattr(symbolic.shutil, "which", lambda name: None)
    with pytest.warns(UserWarning, match="clearances are measured by coal"):
        model = CollisionModel(chain, env)
    assert model._compiled is None
    monkeypatch.undo()
    compiled = CollisionModel(chain, env)
    rng = np.random.default_rng(4)
    Qs = [rng.uniform(am.spec.limits("lower"), am.spec.limits("upper"), (50, am.n)) for am in chain.arms]
    X = np.repeat(np.eye(4)[None], 50, axis=0)
    X[:, :2, 3] = rng.uniform([0.5, -0.1], [0.9, 0.6], (50, 2))
    d, pair = model.clearance(Qs, X, np.inf)
    d_c, pair_c = compiled.clearance(Qs, X, np.inf)
    apart = d > 0
    assert np.abs(d - d_c)[apart].max() < 3e-9 and np.abs(d - d_c).max() < 1e-6     # coal's GJK and EPA tolerances
    assert (pair == pair_c)[apart].all()


def test_derivatives_through_the_objects_turn(around_post):
    """The sphere moved 5 cm off the object's origin (its segment an input):
    the distances' derivatives along object twists that turn it (and move
    it and the joints) equal central differences of the compiled distances
    where those are smooth; the turn's share is not zero."""
    chain, env = around_post
    model = CollisionModel(chain, env)
    obj = next(b for b, body in enumerate(model.bodies) if body.arm == OBJECT)
    model.bodies[obj].placement = model.bodies[obj].placement.copy()
    model.bodies[obj].placement[:3, 3] = [0.05, 0.0, 0.0]
    model._numbers, model._groups = compiled_clearance.numbers(model), model._body_groups()   # both paths see it
    rng = np.random.default_rng(8)
    N, Z = 60, 2
    Qs = [rng.uniform(am.spec.limits("lower"), am.spec.limits("upper"), (N, am.n)) for am in chain.arms]
    X = np.repeat(np.eye(4)[None], N, axis=0)
    X[:, :2, 3] = rng.uniform([0.5, -0.1], [0.9, 0.6], (N, 2))
    _, pair = model.clearance(Qs, X, np.inf)
    dQ = [rng.normal(size=(N, am.n, Z)) for am in chain.arms]
    V = np.zeros((N, 6, Z))
    V[:, :2], V[:, 5] = rng.normal(size=(N, 2, Z)), rng.normal(size=(N, Z))   # in the plane, turning about z
    exact = model.distance_derivatives(Qs, X, pair, dQ, V)
    still = model.distance_derivatives(Qs, X, pair, dQ, V * np.r_[1, 1, 1, 0, 0, 0][None, :, None])
    differences, ok = along_twists(model, Qs, X, pair, dQ, V)
    np.testing.assert_allclose(exact[ok], differences[ok], rtol=1e-5, atol=1e-6)
    compared = ok.sum()
    touches = np.isin(model.pairs[pair], obj).any(axis=1)
    assert compared >= 60 and np.abs(exact - still)[touches].max() > 1e-2    # the turn counts
