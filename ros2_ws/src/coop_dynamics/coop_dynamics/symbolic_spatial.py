"""The spatial closed chain (two URDF arms, rigid grasps, a turning object)
as compiled functions with exact derivatives: the spatial counterpart of
``symbolic`` (whose cache, compiler and evaluator it shares).

URDF arms have no closed-form IK, so the joints are an input: ``ik_function``
gives the closure residual e(c, q) of both arms and their Newton steps in
the free joints, for a Newton iteration of all samples at once
(``Evaluator.newton``), and
``chain_function`` maps each sample's object coordinates and their path
derivatives z = (c, c', c'') (``coordinates``: c = (x, y, z, r), m, and the
rotation vector r relative to the start's orientation R0) with the joints q
that hold it there to what the planner limits: q', q'' (the free joints'
grasp Jacobians, as ``kinematics.joint_rates``; held joints at rest), the
normalised torque split psi = H / T^2 + G under a linear rule
(``closed_chain.torque_split``), the torques E of the internal wrench
directions N0, each arm's grasp Jacobian (free columns, for the rank check)
and D, the total derivative of all of them and of q in z: q depends on c by
the implicit-function theorem, dq/dc = -(de/dq)^-1 de/dc. The arms'
kinematics and dynamics are recursions over the pinocchio model's joints
(``SpatialArm``), equal to pinocchio to 1e-10 (tests).

The arms' numbers (joint placements, inertias, effort limits), the grasp
offsets, the object's mass and inertia and gravity are constants of the
expressions: the cache key (``symbolic._digest``) covers them, so a changed
system file builds anew. R0 and N0 are inputs (they differ per request).
"""
from __future__ import annotations

import hashlib
import threading

import casadi as ca
import numpy as np

from . import load_distribution as ld
from . import symbolic
from .model import joint_axis

_LOCK = threading.Lock()
_LOADED: dict[tuple, tuple] = {}
_SOURCE = hashlib.sha256(open(__file__, "rb").read()).hexdigest()


def _rotation(axis: np.ndarray, q):
    """Rotation matrix (casadi) by angle q about a unit axis (Rodrigues)."""
    K = _skew(ca.DM(axis))
    return ca.DM.eye(3) + ca.sin(q) * K + (1 - ca.cos(q)) * ca.mtimes(K, K)


def vee_skew(R):
    """The skew part of R as a 3-vector: zero iff R is a rotation by 0 (or pi)."""
    return 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])


def _skew(r):
    return ca.vertcat(ca.horzcat(0, -r[2], r[1]), ca.horzcat(r[2], 0, -r[0]), ca.horzcat(-r[1], r[0], 0))


