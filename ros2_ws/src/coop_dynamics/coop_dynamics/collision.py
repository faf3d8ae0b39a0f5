"""Collision bodies of a closed chain and the distances between them (coal).

Bodies (world frame, m): each arm's links (planar arms: a capsule of the
link's ``radius`` from its joint to the next; URDF arms: the URDF's collision
elements, meshes as their convex hulls, or capsules joint to joint), the
object's ``shape`` and the fixed obstacles of the environment. Pairs that
are never checked: bodies of one link, adjacent links of one arm, each
grasping link with the object, and the system's ``allowed_contacts``.

Planar systems are the cross-section of this 3D geometry with the plane
z = 0: every body is symmetric about that plane (capsules in it, boxes and
obstacles centred on it), so 3D distances are the in-plane ones.

Distances are signed: negative is a penetration depth (coal's GJK / EPA on
convex shapes). The hot path (``CollisionModel.clearance``) prunes pairs by
lower bounds, vectorised over samples (bounding spheres, and the bounds of
the last calls' samples carried over by how far the bodies can have moved),
and asks coal only for the pairs that may be closer than a given distance.
Where every checked pair is of spheres, capsules and cylinders and the
arms are planar (the planar systems), it needs neither coal nor the
bounds: those distances have a closed form (``swept_spheres``), compiled
into one call over every sample and pair (``compiled_clearance``: 0.05-0.08
ms on a search grid of 29 samples and 10 pairs, against 0.2-0.35 ms for the
pruned coal path), and coal takes the cases it leaves (a cylinder's
closest point on a cap, a cylinder in penetration near its caps).
"""
from __future__ import annotations

import dataclasses
import re

import coal
import numpy as np
import pinocchio as pin

from .model import Chain
from . import compiled_clearance
from .ring import NearestRing
from .loading import collision_names
from .system import Obstacle


@dataclasses.dataclass
class Body:
    """One collision body. arm: arm index, OBJECT or FIXED; joint: the
    pinocchio joint (of that arm's model) it moves with; placement: 4x4 in
    that joint's frame (arm), the object frame (object) or the world (fixed);
    center, radius: its bounding sphere in its own frame (m)."""
    name: str
    arm: int
    joint: int
    geometry: object
    placement: np.ndarray
    center: np.ndarray
    radius: float


OBJECT, FIXED = -1, -2
GJK_TOLERANCE = 1e-9     # m: coal's distances this close to exact (its default 1e-6 m; no slower here)
WITNESS_TOLERANCE = 1e-12  # m: the same for witness points whose normal differentiates a distance: on curved
                           # bodies the points converge as the square root of it (measured, a capsule 8 mm from
                           # a cylinder: the derivative off by 0.4 % at 1e-9, 1e-5 at 1e-11, 1e-6 at 1e-13)
MEASURE_SLACK = 1e-6     # m: a measured distance, as a bound carried to other poses, less this (coal's error: 1e-9)
POOL = 512               # samples of the last clearance calls whose bounds the next calls carry
POSE_WEIGHTS = np.r_[np.ones(3), np.full(9, 0.1)]     # an object pose's origin and rotation entries (0.1 m
                                                      # a unit) in "the nearest pooled sample"
_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}


def _levers(chain: Chain, bodies: list[Body]) -> np.ndarray | None:
    """(n + 2, B): how far (m) a point of each body can move per unit of
    |dq_i| (all arms' joints, rad or m), of the object origin's |dt| (m)
    and of |dR|_F of its rotation: for a revolute joint the largest
    distance of the body's bounding sphere from the joint's origin along
    the chain (the joint placements' lengths from it to the body's joint,
    plus the sphere's centre from that joint and its radius), for a
    prismatic one 1; for the object's bodies 1 and their spheres' reach
    from its origin. None if an arm has another kind of joint."""
    offsets = np.cumsum([0] + [am.n for am in chain.arms])
    out = np.zeros((offsets[-1] + 2, len(bodies)))
    for b, body in enumerate(bodies):
        reach = float(np.linalg.norm(body.placement[:3, :3] @ body.center + body.placement[:3, 3])) + body.radius
        if body.arm == OBJECT:
            out[-2, b], out[-1, b] = 1.0, reach
        if body.arm < 0:
            continue
        m = chain.arms[body.arm].model
        if m.nq != m.nv:
            return None
        i, along = body.joint, 0.0
        while i > 0:
            kind = m.joints[i].shortname()
            if kind not in _REVOLUTE | _PRISMATIC:
                return None
            out[offsets[body.arm] + m.joints[i].idx_q, b] = reach + along if kind in _REVOLUTE else 1.0
            along += float(np.linalg.norm(m.jointPlacements[i].translation))
            i = m.parents[i]
    return out


@dataclasses.dataclass
class _ArmJoints:
    """An arm's 1-dof joints for point velocities: their pinocchio joint
    indices by joint column (idx_q), axes in their own frames, which are
    revolute (else prismatic), and per body of the arm which of them move it
    (``moves``: (B, n_a), False for other arms' and unmoved bodies)."""
    joints: np.ndarray
    axes: np.ndarray
    revolute: np.ndarray
    moves: np.ndarray


