"""Collision bodies and distances: coal against closed-form distances in the
plane, the pairs that are (not) checked, and broken geometry configurations."""
import math
import pathlib

import numpy as np
import pytest
import yaml

from coop_dynamics.closure import endpoint_pose, scenario_branches, solve_ik
from coop_dynamics.collision import FIXED, OBJECT, CollisionModel
from coop_dynamics.model import build_chain
from coop_dynamics.loading import load_config, load_system_file
from coop_dynamics.system import ConfigError, Obstacle, planar_pose
from twist_differences import along_twists

REPO = pathlib.Path(__file__).resolve().parents[4]
CONFIG = REPO / "config"


# -- closed-form distances in the plane (a second way, for the tests) --------------
def _seg_seg(p, q, r, s) -> float:
    """Distance between segments pq and rs in the plane (0 if they cross)."""
    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]
    d1, d2 = q - p, s - r
    den = cross(d1, d2)
    if abs(den) > 1e-15:
        t, u = cross(r - p, d2) / den, cross(r - p, d1) / den
        if 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0:
            return 0.0

    def pt_seg(x, a, b):
        v = b - a
        L = float(v @ v)
        t = 0.0 if L == 0.0 else min(max(float((x - a) @ v) / L, 0.0), 1.0)
        return float(np.linalg.norm(x - (a + t * v)))
    return min(pt_seg(p, r, s), pt_seg(q, r, s), pt_seg(r, p, q), pt_seg(s, p, q))


def _inside(x, poly) -> bool:
    """x inside the convex polygon poly (counter-clockwise vertices)."""
    n = len(poly)
    return all((poly[(i + 1) % n] - poly[i])[0] * (x - poly[i])[1]
               - (poly[(i + 1) % n] - poly[i])[1] * (x - poly[i])[0] >= 0.0 for i in range(n))


def _edges(core):
    if len(core) == 1:
        return [(core[0], core[0])]
    if len(core) == 2:
        return [(core[0], core[1])]
    return [(core[i], core[(i + 1) % len(core)]) for i in range(len(core))]


def planar_distance(a, b) -> float:
    """Distance between two planar bodies (core points, radius): a point,
    segment or convex polygon swept by a disc; -1 where they overlap."""
    (ca, ra), (cb, rb) = a, b
    if (len(ca) > 2 and any(_inside(x, ca) for x in cb)) or (len(cb) > 2 and any(_inside(x, cb) for x in ca)):
        return -1.0
    d = min(_seg_seg(p, q, r, s) for p, q in _edges(ca) for r, s in _edges(cb))
    return -1.0 if d == 0.0 else d - ra - rb


def _rect(X, sx, sy):
    c = [np.array([u, v]) for u, v in ((-sx, -sy), (sx, -sy), (sx, sy), (-sx, sy))]
    return [X[:2, :2] @ (p / 2.0) + X[:2, 3] for p in c]


def planar_bodies(chain, Qs, X, obstacles):
    """name -> (core, radius) of every body, computed from the joint angles
    by hand (not from pinocchio or coal)."""
    out = {}
    for am, q in zip(chain.arms, Qs):
        base, th = am.spec.base[:2, 3].copy(), math.atan2(am.spec.base[1, 0], am.spec.base[0, 0])
        p = base
        for k, link in enumerate(am.spec.links):
            th += q[k]
            e = p + link.length * np.array([math.cos(th), math.sin(th)])
            if link.radius is not None:
                out[f"{am.spec.name}/link{k + 1}"] = ([p, e], link.radius)
            p = e
    kind, dims = chain.system.object.shape
    out[chain.system.object.name] = ((_rect(X, dims[0], dims[1]), 0.0) if kind == "box"
                                     else ([X[:2, 3]], dims[0] / 2.0))
    for o in obstacles:
        kind, dims = o.shape
        out[o.name] = (_rect(o.pose, dims[0], dims[1]), 0.0) if kind == "box" else ([o.pose[:2, 3]], dims[0])
    return out