class SpatialArm:
    """Symbolic kinematics and dynamics of one arm (casadi SX) from its
    pinocchio model, by recursions over its joints (world coordinates):

    motion(q, qd, qdd) -> (p (3,), R (3, 3), V (6,), A (6,)): the tool
    frame's position and rotation, its twist (linear velocity of the tool
    origin, angular velocity) and classical acceleration, world axes
    (pinocchio's LOCAL_WORLD_ALIGNED; J = dV/dqd, drift = A at qdd = 0);
    rnea(q, qd, qdd) -> (n,) N.m, gravity included."""

    def __init__(self, am):
        self.am, self.n = am, am.n
        q, qd, qdd = (ca.SX.sym(s, self.n) for s in ("q", "qd", "qdd"))
        m, f = am.model, am.model.frames[am.tool]
        self.R, self.p, self.z = self._placements(m, q)
        w, dw, v, a = self._forward(m, qd, qdd, ca.DM.zeros(3))
        j = f.parentJoint
        R = ca.mtimes(self.R[j], ca.DM(f.placement.rotation))
        d = ca.mtimes(self.R[j], ca.DM(f.placement.translation))
        V = ca.vertcat(v[j] + ca.cross(w[j], d), w[j])
        A = ca.vertcat(a[j] + ca.cross(dw[j], d) + ca.cross(w[j], ca.cross(w[j], d)), dw[j])
        self.motion = ca.Function("motion", [q, qd, qdd], [self.p[j] + d, R, V, A])
        self.J = ca.Function("J", [q], [ca.jacobian(V, qd)])
        self.rnea = ca.Function("rnea", [q, qd, qdd], [self._rnea(m, qd, qdd)])

    def _placements(self, m, q):
        """Per joint j: world rotation R[j] and origin p[j] of its frame, and
        its axis z[j] (world)."""
        R, p, z = {0: ca.DM.eye(3)}, {0: ca.DM.zeros(3)}, {}
        for j in range(1, m.njoints):
            lam, Mj = m.parents[j], m.jointPlacements[j]
            Rj = ca.mtimes(R[lam], ca.DM(Mj.rotation))
            p[j] = p[lam] + ca.mtimes(R[lam], ca.DM(Mj.translation))
            axis = joint_axis(m.joints[j])
            z[j] = ca.mtimes(Rj, ca.DM(axis))
            R[j] = ca.mtimes(Rj, _rotation(axis, q[m.joints[j].idx_v]))
        return R, p, z

    def _forward(self, m, qd, qdd, base_acc):
        """Forward pass: per joint the angular velocity w and acceleration dw
        of its body, the velocity v and acceleration a of its origin (on the
        axis), the base accelerating at ``base_acc`` (-g for dynamics)."""
        w, dw, v, a = {0: ca.DM.zeros(3)}, {0: ca.DM.zeros(3)}, {0: ca.DM.zeros(3)}, {0: base_acc}
        for j in range(1, m.njoints):
            lam, k = m.parents[j], m.joints[j].idx_v
            d = self.p[j] - self.p[lam]
            v[j] = v[lam] + ca.cross(w[lam], d)
            a[j] = a[lam] + ca.cross(dw[lam], d) + ca.cross(w[lam], ca.cross(w[lam], d))
            w[j] = w[lam] + self.z[j] * qd[k]
            dw[j] = dw[lam] + self.z[j] * qdd[k] + ca.cross(w[lam], self.z[j] * qd[k])
        return w, dw, v, a

    def _rnea(self, m, qd, qdd):
        """Recursive Newton-Euler: the forward pass with gravity as the base's
        acceleration -g, each body's force and moment about its COM, the
        backward pass of forces f and moments n about each joint origin;
        tau_j = z_j . n_j (+ the rotor's armature)."""
        w, dw, _, a = self._forward(m, qd, qdd, -ca.DM(np.asarray(m.gravity.linear)))
        f, n = {}, {}
        tau = ca.SX.zeros(self.n)
        for j in range(m.njoints - 1, 0, -1):
            I, R = m.inertias[j], self.R[j]
            r = ca.mtimes(R, ca.DM(I.lever))                                 # origin -> COM
            Iw = ca.mtimes(ca.mtimes(R, ca.DM(I.inertia)), R.T)              # about the COM, world axes
            F = I.mass * (a[j] + ca.cross(dw[j], r) + ca.cross(w[j], ca.cross(w[j], r)))
            f[j] = F
            n[j] = ca.mtimes(Iw, dw[j]) + ca.cross(w[j], ca.mtimes(Iw, w[j])) + ca.cross(r, F)
            for c in range(j + 1, m.njoints):                                # children, done already
                if m.parents[c] == j:
                    f[j] = f[j] + f[c]
                    n[j] = n[j] + n[c] + ca.cross(self.p[c] - self.p[j], f[c])
            k = m.joints[j].idx_v
            tau[k] = ca.dot(self.z[j], n[j]) + m.armature[k] * qdd[k]
        return tau