_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _arm_joints(chain: Chain, bodies: list[Body]) -> list[_ArmJoints] | None:
    """Per arm its ``_ArmJoints``, or None if an arm has a joint that is
    neither revolute nor prismatic about one axis."""
    out = []
    for a, am in enumerate(chain.arms):
        m = am.model
        joints, axes, revolute = np.zeros(am.n, int), np.zeros((am.n, 3)), np.zeros(am.n, bool)
        for i in range(1, m.njoints):
            kind = m.joints[i].shortname()
            if kind not in _REVOLUTE | _PRISMATIC or m.joints[i].nq != 1:
                return None
            col = m.joints[i].idx_q
            joints[col], revolute[col] = i, kind in _REVOLUTE
            axes[col] = m.joints[i].extract().axis if kind.endswith("Unaligned") else _AXES[kind[-1]]
        moves = np.zeros((len(bodies), am.n), bool)
        for b, body in enumerate(bodies):
            i = body.joint if body.arm == a else 0
            while i > 0:
                moves[b, m.joints[i].idx_q] = True
                i = m.parents[i]
        out.append(_ArmJoints(joints, axes, revolute, moves))
    return out


def _cross(a: np.ndarray, b: np.ndarray, axis: int) -> np.ndarray:
    """a x b along ``axis`` (length 3), broadcast (numpy's cross costs ~15 us a call here)."""
    a0, a1, a2 = (np.take(a, i, axis=axis) for i in range(3))
    b0, b1, b2 = (np.take(b, i, axis=axis) for i in range(3))
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=axis)


def _body_major(W: np.ndarray, centers: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bodies' poses W (N, B, 4, 4) as rotations (B, N, 3, 3), origins
    (B, N, 3) and bounding-sphere centres (B, N, 3; ``centers`` in the body
    frames): body-major, so the gathers by pair are 5x cheaper."""
    R = np.ascontiguousarray(W[..., :3, :3].transpose(1, 0, 2, 3))
    t = np.ascontiguousarray(W[..., :3, 3].transpose(1, 0, 2))
    return R, t, np.einsum("bnij,bj->bni", R, centers) + t


@dataclasses.dataclass
class Closest:
    """The closest checked pair at one sample: names, signed distance (m)
    and the witness points (world frame, m) on each body."""
    pair: tuple[str, str]
    distance: float
    points: tuple[np.ndarray, np.ndarray]


def shape_geometry(shape: tuple):
    """The coal geometry of a ("box", (sx, sy, sz)), ("cylinder", (radius,
    length)) or ("sphere", (radius,)) shape, centred on its frame."""
    kind, dims = shape
    if kind == "box":
        return coal.Box(*dims)
    if kind == "cylinder":
        return coal.Cylinder(*dims)
    if kind == "sphere":
        return coal.Sphere(dims[0])
    raise ValueError(f"unknown shape {kind!r}")


def object_geometry(obj) -> object | None:
    """The object's collision shape: its box, or its sphere (``shape`` holds a
    diameter); None when only its inertia is given."""
    if not obj.shape:
        return None
    kind, dims = obj.shape
    return shape_geometry(("sphere", (dims[0] / 2.0,)) if kind == "sphere" else obj.shape)


def _capsule(a: np.ndarray, b: np.ndarray, radius: float):
    """(geometry, placement) of a capsule of ``radius`` from point a to b (m,
    one frame); a sphere where they coincide."""
    v = b - a
    L = float(np.linalg.norm(v))
    M = np.eye(4)
    M[:3, 3] = (a + b) / 2.0
    if L < 1e-9:
        return coal.Sphere(radius), M
    z = v / L
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    M[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    return coal.Capsule(radius, L), M


def _link_capsules(chain: Chain, a: int, radius_of) -> list[Body]:
    """One capsule per joint of arm a, from its joint to the next (the last
    to the tool point); radius_of(k) gives the k-th link's radius or None."""
    am = chain.arms[a]
    m = am.model
    out = []
    for j in range(1, m.njoints):
        r = radius_of(j - 1)
        if r is None:
            continue
        if am.spec.urdf is None:          # planar: the link's length (the tool may lie beyond it)
            end = np.array([am.spec.links[j - 1].length, 0.0, 0.0])
        elif j + 1 < m.njoints:
            end = m.jointPlacements[j + 1].translation
        else:
            end = m.frames[am.tool].placement.translation
        g, M = _capsule(np.zeros(3), np.asarray(end, float), r)
        out.append(_body(f"{am.spec.name}/link{j}", a, j, g, M))
    return out