# -- separating planes in space (a second way, for the tests) ----------------------
def support(geometry, M: np.ndarray, u: np.ndarray) -> float:
    """max of u . x over the body (coal geometry at world pose M): its support
    function in closed form per shape (a convex hull: over its vertices)."""
    v = M[:3, :3].T @ u
    kind = type(geometry).__name__
    if kind == "Convex":
        h = float(np.max(np.asarray(geometry.points()) @ v))
    elif kind == "Box":
        h = float(np.abs(v) @ np.asarray(geometry.halfSide))
    elif kind == "Sphere":
        h = geometry.radius * float(np.linalg.norm(v))
    elif kind == "Capsule":
        h = geometry.halfLength * abs(v[2]) + geometry.radius * float(np.linalg.norm(v))
    elif kind == "Cylinder":
        h = geometry.halfLength * abs(v[2]) + geometry.radius * math.hypot(v[0], v[1])
    else:
        raise TypeError(f"no support function for {kind}")
    return h + float(u @ M[:3, 3])


def separation(ga, Ma, gb, Mb, u: np.ndarray) -> float:
    """A lower bound of the distance between two convex bodies, whatever the
    direction u (from a towards b): every point pair is at least as far
    apart as the gap between their projections on u; equal to the distance
    when u joins the closest points."""
    u = u / np.linalg.norm(u)
    return -support(ga, Ma, u) - support(gb, Mb, -u)


@pytest.fixture(scope="module")
def config():
    return load_config(CONFIG)


OBSTACLES = (Obstacle("block", ("box", (0.12, 0.08, 0.3)), planar_pose(0.25, 0.35, 0.4)),
             Obstacle("post", ("cylinder", (0.03, 0.5)), planar_pose(-0.2, 0.55)),
             Obstacle("ball", ("sphere", (0.05,)), planar_pose(0.05, 0.75)))


def test_planar_distances_match_closed_forms(config):
    """Random configurations of vertical_3r near three obstacles: every
    checked pair's coal distance equals the closed form where the bodies are
    apart (1e-6 m), and is <= 0 where the closed form says they overlap."""
    sc = config.scenarios["demo"]
    chain = build_chain(config.systems[sc.system])
    cm = CollisionModel(chain, OBSTACLES)
    rng = np.random.default_rng(3)
    c = np.column_stack([rng.uniform(-0.2, 0.25, 400), rng.uniform(0.25, 0.7, 400), rng.uniform(-0.5, 0.5, 400)])
    poses = np.array([planar_pose(*v) for v in c])
    ok = []
    for X in poses:
        try:
            ok.append((X, solve_ik(chain, X[None], scenario_branches(chain, sc))))
        except Exception:
            continue
    assert len(ok) > 150
    apart = overlap = 0
    for X, Qs in ok:
        D = cm.all_distances(Qs, X[None])[0]
        bodies = planar_bodies(chain, [Q[0] for Q in Qs], X, OBSTACLES)
        for p in range(len(cm.pairs)):
            a, b = cm.pair_names(p)
            ref = planar_distance(bodies[a], bodies[b])
            if ref >= 0.0:
                assert D[p] == pytest.approx(ref, abs=1e-6), (a, b)
                apart += 1
            else:
                assert D[p] <= 1e-9, (a, b, D[p])
                overlap += 1
    assert apart > 1000 and overlap > 20          # both cases exercised