# -- the object's chart, symbolically (``coordinates``) -------------------------------------------
def _so3(r):
    """exp([r]x) and the right Jacobian J(r), with the series of
    ``coordinates._coefficients`` below |r| = 0.1 (both branches finite
    everywhere, so their derivatives are too)."""
    t2 = ca.dot(r, r)
    small = t2 < 0.01
    ts = ca.if_else(small, 1.0, ca.sqrt(t2))
    t4 = t2 * t2
    a = ca.if_else(small, 0.5 - t2 / 24 + t4 / 720 - t4 * t2 / 40320, (1 - ca.cos(ts)) / ts**2)
    b = ca.if_else(small, 1 / 6 - t2 / 120 + t4 / 5040 - t4 * t2 / 362880, (ts - ca.sin(ts)) / ts**3)
    s = ca.if_else(small, 1 - t2 / 6 + t4 / 120 - t4 * t2 / 5040, ca.sin(ts) / ts)
    K = _skew(r)
    K2 = ca.mtimes(K, K)
    return ca.DM.eye(3) + s * K + a * K2, ca.DM.eye(3) - a * K + b * K2


def _object_motion(c, cp, cpp, R0):
    """The object's position p (m) and rotation R at c = (p, r), and its
    angular velocity w and acceleration al (world frame, per unit lambda and
    per unit lambda squared) from c', c'' (``coordinates.Coordinates.motion``)."""
    r, rp, rpp = c[3:], cp[3:], cpp[3:]
    E, Jr = _so3(r)
    R = ca.mtimes(R0, E)
    wb = ca.mtimes(Jr, rp)
    alb = ca.mtimes(Jr, rpp) + ca.mtimes(ca.jacobian(wb, r), rp)
    return c[:3], R, ca.mtimes(R, wb), ca.mtimes(R, alb)


# -- structure ------------------------------------------------------------------------------------------
def supported(chain, rule: str) -> bool:
    """A spatial chain the functions model: two rigid grasps, a turning
    object, every free joint count square with its grasp (6), a linear rule."""
    s = chain.system
    return (not s.planar and s.object_rotates and rule in ld.LINEAR_RULES
            and all(g.type == "rigid" for g in s.grasps)
            and all(int((~am.spec.held).sum()) == 6 for am in chain.arms))


def _numbers(chain) -> bytes:
    """Every number the expressions take from the chain (what the cache key covers)."""
    parts = []
    for am in chain.arms:
        m = am.model
        parts += [np.asarray(M.homogeneous) for M in m.jointPlacements]
        parts += [np.asarray(joint_axis(m.joints[j])) for j in range(1, m.njoints)]
        parts += [np.r_[I.mass, I.lever, I.inertia.ravel()] for I in m.inertias]
        tool = m.frames[am.tool]
        parts += [np.asarray(m.armature), np.asarray(m.gravity.linear), np.asarray(tool.placement.homogeneous),
                  np.array([tool.parentJoint, *m.parents], float),
                  am.spec.limits("effort"), am.spec.held.astype(float)]
    s = chain.system
    parts += [np.asarray(g.pose) for g in s.grasps]
    parts += [np.r_[s.object.mass, np.asarray(s.object.inertia).ravel(), np.asarray(s.gravity)],
              ld.wrench_weights(chain, np.eye(4)[None])]
    return b"".join(np.ascontiguousarray(p, dtype=float).tobytes() for p in parts)


def key(chain, rule: str) -> tuple:
    """The cache key of a chain's functions: its numbers' digest and the rule."""
    return ("spatial", hashlib.sha256(_numbers(chain)).hexdigest(), rule, _SOURCE)


# -- the expressions ----------------------------------------------------------------------------------
class _Model:
    """The symbols and per-arm expressions both functions share."""

    def __init__(self, chain):
        self.chain = chain
        self.arms = [SpatialArm(am) for am in chain.arms]
        self.n = [am.n for am in chain.arms]
        self.free = [np.flatnonzero(~am.spec.held) for am in chain.arms]
        self.slices, i = [], 0
        for n in self.n:
            self.slices.append(slice(i, i + n))
            i += n
        self.z = ca.SX.sym("z", 18)
        self.q = ca.SX.sym("q", i)
        self.R0 = ca.SX.sym("R0", 9)
        c, cp, cpp = self.z[:6], self.z[6:12], self.z[12:]
        self.c, self.cp, self.cpp = c, cp, cpp
        self.p, self.R, self.w, self.al = _object_motion(c, cp, cpp, ca.reshape(self.R0, 3, 3))

    def offset(self, a: int):
        """r_a = p_Ea - p_C (world) and the tool's target pose (p, R)."""
        T = self.chain.grasp_offsets[a]
        r = ca.mtimes(self.R, ca.DM(T[:3, 3]))
        return r, self.p + r, ca.mtimes(self.R, ca.DM(T[:3, :3]))

    def residual(self, a: int):
        """Arm a's closure residual (6,): tool position minus target (m),
        the skew part of R_target^T R_tool."""
        qa = self.q[self.slices[a]]
        zero = ca.SX.zeros(self.n[a])
        pt, Rt, _, _ = self.arms[a].motion(qa, zero, zero)
        _, p, R = self.offset(a)
        return ca.vertcat(pt - p, vee_skew(ca.mtimes(R.T, Rt)))

    def free_columns(self, a: int):
        return [self.slices[a].start + int(k) for k in self.free[a]]