def _urdf_bodies(chain: Chain, a: int) -> list[Body]:
    """The URDF's collision elements on arm a's moving joints (meshes as
    convex hulls), reduced like its model (``model._urdf_arm_model``)."""
    from .urdf_arms import share_dirs
    am = chain.arms[a]
    spec = am.spec
    full = pin.buildModelFromUrdf(spec.urdf.path)
    geom = pin.buildGeomFromUrdf(full, spec.urdf.path, pin.COLLISION,
                                package_dirs=[str(d) for d in share_dirs()])
    keep = [full.getJointId(n) for n in spec.urdf.joints]
    lock = [j for j in range(1, full.njoints) if j not in keep]
    if lock:
        _, geom = pin.buildReducedModel(full, geom, lock, pin.neutral(full))
    out = []
    for go in geom.geometryObjects:
        if go.parentJoint == 0:
            continue                # the fixed base and whatever is locked to it
        g = go.geometry
        if isinstance(g, coal.BVHModelBase):
            g.buildConvexHull(True, "Qt")
            g = g.convex
        link = re.sub(r"_\d+$", "", go.name)
        out.append(_body(f"{spec.name}/{link}", a, int(go.parentJoint), g, go.placement.homogeneous))
    return out


def _body(name: str, arm: int, joint: int, geometry, placement: np.ndarray) -> Body:
    geometry.computeLocalAABB()
    return Body(name, arm, joint, geometry, np.asarray(placement, float),
                np.asarray(geometry.aabb_center, float).copy(), float(geometry.aabb_radius))


def arm_bodies(chain: Chain, a: int) -> list[Body]:
    """The collision bodies of arm a (see the module's docstring)."""
    spec = chain.arms[a].spec
    if spec.urdf is None:
        return _link_capsules(chain, a, lambda k: spec.links[k].radius)
    kind = spec.collision[0]
    if kind == "none":
        return []
    if kind == "capsules":
        return _link_capsules(chain, a, lambda k: spec.collision[1])
    return _urdf_bodies(chain, a)


def planar_joint_poses(spec, Q: np.ndarray) -> np.ndarray:
    """World poses (N, n + 1, 4, 4) of a planar arm's joint frames (index 0:
    the universe, as pinocchio's oMi) for joints Q (N, n), rad: joint j turns
    about z by q_j at the end of link j - 1, so its frame is the base moved
    along the links by the cumulative angles: base (B_R, B_t) @ (Rz(th), (x,
    y, 0)) = (B_R's first two columns turned by th, B_R's third; B_t + x
    B_R e_x + y B_R e_y), vectorised over samples and joints (pinocchio's
    FK per sample costs ~10 us; a stacked 4x4 product, 3x this)."""
    N, n = Q.shape
    th = np.cumsum(Q, axis=1)
    lengths = np.array([0.0] + [link.length for link in spec.links[:-1]])
    prev = np.hstack([np.zeros((N, 1)), th[:, :-1]])               # the angle of link j - 1
    x = np.cumsum(lengths[None, :] * np.cos(prev), axis=1)[..., None]
    y = np.cumsum(lengths[None, :] * np.sin(prev), axis=1)[..., None]
    c, s_ = np.cos(th)[..., None], np.sin(th)[..., None]
    bx, by, bz, bt = spec.base[:3, 0], spec.base[:3, 1], spec.base[:3, 2], spec.base[:3, 3]
    M = np.zeros((N, n + 1, 4, 4))
    M[:, 0] = np.eye(4)
    M[:, 1:, :3, 0] = c * bx + s_ * by
    M[:, 1:, :3, 1] = c * by - s_ * bx
    M[:, 1:, :3, 2] = bz
    M[:, 1:, :3, 3] = bt + x * bx + y * by
    M[:, 1:, 3, 3] = 1.0
    return M