@pytest.mark.parametrize("scenario", ["ur5_over_barrier", "baxter_box_transfer"])
def test_spatial_distances_match_separating_planes(config, scenario):
    """Along the scenario's straight path (URDF meshes as convex hulls,
    boxes, cylinders): every checked pair closer than 0.1 m that coal finds
    apart is separated by the plane through coal's witness points by
    exactly coal's distance (support functions, 1e-6 m), and no other
    direction separates it by more (a lower bound that coal would break if
    it overstated a distance)."""
    sc = config.scenarios[scenario]
    chain = build_chain(config.systems[sc.system])
    cm = CollisionModel(chain, sc.environment)
    start, goal = endpoint_pose(chain, sc.start), endpoint_pose(chain, sc.goal)
    X = np.repeat(start[None], 9, axis=0)
    X[:, :3, 3] = start[:3, 3] + np.linspace(0.0, 1.0, 9)[:, None] * (goal[:3, 3] - start[:3, 3])
    Qs = solve_ik(chain, X, scenario_branches(chain, sc))
    D, W = cm.all_distances(Qs, X), cm.placements(Qs, X)
    rng = np.random.default_rng(5)
    checked = 0
    for n, p in zip(*np.nonzero((D > 1e-4) & (D < 0.1))):
        i, k = cm.pairs[p]
        (near,) = cm.closest([Q[n:n + 1] for Q in Qs], X[n:n + 1], pairs=[cm.pair_names(p)])
        ga, gb = cm.bodies[i].geometry, cm.bodies[k].geometry
        u = near.points[1] - near.points[0]
        assert separation(ga, W[n, i], gb, W[n, k], u) == pytest.approx(D[n, p], abs=1e-7), cm.pair_names(p)
        for v in rng.normal(size=(20, 3)):
            assert separation(ga, W[n, i], gb, W[n, k], v) <= D[n, p] + 1e-9
        checked += 1
    assert checked > 20


def test_clearance_prunes_without_changing_the_minimum(config):
    """The hot path (bounding-sphere pruning, exact below up_to) gives the
    same per-sample minimum as every pair measured exactly."""
    for name in ("demo", "ur5_box_lift_turn", "baxter_box_transfer"):
        sc = config.scenarios[name]
        chain = build_chain(config.systems[sc.system])
        cm = CollisionModel(chain, sc.environment)
        X = np.array([endpoint_pose(chain, sc.start)])
        Qs = solve_ik(chain, X, scenario_branches(chain, sc))
        full = cm.all_distances(Qs, X).min(axis=1)
        for up_to in (0.05, 0.2, 10.0):
            d, pair = cm.clearance(Qs, X, up_to)
            assert d[0] == pytest.approx(min(full[0], up_to), abs=1e-12)
            assert (pair[0] >= 0) == (full[0] < up_to)


@pytest.mark.parametrize("scenario", ["ur5_over_barrier", "baxter_box_transfer", "seed_example1_around_post"])
def test_lower_bounds_hold_and_pruning_keeps_every_minimum(config, scenario):
    """At random joints within the ranges and object poses up to 0.3 m off
    the start (arms through the table, the barrier and each other): every
    pair's bound (spheres, and a sphere against a box) is at most its signed
    distance, and the pruned clearance is, sample by sample, the minimum
    over every pair measured, with the same pair. (The pruned coal path:
    the planar scenario's bodies, all swept spheres, would take the
    compiled closed forms, ``test_closed_forms_are_coals_distances``;
    forced here.)"""
    sc = config.scenarios[scenario]
    chain = build_chain(config.systems[sc.system])
    cm = CollisionModel(chain, sc.environment, closed_forms=False)
    rng = np.random.default_rng(11)
    N = 150
    Qs = [rng.uniform(am.spec.limits("lower"), am.spec.limits("upper"), (N, am.n)) for am in chain.arms]
    X = np.repeat(endpoint_pose(chain, sc.start)[None], N, axis=0)
    X[:, :3, 3] += rng.uniform(-0.3, 0.3, (N, 3)) * (1.0 if chain.arms[0].spec.spatial else [1.0, 1.0, 0.0])
    D = cm.all_distances(Qs, X)
    lb = cm.lower_bounds(cm.placements(Qs, X))
    assert (lb <= D + 1e-9).all()
    assert (D < 0).any()
    for up_to in (0.05, 0.2, math.inf):
        d, pair = cm.clearance(Qs, X, up_to)
        closest = D.min(axis=1)
        assert np.array_equal(d, np.minimum(closest, up_to))
        assert np.array_equal(pair, np.where(closest < up_to, D.argmin(axis=1), -1))