def ik_function(chain, name: str = "ik") -> ca.Function:
    """(z, q, R0) -> e (12,): both arms' residuals (``_Model.residual``;
    only c of z is read), step (12,): each arm's Newton step in its free
    joints, (de/dq)^-1 e (the solve inside: one call an iteration)."""
    M = _Model(chain)
    e = [M.residual(a) for a in range(2)]
    step = [ca.solve(ca.jacobian(e[a], M.q[M.free_columns(a)]), e[a]) for a in range(2)]
    return ca.Function(name, [M.z, M.q, M.R0], [ca.densify(ca.vertcat(*e)), ca.densify(ca.vertcat(*step))],
                       ["z", "q", "R0"], ["e", "step"])


def frames_function(chain, name: str = "frames") -> ca.Function:
    """q (n_total) -> every joint's world pose after its motion (pinocchio's
    oMi for joints 1..), per arm in order, each as its rotation
    (column-major) and origin: 12 numbers a joint."""
    M = _Model(chain)
    out = []
    for a, arm in enumerate(M.arms):
        R, p, _ = arm._placements(chain.arms[a].model, M.q[M.slices[a]])
        out += [ca.vertcat(ca.vec(R[j]), p[j]) for j in range(1, chain.arms[a].model.njoints)]
    return ca.Function(name, [M.q], [ca.densify(ca.vertcat(*out))], ["q"], ["frames"])