class CollisionModel:
    """Every collision body of a chain in its environment and the pairs
    that are checked. ``pairs``: (P, 2) body indices. ``joint_poses``: the
    URDF arms' kinematics for the bodies' placements, a function of the
    arms' joints (per arm (N, n_a)) giving each arm's joint poses (N,
    njoints, 4, 4; pinocchio's oMi), e.g. ``symbolic_spatial.Evaluator.
    joint_poses``; None: pinocchio's forward kinematics per sample. One
    model per thread: its coal result and its pool of bounds (``ring.NearestRing``)
    are state of the model. ``closed_forms``: where every checked pair is
    of swept spheres and the arms are planar, their compiled closed forms
    (``compiled_clearance``; where a C compiler is found); False: coal for
    every pair (the reference the tests compare)."""

    def __init__(self, chain: Chain, environment: tuple[Obstacle, ...] = (), joint_poses=None,
                 closed_forms: bool = True):
        self.chain = chain
        self.joint_poses = joint_poses      # URDF arms: Qs -> per arm (N, njoints, 4, 4) oMi; None: pinocchio
        system = chain.system
        bodies: list[Body] = []
        for a in range(len(chain.arms)):
            bodies += arm_bodies(chain, a)
        g = object_geometry(system.object)
        if g is not None:
            bodies.append(_body(system.object.name, OBJECT, 0, g, np.eye(4)))
        obstacles = tuple(system.environment) + tuple(environment)
        for o in obstacles:
            bodies.append(_body(o.name, FIXED, 0, shape_geometry(o.shape), o.pose))
        self.bodies = bodies
        self.obstacles = obstacles
        self.pairs = self._checked_pairs(obstacles)
        self._box_pairs = self._boxes_in_pairs()
        self._groups = self._body_groups()
        self._centers = np.array([b.center for b in self.bodies]).reshape(-1, 3)   # bounding spheres (body frames)
        self._radii = np.array([b.radius for b in self.bodies], dtype=float)
        self._request = coal.DistanceRequest()
        self._request.gjk_tolerance = GJK_TOLERANCE
        self._result = coal.DistanceResult()
        self._witness_request = coal.DistanceRequest()
        self._witness_request.gjk_tolerance = WITNESS_TOLERANCE
        # coal's per-pair distance functors (the same GJK/EPA as coal.distance, set up once; the request's
        # default initial guess, not a cached one: a distance does not depend on the calls before it)
        self._functors = [coal.ComputeDistance(bodies[i].geometry, bodies[k].geometry) for i, k in self.pairs]
        self._tf = [coal.Transform3s(body.placement[:3, :3], body.placement[:3, 3]) if body.arm == FIXED
                    else coal.Transform3s() for body in bodies]    # set in place per sample (``_transforms``)
        self._fixed = {b for b, body in enumerate(bodies) if body.arm == FIXED}
        self._levers = _levers(chain, bodies)                  # (``_carried_bounds``; None: nothing is carried)
        self._arm_joints = _arm_joints(chain, bodies)          # (``distance_derivatives``; None: not available)
        self._owners = np.array([b.arm for b in bodies], int)  # each body's arm index, OBJECT or FIXED
        self._pool = NearestRing(POOL, POSE_WEIGHTS, pose=(12,), q=(sum(am.n for am in chain.arms),),
                                 bounds=(len(self.pairs),))    # the last clearance calls' samples and bounds
        # planar swept spheres: one compiled call (its inputs, and each pair's sides that are cylinders)
        self._compiled = compiled_clearance.compiled(self) if closed_forms else None
        if self._compiled is not None:
            self._numbers, capped = compiled_clearance.numbers(self), compiled_clearance.capped(self)
            self._capped_pair = (capped[self.pairs[:, 0]], capped[self.pairs[:, 1]])

    def __bool__(self) -> bool:
        return len(self.pairs) > 0

    def _checked_pairs(self, obstacles) -> np.ndarray:
        chain = self.chain
        names = collision_names(chain.system, tuple(obstacles))
        allowed = set()
        for x, y in chain.system.allowed_contacts:
            allowed |= {frozenset((u, v)) for u in names.get(x, [x]) for v in names.get(y, [y])}
        grasping = [chain.arms[a].model.frames[chain.arms[a].tool].parentJoint for a in range(len(chain.arms))]
        out = []
        B = self.bodies
        for i in range(len(B)):
            for k in range(i + 1, len(B)):
                a, b = B[i], B[k]
                if a.arm == FIXED and b.arm == FIXED:
                    continue
                if a.arm >= 0 and a.arm == b.arm:
                    parents = chain.arms[a.arm].model.parents
                    if a.joint == b.joint or parents[a.joint] == b.joint or parents[b.joint] == a.joint:
                        continue
                if (a.arm >= 0 and b.arm == OBJECT and a.joint == grasping[a.arm]) or \
                        (b.arm >= 0 and a.arm == OBJECT and b.joint == grasping[b.arm]):
                    continue
                if frozenset((a.name, b.name)) in allowed:
                    continue
                out.append((i, k))
        return np.array(out, dtype=int).reshape(-1, 2)

    def pair_names(self, p: int) -> tuple[str, str]:
        i, k = self.pairs[p]
        return self.bodies[i].name, self.bodies[k].name

    # -- placements ---------------------------------------------------------------
    def placements(self, Qs: list[np.ndarray], X: np.ndarray) -> np.ndarray:
        """World poses (N, B, 4, 4) of every body for the arms' joints Qs
        (per arm (N, n_a), rad) and the object poses X (N, 4, 4)."""
        return self._bodies_at(self._joint_poses(Qs), X)

    def _joint_poses(self, Qs: list[np.ndarray]) -> list[np.ndarray]:
        """Each arm's joint poses (N, njoints, 4, 4; pinocchio's oMi, world
        frame) at its joints Qs (per arm (N, n_a), rad)."""
        N = len(Qs[0])
        if self.joint_poses is not None:
            return self.joint_poses(Qs)
        joint_pose = []
        for a, am in enumerate(self.chain.arms):
            Q = np.ascontiguousarray(Qs[a], dtype=float)
            if am.spec.urdf is None:
                joint_pose.append(planar_joint_poses(am.spec, Q))
                continue
            J = np.empty((N, am.model.njoints, 4, 4))
            for k in range(N):
                pin.forwardKinematics(am.model, am.data, Q[k])
                for j in range(am.model.njoints):
                    J[k, j] = am.data.oMi[j].homogeneous
            joint_pose.append(J)
        return joint_pose

    def _bodies_at(self, joint_pose: list[np.ndarray], X: np.ndarray) -> np.ndarray:
        """Every body's world pose (N, B, 4, 4) from the arms' joint poses
        (per arm (N, njoints, 4, 4)) and the object poses X."""
        out = np.empty((len(X), len(self.bodies), 4, 4))
        for owner, (rows, joints, placement) in self._groups.items():
            if owner >= 0:
                out[:, rows] = joint_pose[owner][:, joints] @ placement
            elif owner == OBJECT:
                out[:, rows] = X[:, None] @ placement
            else:
                out[:, rows] = placement
        return out

    def _body_groups(self) -> dict:
        """The bodies by what carries them (an arm's index, OBJECT, FIXED):
        their rows in ``bodies``, joints and placements (m, 4, 4)."""
        out = {}
        for owner in sorted({b.arm for b in self.bodies}):
            rows = np.array([i for i, b in enumerate(self.bodies) if b.arm == owner])
            out[owner] = (rows, np.array([self.bodies[i].joint for i in rows]),
                          np.array([self.bodies[i].placement for i in rows], dtype=float))
        return out

    # -- distances ----------------------------------------------------------------
    def _distance(self, i: int, k: int, Mi: np.ndarray, Mk: np.ndarray, witness: bool = False):
        res = self._result
        res.clear()
        d = coal.distance(self.bodies[i].geometry, coal.Transform3s(Mi[:3, :3], Mi[:3, 3]),
                          self.bodies[k].geometry, coal.Transform3s(Mk[:3, :3], Mk[:3, 3]),
                          self._request, res)
        if witness:
            return d, (np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()))
        return d

    def _measure(self, p: int, Ti, Tk) -> float:
        """Signed distance (m) of pair p at the bodies' coal transforms (the
        hot path: its functor, no witness points)."""
        res = self._result
        res.clear()
        self._functors[p](Ti, Tk, self._request, res)
        return res.min_distance

    def _transforms(self, R: np.ndarray, t: np.ndarray):
        """The coal transforms of one sample's body poses (rotations R (B, 3,
        3), origins t (B, 3)), each set on first use in the body's own
        transform object (3x cheaper than building one; the fixed bodies'
        set once, with the model): valid until the next sample's."""
        made, tf = set(self._fixed), self._tf

        def of(b: int):
            if b not in made:
                tf[b].setRotation(R[b])
                tf[b].setTranslation(t[b])
                made.add(b)
            return tf[b]
        return of

    def lower_bounds(self, W: np.ndarray) -> np.ndarray:
        """(N, P) lower bounds of every pair's signed distance (m) from the
        bodies' bounding spheres (W: ``placements``); where one body of a
        pair is a box, also from the other's sphere against the box itself
        (the signed distance of the sphere's centre to the box less its
        radius: a table's bounding sphere alone says little)."""
        return self._sphere_bounds(*_body_major(W, self._centers))

    def _sphere_bounds(self, R: np.ndarray, t: np.ndarray, centers: np.ndarray) -> np.ndarray:
        """``lower_bounds`` from the bodies' rotations R (B, N, 3, 3),
        origins t and bounding-sphere centres (B, N, 3), world frame."""
        r = self._radii
        i, k = self.pairs[:, 0], self.pairs[:, 1]
        d = centers[i] - centers[k]
        lb = np.sqrt(np.einsum("pni,pni->pn", d, d)) - (r[i] + r[k])[:, None]
        for box, half, cols, other in self._box_pairs:       # at most two groups: a pair has two bodies
            local = np.einsum("mnji,mnj->mni", R[box], centers[other] - t[box])
            excess = np.abs(local) - half[:, None]
            out = np.maximum(excess, 0.0)
            signed = np.sqrt(np.einsum("mni,mni->mn", out, out)) + np.minimum(excess.max(axis=2), 0.0)
            lb[cols] = np.maximum(lb[cols], signed - r[other][:, None])
        return lb.T

    def _carried_bounds(self, q: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """(N, P) lower bounds carried from the pool (every pair's bound at
        the last calls' samples, with their joints and object poses) to all
        arms' joints q (N, n) and object poses (N, 12: origin and rotation
        entries), each sample's from the pooled sample of the nearest object
        pose: a signed distance falls by at most the two bodies' largest
        point displacement, which the joint and object moves bound through
        ``_levers`` (no placements needed: a sample they clear costs none)."""
        rows = self._pool.rows
        m = self._pool.nearest(pose)
        dX = pose - rows["pose"][m]
        moves = np.hstack([np.abs(q - rows["q"][m]), np.linalg.norm(dX[:, :3], axis=1, keepdims=True),
                           np.linalg.norm(dX[:, 3:], axis=1, keepdims=True)])
        move = moves @ self._levers
        return rows["bounds"][m] - move[:, self.pairs[:, 0]] - move[:, self.pairs[:, 1]]

    def _boxes_in_pairs(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """The pairs with a box body, as arrays over them: the box's index,
        its half sides (m), the pair's index and the pair's other body; one
        group for the pairs' first bodies that are boxes, one for their
        second (a pair's column appears once per group)."""
        boxes = np.array([isinstance(b.geometry, coal.Box) for b in self.bodies], bool)
        out = []
        for side in (0, 1):
            cols = np.flatnonzero(boxes[self.pairs[:, side]])
            if len(cols):
                box, other = self.pairs[cols, side], self.pairs[cols, 1 - side]
                half = np.array([self.bodies[b].geometry.halfSide for b in box], float)
                out.append((box, half, cols, other))
        return out

    def clearance(self, Qs: list[np.ndarray], X: np.ndarray, up_to: float) -> tuple[np.ndarray, np.ndarray]:
        """Per sample the smallest signed distance (m) over the checked pairs
        and that pair's index, exact where below ``up_to`` (m); where no pair
        comes that close the value is ``up_to`` and the pair -1 (ties: the
        lower pair index). Pairs are measured in the order of their lower
        bounds, and a sample stops at the first bound above its closest
        distance so far. The bounds: the bounding spheres' (``lower_bounds``)
        and every pair's bound or measured distance at the nearest sample of
        the last calls less how far its bodies can have moved since
        (``_carried_bounds``: a search's next shape, close to its last one,
        or a finer grid of one measures little more than its closest pairs,
        and a sample whose carried bounds all exceed ``up_to`` needs no
        placements). Either way the values are the minima over every pair
        measured exactly: the pool changes what a call costs, never what
        it returns. Planar pairs of swept spheres: every pair at every
        sample by one compiled call instead (``compiled_clearance``), no
        bounds."""
        if self._compiled is not None:
            return _minimum(self._compiled_distances(Qs, X), up_to)
        N = len(X)
        q, pose = np.hstack(Qs), np.hstack([X[:, :3, 3], X[:, :3, :3].reshape(N, 9)])
        carried = self._carried_bounds(q, pose) if len(self._pool) else np.full((N, len(self.pairs)), -np.inf)
        bounds = carried.copy()                        # what the next calls carry: measured where measured
        value, pair = np.full(N, float(up_to)), np.full(N, -1)
        at = np.flatnonzero((carried < up_to).any(axis=1))          # the samples the carried bounds leave open
        if at.size:
            R, t, centers = _body_major(self.placements([Q[at] for Q in Qs], X[at]), self._centers)
            bounds[at] = np.maximum(self._sphere_bounds(R, t, centers), carried[at])
            value[at], pair[at], measured = self._closest(R, t, bounds[at], up_to)
            bounds[at] = np.where(np.isnan(measured), bounds[at], measured - MEASURE_SLACK)
        if self._levers is not None:
            self._pool.add(pose, pose=pose, q=q, bounds=bounds)
        return value, pair

    def _compiled_distances(self, Qs: list[np.ndarray], X: np.ndarray) -> np.ndarray:
        """(N, P) every pair's signed distance (m) at every sample by the
        compiled closed forms, coal's where a cylinder's closest point lies
        on a cap or it is in penetration near its caps (``_coal_cases``)."""
        d, s, t, m = self._compiled.values(compiled_clearance.inputs(Qs, X), self._numbers)
        fix = self._coal_cases(d, s, t, m)
        if fix.any():
            rows, cols = np.nonzero(fix)
            at, row_of = np.unique(rows, return_inverse=True)
            W = self.placements([Q[at] for Q in Qs], X[at])
            for e, p in zip(row_of.tolist(), cols.tolist()):
                of = self._transforms(W[e, :, :3, :3], W[e, :, :3, 3])
                i, k = self.pairs[p].tolist()
                d[at[e], p] = self._measure(p, of(i), of(k))
        return d

    def _coal_cases(self, d: np.ndarray, s: np.ndarray, t: np.ndarray, m: np.ndarray) -> np.ndarray:
        """Where the closed forms do not hold (every pair's distances d,
        closest points' parameters s, t and margins m inside a cylinder's
        caps, ``swept_spheres.margin``; (N, P) each): a cylinder's closest
        point on a cap, or a cylinder in penetration deeper than the other
        body stays inside its caps (then a cap may be the shorter way out)."""
        capped = self._capped_pair[0] | self._capped_pair[1]
        return self._on_cap(s, t) | (capped & ~(d > 0.0) & ~(-d <= m))

    def _on_cap(self, s: np.ndarray, t: np.ndarray, p=slice(None)) -> np.ndarray:
        """Where pairs p's closest point on a cylinder (parameters s on body
        i, t on body k) lies on a cap, not strictly between them."""
        ci, ck = self._capped_pair[0][p], self._capped_pair[1][p]
        return (ci & ~((s > 0.0) & (s < 1.0))) | (ck & ~((t > 0.0) & (t < 1.0)))

    def _closest(self, R: np.ndarray, t: np.ndarray, lb: np.ndarray, up_to: float):
        """``clearance``'s (value, pair) at samples with body rotations R (B,
        N, 3, 3), origins t (B, N, 3) and pair bounds lb (N, P), and the
        distances measured (N, P; NaN: not measured)."""
        N = len(lb)
        value, pair, measured = np.full(N, float(up_to)), np.full(N, -1), np.full(lb.shape, np.nan)
        near = np.where(lb < up_to, lb, np.inf)
        order = np.argsort(near, axis=1, kind="stable")
        pairs = self.pairs.tolist()
        for n in np.flatnonzero(np.isfinite(near).any(axis=1)).tolist():
            best, arg, bound, of = value[n], -1, near[n].tolist(), self._transforms(R[:, n], t[:, n])
            for p in order[n].tolist():
                if not bound[p] <= best:          # sorted: no later pair can come closer
                    break
                i, k = pairs[p]
                d = measured[n, p] = self._measure(p, of(i), of(k))
                if d < best or (d == best and arg >= 0 and p < arg):
                    best, arg = d, p
            value[n], pair[n] = best, arg
        return value, pair, measured

    def pair_distances(self, Qs: list[np.ndarray], X: np.ndarray, pair: np.ndarray,
                       default: np.ndarray) -> np.ndarray:
        """Signed distance (m) of the one pair ``pair[n]`` per sample (the
        closest of a nearby configuration: how the search differentiates the
        clearance); ``default[n]`` where pair[n] is -1."""
        out = np.array(default, dtype=float)
        rows = np.flatnonzero(pair >= 0)
        if len(rows) == 0:
            return out
        if self._compiled is not None:
            out[rows] = self._compiled_distances([Q[rows] for Q in Qs], X[rows])[np.arange(len(rows)), pair[rows]]
            return out
        W = self.placements([Q[rows] for Q in Qs], X[rows])
        for m, n in enumerate(rows.tolist()):
            p = int(pair[n])
            i, k = self.pairs[p]
            of = self._transforms(W[m, :, :3, :3], W[m, :, :3, 3])
            out[n] = self._measure(p, of(i), of(k))
        return out

    def distance_derivatives(self, Qs: list[np.ndarray], X: np.ndarray, pair: np.ndarray, dQ: list[np.ndarray],
                             V: np.ndarray) -> np.ndarray | None:
        """(N, Z): the derivatives of the signed distance of the one pair
        ``pair[n]`` per sample (0 where it is -1) along Z directions, each
        moving the arms' joints by dQ (per arm (N, n_a, Z), rad or m per
        unit) and the object by the twist V (N, 6, Z: linear, angular, world
        frame, at the object's origin X[:, :3, 3]). From the pair's witness
        points p_i, p_k and its normal u (from body i to body k): d' = u .
        (v_k(p_k) - v_i(p_i)), v_b(p) the velocity of body b's point at p
        (the distance is stationary in where on the bodies it is measured;
        where it is not smooth, e.g. a face parallel to a face, this is the
        derivative at the witness points coal returns). For pairs apart
        (GJK's witness points, to WITNESS_TOLERANCE); in penetration EPA's
        normal need not be the depth's gradient. None where an arm's joints
        are not all revolute or prismatic about one axis."""
        if self._arm_joints is None:
            return None
        out = np.zeros((len(X), V.shape[2]))
        rows = np.flatnonzero(pair >= 0)
        if len(rows) and self._compiled is not None:
            out[rows], on_cap = self._compiled_derivatives(Qs, X, rows, pair[rows], dQ, V)
            rows = rows[on_cap]                                  # those from their witness points, below
        if len(rows) == 0:
            return out
        poses = self._joint_poses([Q[rows] for Q in Qs])
        ik = self.pairs[pair[rows]]                                  # (n, 2) the pairs' bodies
        points, u = self._witnesses(self._bodies_at(poses, X[rows]), pair[rows])
        v = [self._point_velocities(ik[:, side], points[:, side], rows, poses, X, dQ, V) for side in (0, 1)]
        out[rows] = np.einsum("nx,nxz->nz", u, v[1] - v[0])
        return out

    def _compiled_derivatives(self, Qs, X, rows: np.ndarray, pair: np.ndarray, dQ, V) -> tuple[np.ndarray, np.ndarray]:
        """``distance_derivatives`` at samples ``rows`` (pairs ``pair``) from
        the compiled Jacobian in (q, the object's rotation and origin): the
        joints move by dQ, the rotation by omega x R, the origin by v (V's
        linear part is the origin's velocity); and where a cylinder's
        closest point lies on a cap (bool per row: not differentiated here)."""
        n = len(rows)
        J, s, t = self._compiled.jacobian(compiled_clearance.inputs([Q[rows] for Q in Qs], X[rows]), self._numbers)
        k = np.arange(n)
        Jp = J[k, pair]                                               # (n, n_total + 12)
        n_q = Jp.shape[1] - 12
        Vr = V[rows]
        # R's column j moves by omega x R_j: sum_j J_j . (omega x R_j) = omega . sum_j R_j x J_j
        turn = _cross(X[rows, :3, :3], Jp[:, n_q:n_q + 9].reshape(n, 3, 3), axis=1).sum(axis=2)   # (n, 3)
        dq = np.concatenate([d[rows] for d in dQ], axis=1)            # (n, n_total, Z)
        out = (np.einsum("nq,nqz->nz", Jp[:, :n_q], dq) + np.einsum("nx,nxz->nz", turn, Vr[:, 3:])
               + np.einsum("nx,nxz->nz", Jp[:, n_q + 9:], Vr[:, :3]))
        return out, self._on_cap(s[k, pair], t[k, pair], pair)          # rows apart: only the caps

    def _witnesses(self, W: np.ndarray, pair: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The witness points (n, 2, 3) and normals (n, 3, from body i to
        body k) of pair[m] at sample m of the body poses W (n, B, 4, 4):
        coal's (GJK to WITNESS_TOLERANCE)."""
        R, t, _ = _body_major(W, self._centers)
        points, u = np.empty((len(pair), 2, 3)), np.empty((len(pair), 3))
        res = self._result
        for m, (p, (i, k)) in enumerate(zip(pair.tolist(), self.pairs[pair].tolist())):
            of = self._transforms(R[:, m], t[:, m])
            res.clear()
            self._functors[p](of(i), of(k), self._witness_request, res)
            points[m, 0], points[m, 1], u[m] = res.getNearestPoint1(), res.getNearestPoint2(), res.normal
        return points, u

    def _point_velocities(self, bodies: np.ndarray, p: np.ndarray, rows: np.ndarray, poses, X, dQ, V) -> np.ndarray:
        """(n, 3, Z): the velocity of body bodies[m]'s point at p[m] (world)
        per direction at sample rows[m] (row m of ``poses``, the arms'
        joint poses there)."""
        out = np.zeros((len(rows), 3, V.shape[2]))
        arm = self._owners[bodies]
        on = np.flatnonzero(arm == OBJECT)
        if len(on):
            Vn = V[rows[on]]
            out[on] = Vn[:, :3] + _cross(Vn[:, 3:], (p[on] - X[rows[on], :3, 3])[:, :, None], axis=1)
        for a, aj in enumerate(self._arm_joints):
            on = np.flatnonzero(arm == a)
            if not len(on):
                continue
            M = poses[a][on[:, None], aj.joints[None, :]]             # (n, n_a, 4, 4): the joints' world poses
            axis = np.einsum("njxy,jy->njx", M[..., :3, :3], aj.axes)
            lin = np.where(aj.revolute[None, :, None], _cross(axis, p[on][:, None] - M[..., :3, 3], axis=-1), axis)
            lin *= aj.moves[bodies[on]][:, :, None]
            out[on] = np.einsum("njx,njz->nxz", lin, dQ[a][rows[on]])
        return out

    def closest(self, Qs: list[np.ndarray], X: np.ndarray, pairs=None) -> list[Closest]:
        """The closest checked pair at each sample, exactly, with its witness
        points (every pair, or only those named in ``pairs``, (a, b) tuples:
        for reports, not the hot path)."""
        W = self.placements(Qs, X)
        wanted = None if pairs is None else {frozenset(p) for p in pairs}
        out = []
        for n in range(len(X)):
            best = None
            for p, (i, k) in enumerate(self.pairs):
                if wanted is not None and frozenset(self.pair_names(p)) not in wanted:
                    continue
                d, pts = self._distance(i, k, W[n, i], W[n, k], witness=True)
                if best is None or d < best.distance:
                    best = Closest(self.pair_names(p), float(d), pts)
            out.append(best)
        return out

    def all_distances(self, Qs: list[np.ndarray], X: np.ndarray) -> np.ndarray:
        """(N, P) signed distances of every checked pair (m)."""
        W = self.placements(Qs, X)
        return np.array([[self._distance(i, k, W[n, i], W[n, k]) for i, k in self.pairs]
                         for n in range(len(X))]).reshape(len(X), len(self.pairs))


def _minimum(D: np.ndarray, up_to: float) -> tuple[np.ndarray, np.ndarray]:
    """Per row of the (N, P) distances D its least and that pair (ties:
    the lower index), or up_to and -1 where none is below up_to."""
    pair = np.argmin(D, axis=1)
    value = D[np.arange(len(D)), pair]
    far = ~(value < up_to)
    value[far], pair[far] = up_to, -1
    return value, pair


def collision_model(chain: Chain, environment: tuple[Obstacle, ...] = (), joint_poses=None) -> CollisionModel | None:
    """The chain's collision model, or None when it checks no pair (no
    geometry given). ``joint_poses``: ``CollisionModel``'s."""
    model = CollisionModel(chain, environment, joint_poses)
    return model if model else None