@pytest.mark.parametrize("scenario", ["ur5_over_barrier", "seed_example1_around_post"])
def test_carried_bounds_hold_and_keep_every_minimum(config, scenario):
    """Bounds carried from earlier calls (``_carried_bounds``): along a walk
    of small and large steps from random joints, on grids of one and of
    other sizes, each call's clearance is, sample by sample, the minimum
    over every pair measured (same value, same pair), every pooled bound is
    at most its pair's distance, and a small step measures fewer pairs
    than the first call. (The coal path, forced for the planar scenario.)"""
    sc = config.scenarios[scenario]
    chain = build_chain(config.systems[sc.system])
    cm = CollisionModel(chain, sc.environment, closed_forms=False)
    measured = []
    measure = cm._measure
    cm._measure = lambda p, Ti, Tk: measured.append(p) or measure(p, Ti, Tk)
    rng = np.random.default_rng(12)
    N = 60
    Qs = [rng.uniform(am.spec.limits("lower"), am.spec.limits("upper"), (N, am.n)) for am in chain.arms]
    X = np.repeat(endpoint_pose(chain, sc.start)[None], N, axis=0)
    X[:, :3, 3] += rng.uniform(-0.3, 0.3, (N, 3)) * (1.0 if chain.arms[0].spec.spatial else [1.0, 1.0, 0.0])
    counts = []
    for step, rows in ((0.0, N), (1e-3, N), (3e-2, N), (0.3, N), (1e-3, 25), (1e-4, N)):
        Qs = [Q + rng.normal(0.0, step, Q.shape) for Q in Qs]
        X = X.copy()
        X[:, :2, 3] += rng.normal(0.0, step / 10, (N, 2))
        turn = rng.normal(0.0, step, N)                      # about z: planar objects stay in their plane
        Rz = np.zeros((N, 3, 3))
        Rz[:, 0, 0] = Rz[:, 1, 1] = np.cos(turn)
        Rz[:, 1, 0], Rz[:, 0, 1], Rz[:, 2, 2] = np.sin(turn), -np.sin(turn), 1.0
        X[:, :3, :3] = Rz @ X[:, :3, :3]
        part = slice(0, rows)
        D = cm.all_distances([Q[part] for Q in Qs], X[part])
        del measured[:]
        d, pair = cm.clearance([Q[part] for Q in Qs], X[part], 0.2)
        counts.append(len(measured))
        closest = D.min(axis=1)
        assert np.array_equal(d, np.minimum(closest, 0.2))
        assert np.array_equal(pair, np.where(closest < 0.2, D.argmin(axis=1), -1))
        assert (cm._pool.rows["bounds"][cm._pool.latest(rows)] <= D + 1e-9).all()
    assert counts[1] < counts[0] / 2 and counts[5] < counts[0] / 2


GJK_SLACK = 3e-9      # m: coal's GJK distances of bodies apart, at most this far from the closed forms here


def _lying(name: str, radius: float, length: float, x: float, y: float, yaw: float) -> Obstacle:
    """A cylinder lying in the plane z = 0 (its axis along yaw): its caps face the arms."""
    c, s_ = math.cos(yaw), math.sin(yaw)
    M = np.eye(4)
    M[:3, :3] = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]]) @ np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0],
                                                                                  [-1.0, 0.0, 0.0]])
    M[:2, 3] = x, y
    return Obstacle(name, ("cylinder", (radius, length)), M)


@pytest.mark.parametrize("extra", [(), (_lying("log", 0.04, 0.3, 0.75, 0.1, 0.4),
                                       Obstacle("ball", ("sphere", (0.05,)), planar_pose(0.6, 0.3)))])