def chain_function(chain, rule: str, part: str = "values", name: str = "spatial") -> ca.Function:
    """(z, q, R0, N0) -> ``part`` "values": ``symbolic.OUTPUTS`` but q,
    elbow and D: q', q'' (n_total,), H, G (n_total,), E (n_total x n_int,
    column-major), Jr (each arm's 6 x free grasp Jacobian, column-major);
    "derivatives": D = d(q', q'', H, G, E, q) / dz, q's dependence on c
    included (implicit-function theorem). Two functions: a shape's values
    are needed at every evaluation, its derivatives only where the search
    takes a gradient (the derivatives cost ~15x the values)."""
    M = _Model(chain)
    s = chain.system
    n_total = M.q.shape[0]
    m = 12
    N0 = ca.SX.sym("N0", m * 6)
    qp, qpp = ca.SX.zeros(n_total), ca.SX.zeros(n_total)
    tau_h, tau_g, A_blocks, G_blocks, Jrs, dq = [], [], [], [], [], ca.SX.zeros(n_total, 18)
    for a, arm in enumerate(M.arms):
        sl, cols = M.slices[a], M.free_columns(a)
        qa = M.q[sl]
        r, _, _ = M.offset(a)
        VE = ca.vertcat(M.cp[:3] + ca.cross(M.w, r), M.w)
        AE = ca.vertcat(M.cpp[:3] + ca.cross(M.al, r) + ca.cross(M.w, ca.cross(M.w, r)), M.al)
        J = arm.J(qa)
        Jf = J[:, list(M.free[a])]
        Jrs.append(ca.vec(Jf))
        qpa = ca.SX.zeros(M.n[a])
        qpa[list(M.free[a])] = ca.solve(Jf, VE)
        drift = arm.motion(qa, qpa, ca.SX.zeros(M.n[a]))[3]
        qppa = ca.SX.zeros(M.n[a])
        qppa[list(M.free[a])] = ca.solve(Jf, AE - drift)
        qp[sl], qpp[sl] = qpa, qppa
        lim = ca.DM(chain.arms[a].spec.limits("effort"))
        g = arm.rnea(qa, ca.SX.zeros(M.n[a]), ca.SX.zeros(M.n[a]))
        tau_h.append((arm.rnea(qa, qpa, qppa) - g) / lim)
        tau_g.append(g / lim)
        A_blocks.append(J.T / ca.repmat(lim, 1, 6))
        Ga = ca.SX.eye(6)
        Ga[3:, :3] = _skew(r)
        G_blocks.append(Ga)
        e = M.residual(a)
        dq[cols, :] = -ca.solve(ca.jacobian(e, M.q[cols]), ca.jacobian(e, M.z))
    obj = s.object
    Iw = ca.mtimes(ca.mtimes(M.R, ca.DM(np.asarray(obj.inertia))), M.R.T)
    W = ca.horzcat(ca.vertcat(obj.mass * M.cpp[:3], ca.mtimes(Iw, M.al) + ca.cross(M.w, ca.mtimes(Iw, M.w))),
                   ca.vertcat(-obj.mass * ca.DM(np.asarray(s.gravity)), ca.DM.zeros(3)))
    A = ca.diagcat(*A_blocks)
    weights = ca.DM(ld.wrench_weights(chain, np.eye(4)[None]))
    psi = symbolic._distribute(rule, A, ca.horzcat(ca.vertcat(*tau_h), ca.vertcat(*tau_g)), W, G_blocks,
                               [6, 6], weights)
    E = symbolic._internal_torques(A, ca.horzcat(*G_blocks), weights, ca.reshape(N0, m, 6))
    if part == "values":
        out = [ca.densify(o) for o in (qp, qpp, psi[:, 0], psi[:, 1], E, ca.vertcat(*Jrs))]
        return ca.Function(name, [M.z, M.q, M.R0, N0], out, ["z", "q", "R0", "N0"],
                           ["qp", "qpp", "H", "G", "E", "Jr"])
    rows = ca.vertcat(qp, qpp, psi[:, 0], psi[:, 1], E)
    D = ca.vertcat(ca.jacobian(rows, M.z) + ca.mtimes(ca.jacobian(rows, M.q), dq), dq)
    return ca.Function(name, [M.z, M.q, M.R0, N0], [ca.densify(D)], ["z", "q", "R0", "N0"], ["D"])