def test_closed_forms_are_coals_distances(config, extra):
    """seed_example1's bodies (link capsules, the sphere, the post standing
    on the plane) and optionally a cylinder lying in the plane (whose caps
    can be closest: coal measures those) and a ball, at random joints and
    object poses: the closed forms (``swept_spheres``) give coal's clearance
    (pairs apart: to GJK's tolerance, 1e-9 of the distance, measured at most
    1.8e-9 m above on cylinders a metre apart; in penetration: to EPA's
    tolerance, 1e-6 m), a pair whose coal distance is that minimum, and
    each sample's given pair's distance, all compiled
    (``compiled_clearance``), without the pruned path's bounds."""
    sc = config.scenarios["seed_example1_around_post"]
    chain = build_chain(config.systems[sc.system])
    environment = tuple(sc.environment) + extra
    cm, ref = CollisionModel(chain, environment), CollisionModel(chain, environment, closed_forms=False)
    assert cm._compiled is not None and ref._compiled is None
    rng = np.random.default_rng(17)
    N = 400
    Qs = [rng.uniform(am.spec.limits("lower"), am.spec.limits("upper"), (N, am.n)) for am in chain.arms]
    X = np.repeat(endpoint_pose(chain, sc.start)[None], N, axis=0)
    X[:, :2, 3] += rng.uniform(-0.3, 0.3, (N, 2))
    D = ref.all_distances(Qs, X)
    closest = D.min(axis=1)
    tol = np.where(closest > 0, GJK_SLACK, 1e-6)
    for up_to in (0.05, math.inf):
        d, pair = cm.clearance(Qs, X, up_to)
        assert (np.abs(d - np.minimum(closest, up_to)) <= tol).all()
        hit = pair >= 0
        assert (np.abs(D[hit, pair[hit]] - closest[hit]) <= 2 * tol[hit]).all()
        assert (hit == (d < up_to)).all() and hit.any() and (up_to == math.inf) == hit.all()
    assert len(cm._pool) == 0                               # every pair at every sample, no bounds
    pair = rng.integers(0, len(cm.pairs), N)
    tol = np.where(D[np.arange(N), pair] > 0, GJK_SLACK, 1e-6)
    assert (np.abs(cm.pair_distances(Qs, X, pair, np.zeros(N)) - D[np.arange(N), pair]) <= tol).all()
    assert (closest > 0).sum() > 100 and (closest < 0).sum() > 50     # both cases exercised


def test_unchecked_pairs(config):
    """Adjacent links, one link's own bodies, each grasping link with the
    object and the allowed contacts are not checked; the rest are."""
    chain = build_chain(config.systems["two_ur5"])
    cm = CollisionModel(chain)
    names = {frozenset(cm.pair_names(p)) for p in range(len(cm.pairs))}
    assert frozenset(("left/upper_arm_link", "left/forearm_link")) not in names        # adjacent
    assert frozenset(("left/wrist_3_link", "box")) not in names                        # grasping link
    assert frozenset(("left/ee_link", "box")) not in names                             # same joint as it
    assert frozenset(("left/wrist_1_link", "left/wrist_3_link")) not in names          # allowed_contacts
    assert frozenset(("left/wrist_2_link", "box")) in names
    assert frozenset(("left/forearm_link", "right/forearm_link")) in names
    assert frozenset(("left/shoulder_link", "table")) in names
    kinds = {(cm.bodies[i].arm, cm.bodies[k].arm) for i, k in cm.pairs}
    assert (FIXED, FIXED) not in kinds and (0, OBJECT) in kinds and (0, 1) in kinds


def test_capsules_instead_of_meshes(tmp_path):
    """collision: {capsules: r} gives one capsule per joint, joint to joint."""
    doc = yaml.safe_load((CONFIG / "systems" / "two_ur5.yaml").read_text())
    for arm in doc["system"]["arms"]:
        arm["collision"] = {"capsules": 0.05}
    doc["system"].pop("allowed_contacts")
    path = tmp_path / "caps.yaml"
    path.write_text(yaml.safe_dump(doc))
    system, _ = load_system_file(path, CONFIG)
    cm = CollisionModel(build_chain(system))
    arm_bodies = [b for b in cm.bodies if b.arm == 0]
    assert len(arm_bodies) == 6 and {type(b.geometry).__name__ for b in arm_bodies} <= {"Capsule", "Sphere"}


def _broken(tmp_path, edit):
    doc = yaml.safe_load((CONFIG / "systems" / "vertical_3r.yaml").read_text())
    edit(doc)
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as e:
        load_system_file(path, CONFIG)
    return str(e.value)


@pytest.mark.parametrize("edit, key, words", [
    (lambda d: d["system"]["arms"][0]["links"][0].update(radius=-0.01),
     "system.arms[0].links[0].radius", "must be >= 0"),
    (lambda d: d["system"].update(environment=[{"name": "x", "cone": [1, 2], "pose": {}}]),
     "system.environment[0]", "cone"),
    (lambda d: d["system"].update(environment=[{"name": "x", "box": [1, 1, 1], "sphere": {"radius": 1},
                                                "pose": {}}]),
     "system.environment[0]", "exactly one shape"),
    (lambda d: d["system"].update(environment=[{"name": "x", "sphere": {"radius": 0.1}, "pose": {"z": 0.2}}]),
     "system.environment[0].pose", "planar"),
    (lambda d: d["system"].update(allowed_contacts=[["left/link9", "box"]]),
     "system.allowed_contacts[0]", "left/link9"),
    (lambda d: d["scenarios"][0].update(environment=[{"name": "box", "sphere": {"radius": 0.1}, "pose": {}}]),
     "scenarios[0].environment[0].name", "used twice"),
    (lambda d: d["scenarios"][0].update(clearance=-1.0), "scenarios[0].clearance", "must be >= 0"),
])
def test_broken_geometry_is_rejected_naming_file_and_key(tmp_path, edit, key, words):
    msg = _broken(tmp_path, edit)
    assert "broken.yaml" in msg and key in msg and words in msg, msg


def test_planar_joint_poses_are_pinocchios(config):
    """The vectorised planar forward kinematics of the collision bodies is
    pinocchio's joint placements (oMi) at random joints, every planar arm."""
    from coop_dynamics.collision import planar_joint_poses
    import pinocchio as pin
    rng = np.random.default_rng(2)
    for system in config.systems.values():
        if not system.planar:
            continue
        for am in build_chain(system).arms:
            Q = rng.uniform(-3.0, 3.0, (20, am.n))
            M = planar_joint_poses(am.spec, Q)
            for k in range(len(Q)):
                pin.forwardKinematics(am.model, am.data, Q[k])
                for j in range(1, am.model.njoints):
                    assert np.abs(M[k, j] - am.data.oMi[j].homogeneous).max() < 1e-12


@pytest.mark.parametrize("scenario, closed_forms", [("seed_example1_around_post", True), ("seed_example1_around_post", False),
                                                   ("ur5_over_barrier", True), ("baxter_box_transfer", True)])
def test_distance_derivatives_are_the_distances_differences(config, scenario, closed_forms):
    """``distance_derivatives`` (witness points, joint axes, the object's
    twist) against central differences of the pair's distance along random
    joint motions and object twists, at random joints and object poses:
    equal for every pair apart where its distance is smooth there (the
    forward and backward differences agree; at a kink, e.g. a face
    parallel to a face, there is no derivative to compare). The planar
    scenario both ways: the compiled closed forms' Jacobian and coal's
    witness points."""
    sc = config.scenarios[scenario]
    chain = build_chain(config.systems[sc.system])
    cm = CollisionModel(chain, sc.environment, closed_forms=closed_forms)
    planar = not chain.arms[0].spec.spatial
    rng = np.random.default_rng(13)
    N, Z = 80, 3
    X = np.repeat(endpoint_pose(chain, sc.start)[None], N, axis=0)
    Q0 = solve_ik(chain, X[:1], scenario_branches(chain, sc))
    Qs = [Q + rng.normal(0.0, 0.3, (N, Q.shape[1])) for Q in Q0]       # around the start's grasp
    X[:, :3, 3] += rng.uniform(-0.1, 0.1, (N, 3)) * ([1.0, 1.0, 0.0] if planar else 1.0)
    _, pair = cm.clearance(Qs, X, math.inf)
    dQ = [rng.normal(size=(N, am.n, Z)) for am in chain.arms]
    V = rng.normal(size=(N, 6, Z))
    if planar:                                  # in the plane: x, y and the turn about z
        V[:, 2:5] = 0.0
    exact = cm.distance_derivatives(Qs, X, pair, dQ, V)
    differences, ok = along_twists(cm, Qs, X, pair, dQ, V)
    np.testing.assert_allclose(exact[ok], differences[ok], rtol=1e-4, atol=1e-5)
    smooth = ok.sum()
    assert smooth >= 60, smooth                      # pairs apart and smooth, compared