# -- compiled, cached ------------------------------------------------------------------------------
class Evaluator:
    """A spatial chain's four compiled functions (values, derivatives, ik,
    frames) on N samples at once.

    ``ik(z, Q, R0)``: e (N, 12) and step (N, 12), each arm's residual
    and its Newton step in the arm's free joints. ``__call__(z, Q, R0, N0)``:
    what ``symbolic.Evaluator`` returns for a planar chain, with the given
    joints Q (N, n_total) as q, no elbow columns (N, 0) and D None: q, q',
    q'', H, G, E (N, n_total, n_int), elbow, Jr (N, per-arm 6 x free
    column-major), None; ``derivatives(z, Q, R0, N0)``: D (N, outputs, 18),
    evaluated only where asked."""

    def __init__(self, functions: dict, chain):
        self._values = symbolic.Evaluator(functions["values"], mapped=2)
        self._derivatives = symbolic.Evaluator(functions["derivatives"], mapped=2)
        self._ik = symbolic.Evaluator(functions["ik"], mapped=2)
        self._frames = symbolic.Evaluator(functions["frames"], mapped=1)
        self.free, self._joints, i = [], [], 0       # per arm: free joints' columns, joint count (oMi 1..)
        for am in chain.arms:
            self.free.append(i + np.flatnonzero(~am.spec.held))
            self._joints.append(am.model.njoints - 1)
            i += am.n

    def joint_poses(self, Qs: list[np.ndarray]) -> list[np.ndarray]:
        """Every arm's joint poses (N, njoints, 4, 4), world frame (pinocchio's
        oMi, the universe first) at its joints Qs (per arm (N, n_a), rad):
        ``collision.CollisionModel``'s kinematics."""
        N = len(Qs[0])
        f = self._frames.run(np.hstack(Qs))[0].reshape(N, sum(self._joints), 12)
        out, k = [], 0
        for n in self._joints:
            M = np.zeros((N, n + 1, 4, 4))
            M[:, :, 3, 3] = 1.0
            M[:, 0, :3, :3] = np.eye(3)
            M[:, 1:, :3, :3] = f[:, k:k + n, :9].reshape(N, n, 3, 3).transpose(0, 1, 3, 2)
            M[:, 1:, :3, 3] = f[:, k:k + n, 9:]
            out.append(M)
            k += n
        return out

    def ik(self, z: np.ndarray, Q: np.ndarray, R0: np.ndarray):
        return self._ik.run(z, Q, R0)

    def __call__(self, z: np.ndarray, Q: np.ndarray, R0: np.ndarray, N0: np.ndarray):
        N = len(z)
        qp, qpp, H, G, E, Jr = self._values.run(z, Q, R0, N0)
        return Q, qp, qpp, H, G, symbolic.per_sample_E(E, Q.shape[1]), np.zeros((N, 0)), Jr, None

    def derivatives(self, z: np.ndarray, Q: np.ndarray, R0: np.ndarray, N0: np.ndarray) -> np.ndarray:
        """D (N, outputs, 18) of the samples (``chain_function``'s "derivatives")."""
        D = self._derivatives.run(z, Q, R0, N0)[0]
        return symbolic.per_sample_D(D, len(z), z.shape[1])

    def newton(self, z: np.ndarray, Q0: np.ndarray, R0: np.ndarray, tol: float = 1e-12,
               max_iter: int = 10) -> np.ndarray | None:
        """Joints (N, n_total) that hold the object at c (z's first columns):
        Newton's method on every sample at once from Q0, each arm stepped
        where its residual norm is at least ``tol`` (where it is less,
        its joints stay bitwise). None where some sample does not converge
        in ``max_iter`` steps."""
        Q = np.array(Q0, dtype=float)
        todo = np.arange(len(z))
        for it in range(max_iter + 1):
            e, step = self.ik(z[todo], Q[todo], R0)
            err = np.sqrt((e.reshape(-1, 2, 6) ** 2).sum(axis=2)) >= tol        # (n, arms): not yet
            keep = err.any(axis=1)
            if not keep.any():
                return Q
            if it == max_iter:
                return None
            for a, cols in enumerate(self.free):
                at = np.flatnonzero(err[:, a])
                if at.size:
                    Q[todo[at][:, None], cols] -= step[at, 6 * a:6 * a + 6]
            todo = todo[keep]
        return None


def _name(kind: str, key: tuple) -> str:
    return f"spatial_{kind}_" + symbolic._digest(key)[:16]


def compiled(chain, rule: str) -> Evaluator | None:
    """The chain's compiled functions (``chain_function``, ``ik_function``,
    ``frames_function``) as an ``Evaluator``, built and compiled on first use (the chain function
    of a 6- or 7-joint arm pair: 20-30 s with gcc -O1, once per system and
    rule) and loaded from ``symbolic.cache_dir()`` after. None where the
    chain is not ``supported`` or, with a warning, where no C compiler is
    found or compiling fails (the numeric path)."""
    if not supported(chain, rule):
        return None
    k = key(chain, rule)
    with _LOCK:
        if k not in _LOADED:
            libs = {}
            builders = {"ik": lambda n: ik_function(chain, n), "frames": lambda n: frames_function(chain, n),
                        "values": lambda n: chain_function(chain, rule, "values", n),
                        "derivatives": lambda n: chain_function(chain, rule, "derivatives", n)}
            for kind, build in builders.items():
                name = _name(kind, k)
                lib = symbolic._library(name, lambda: build(name))
                if lib is None:
                    return None
                libs[kind] = ca.external(name, str(lib))
            _LOADED[k] = Evaluator(libs, chain)
        return _LOADED[k]

