"""The planar closed chain as compiled functions with exact derivatives.

Per sample, from the object's coordinates and their path derivatives
z = (c, c', c'') (``coordinates``: c = (x, y[, yaw]) m and rad, world frame)
to what the planner limits: both arms' joints q (the closed-form IK of
``closure.ik_arm``), their rates q', q'' (the grasp Jacobians, as
``kinematics.joint_rates``), the normalised torque split psi = H / T^2 + G
under a linear load-distribution rule (``closed_chain.torque_split``), the
torques E of the internal wrench directions N0 (``closed_chain.
internal_torques``), each arm's elbow cosine and its grasp Jacobian rows
(for the rank check), and D, the derivative of all of them with respect to
z. The model is the numeric path's: Lagrangian arm dynamics equal to
pinocchio's rnea, the object's Newton-Euler wrench, the grasp matrix and the
rules' KKT systems (``load_distribution``); the tests hold the two to 1e-9
on every planar preset.

The function depends on the chain's structure only (joints per arm, grasp
types, whether the object turns, the rule): the physical numbers (link
lengths, masses, inertias, the base and tool placements, grasp offsets,
effort limits, gravity), the elbow branches and N0 are inputs. So the
compiled functions serve every system of that structure. There are two:
the values, and D (evaluated only where asked: it costs about 4x the
values). They are generated as C, compiled (gcc -O1, 1-4 s once) and
cached on disk under
``cache_dir()`` by a key of the structure, this module's source and
casadi's version: a changed module or casadi builds anew, a stale file is
never loaded. Without a C compiler ``compiled`` returns None (the numeric
path is used). Called with (len(z), N) inputs a function evaluates all N
samples at once. Angles are atan2's, in (-pi, pi]: ``closure.fit_ranges``
unwraps and shifts them into the joints' ranges, as the numeric IK does.
"""
from __future__ import annotations

import hashlib
import os
import pathlib
import shutil
import subprocess
import tempfile
import threading
import warnings

import casadi as ca
import numpy as np

from . import load_distribution as ld

_LOCK = threading.Lock()
_LOADED: dict[tuple, "ChainEvaluator"] = {}      # structure -> its loaded functions
_SOURCE = pathlib.Path(__file__).read_bytes()    # what the cache key's digest covers, with casadi's version
OUTPUTS = ("q", "qp", "qpp", "H", "G", "E", "elbow", "Jr", "D")
PAD = 16              # sample counts are padded to a multiple of this (few maps to build)
CHUNK = 128           # samples per call at most: more are evaluated in chunks (a map over N samples costs
                      # ~0.08 ms per sample to build, ten times its evaluation: at most CHUNK / PAD maps)


def _rot(a):
    return ca.vertcat(ca.horzcat(ca.cos(a), -ca.sin(a)), ca.horzcat(ca.sin(a), ca.cos(a)))


def _yaw(T: np.ndarray) -> float:
    return float(np.arctan2(T[1, 0], T[0, 0]))


# -- structure and numbers -----------------------------------------------------------
def structure(chain, rule: str) -> tuple:
    """What the function's expressions depend on: per arm (joints, grasp
    type), whether the object turns, the rule."""
    s = chain.system
    return (tuple((am.spec.n, g.type) for am, g in zip(chain.arms, s.grasps)), bool(s.object_rotates), rule)


def _arm_numbers(spec, grasp) -> list[float]:
    """base (x, y, yaw), per link (length, com x, com y, mass, izz), tool
    (x, y, yaw), effort limits, grasp offset (x, y, yaw)."""
    out = [spec.base[0, 3], spec.base[1, 3], _yaw(spec.base)]
    for link in spec.links:
        out += [link.length, link.com[0], link.com[1], link.mass, link.izz]
    out += [spec.tool[0, 3], spec.tool[1, 3], _yaw(spec.tool)]
    out += list(spec.limits("effort"))
    out += [grasp.pose[0, 3], grasp.pose[1, 3], _yaw(grasp.pose)]
    return out


def numbers(chain) -> np.ndarray:
    """The chain's physical numbers, in the order the function reads them:
    each arm's (``_arm_numbers``), the object's mass and izz, gravity (x, y),
    the min-norm rule's wrench weights."""
    s = chain.system
    out = []
    for am, g in zip(chain.arms, s.grasps):
        out += _arm_numbers(am.spec, g)
    out += [s.object.mass, s.object.inertia[2, 2], s.gravity[0], s.gravity[1]]
    out += list(ld.wrench_weights(chain, np.eye(4)[None]))
    return np.array(out, dtype=float)


def _arm_size(n: int) -> int:
    """How many numbers ``_arm_numbers`` gives an n-joint arm."""
    return 3 + 5 * n + 3 + n + 3


class _Reader:
    """Reads consecutive symbols of the numbers vector."""

    def __init__(self, p):
        self.p, self.i = p, 0

    def take(self, k: int = 1):
        v = self.p[self.i:self.i + k]
        self.i += k
        return v if k > 1 else v[0]


# -- the expressions --------------------------------------------------------------------
class _Arm:
    """One planar arm's symbolic kinematics and dynamics (world frame) from
    its numbers: tool pose (x, y, theta) and its Jacobian, drift J' q',
    mass matrix, bias (Coriolis and gravity) and gravity torques."""

    def __init__(self, n: int, rd: _Reader, gravity):
        self.n = n
        bx, by, byaw = rd.take(), rd.take(), rd.take()
        self.base = (bx, by, byaw)
        self.links = [tuple(rd.take() for _ in range(5)) for _ in range(n)]
        self.tool = (rd.take(), rd.take(), rd.take())
        self.limits = ca.vertcat(*[rd.take() for _ in range(n)])
        self.grasp = (rd.take(), rd.take(), rd.take())
        q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
        phi, p = byaw, ca.vertcat(bx, by)
        V, coms, angles = 0, [], []
        for i, (length, cx, cy, mass, izz) in enumerate(self.links):
            phi = phi + q[i]
            com = p + ca.mtimes(_rot(phi), ca.vertcat(cx, cy))
            coms.append(com)
            angles.append(phi)
            V = V - mass * (gravity[0] * com[0] + gravity[1] * com[1])
            p = p + length * ca.vertcat(ca.cos(phi), ca.sin(phi))
        tx, ty, tyaw = self.tool
        pose = ca.vertcat(p + ca.mtimes(_rot(phi), ca.vertcat(tx, ty)), phi + tyaw)
        M = ca.SX.zeros(n, n)
        for (_, _, _, mass, izz), com, om in zip(self.links, coms, angles):
            Jc, Jw = ca.jacobian(com, q), ca.jacobian(om, q)
            M = M + mass * ca.mtimes(Jc.T, Jc) + izz * ca.mtimes(Jw.T, Jw)
        Mqd = ca.mtimes(M, qd)
        g = ca.gradient(V, q)
        h = ca.mtimes(ca.jacobian(Mqd, q), qd) - ca.gradient(0.5 * ca.dot(qd, Mqd), q) + g
        J = ca.jacobian(pose, q)
        drift = ca.mtimes(ca.jacobian(ca.mtimes(J, qd), q), qd)
        self._q, self._qd = q, qd
        self._exprs = {"J": J, "drift": drift, "M": M, "h": h, "g": g}

    def at(self, name: str, q, qd=None):
        """Expression ``name`` (J, drift, M, h, g) at joints q (and rates qd)."""
        e = ca.substitute(self._exprs[name], self._q, q)
        return e if qd is None else ca.substitute(e, self._qd, qd)

    def ik(self, grasp_type: str, x, y, yaw, branch):
        """Joints putting the tool at world (x, y, yaw) (``closure.ik_arm``)
        and the elbow cosine (``ClosedChainProblem.elbow_cos``)."""
        bx, by, byaw = self.base
        dx, dy = x - bx, y - by
        px, py = ca.cos(byaw) * dx + ca.sin(byaw) * dy, -ca.sin(byaw) * dx + ca.cos(byaw) * dy
        tx, ty, tyaw = self.tool
        L = [link[0] for link in self.links]
        if grasp_type == "point" and self.n == 2:
            a2, delta = ca.sqrt((L[1] + tx) ** 2 + ty ** 2), ca.atan2(ty, L[1] + tx)
            q1, q2, elbow = _two_link(px, py, L[0], a2, delta, branch)
            return ca.vertcat(q1, q2), elbow
        if grasp_type == "rigid" and self.n == 3:
            phi3 = yaw - byaw - tyaw
            ox = L[2] + tx
            wx = px - (ca.cos(phi3) * ox - ca.sin(phi3) * ty)
            wy = py - (ca.sin(phi3) * ox + ca.cos(phi3) * ty)
            q1, q2, elbow = _two_link(wx, wy, L[0], L[1], 0.0, branch)
            return ca.vertcat(q1, q2, phi3 - q1 - q2), elbow
        raise ValueError(f"no closed-form IK for a planar {self.n}-joint arm with a {grasp_type} grasp")


def _two_link(px, py, a1, a2, delta, branch):
    """Planar 2-link IK (``closure._two_link``): q1, q2 and cos of the elbow."""
    c = (px * px + py * py - a1 * a1 - a2 * a2) / (2.0 * a1 * a2)
    th2 = branch * ca.acos(c)
    q1 = ca.atan2(py, px) - ca.atan2(a2 * ca.sin(th2), a1 + a2 * ca.cos(th2))
    return q1, th2 - delta, ca.cos(th2)


def _grasp_terms(arm: _Arm, grasp_type: str, k: int, c, cp, cpp, rotates: bool, branch) -> dict:
    """One arm holding the object moving along (c, c', c''): its joints and
    elbow cosine, rates q' and q'' (the grasp rows of its Jacobian Jr, k of
    them), normalised free-arm torques split into the parts that scale with
    1 / T^2 (tau_h) and that do not (tau_g, gravity), its block of A (the
    normalised Jr^T) and of the grasp matrix (world frame, about C)."""
    th = c[2] if rotates else 0.0
    w, wp = (cp[2], cpp[2]) if rotates else (0.0, 0.0)
    gx, gy, gyaw = arm.grasp
    r = ca.mtimes(_rot(th), ca.vertcat(gx, gy))                       # p_E - p_C, world
    q, elbow = arm.ik(grasp_type, c[0] + r[0], c[1] + r[1], th + gyaw, branch)
    perp = ca.vertcat(-r[1], r[0])
    VE = ca.vertcat(cp[:2] + w * perp, w)                              # tool twist (x, y, yaw rate)
    AE = ca.vertcat(cpp[:2] + wp * perp - w * w * r, wp)               # classical acceleration
    sel = [0, 1, 2][:k]
    Jr = arm.at("J", q)[sel, :]
    qp = ca.solve(Jr, VE[sel])
    qpp = ca.solve(Jr, AE[sel] - arm.at("drift", q, qp)[sel])
    g = arm.at("g", q)
    Ga = ca.SX.eye(3)
    Ga[2, 0], Ga[2, 1] = -r[1], r[0]
    return {"q": q, "qp": qp, "qpp": qpp, "elbow": elbow, "Jr": ca.vec(Jr),
            "tau_h": (ca.mtimes(arm.at("M", q), qpp) + arm.at("h", q, qp) - g) / arm.limits,
            "tau_g": g / arm.limits, "A": Jr.T / ca.repmat(arm.limits, 1, k), "G": Ga[:3 if rotates else 2, sel]}


def _distribute(rule: str, A, b, W, G_blocks, sizes, weights):
    """Normalised torques psi = A w + b (n_total, 2: the 1 / T^2 part and
    the rest) of the rule's wrenches w with G w = W (``load_distribution``)."""
    G = ca.horzcat(*G_blocks)
    if rule == "torque_optimal":                # min ||A w + b|| on G w = W: w = w_p + N z
        w_p, N = _particular_and_null(G_blocks, sizes, G.shape[0], W)
        AN = ca.mtimes(A, N)
        wrench = w_p + ca.mtimes(N, ca.solve(ca.mtimes(AN.T, AN), -ca.mtimes(AN.T, ca.mtimes(A, w_p) + b)))
    else:                                       # min_norm: w = Q^-1 G^T (G Q^-1 G^T)^-1 W
        Gi = G / ca.repmat(weights.T, G.shape[0], 1)
        wrench = ca.mtimes(Gi.T, ca.solve(ca.mtimes(Gi, G.T), W))
    return ca.mtimes(A, wrench) + b


def _internal_torques(A, G, weights, N0m):
    """E: the torques of N0's internal directions projected on null(G)
    (``load_distribution.internal_basis``), column-major."""
    Gi = G / ca.repmat(weights.T, G.shape[0], 1)
    Nk = N0m - ca.mtimes(Gi.T, ca.solve(ca.mtimes(Gi, G.T), ca.mtimes(G, N0m)))
    return ca.vec(ca.mtimes(A, Nk))


PARTS = ("values", "derivatives", "kinematic_values", "kinematic_derivatives")     # ``chain_function``'s


def chain_function(key: tuple, part: str = "values") -> ca.Function:
    """A per-sample function of a chain structure (``structure``): inputs
    z = (c, c', c''), branches (arms,), N0 (m x n_int, column-major), the
    chain's numbers (``numbers``); ``part`` (``PARTS``) "values": outputs
    ``OUTPUTS`` but D: q, q', q'', H, G (n_total,), E (n_total x n_int,
    column-major), elbow (arms,), Jr (each arm's grasp rows of its
    Jacobian, column-major); "derivatives": D = d(q', q'', H, G, E, elbow,
    q) / dz (about 4x the values' instructions: a shape's values are needed
    at every evaluation, its derivatives only where the search takes a
    gradient); "kinematic_values" and "kinematic_derivatives": the same
    without the torques (q, q', q'', elbow, Jr; D = d(q', q'', elbow, q) /
    dz), for a plan that limits no torque: seed_example3's functions have a
    quarter of the full ones' instructions (659 and 3027 against 2555 and
    13876)."""
    if part not in PARTS:
        raise ValueError(f"part {part!r}; accepted: {', '.join(PARTS)}")
    arms, rotates, rule = key
    if rule not in ld.LINEAR_RULES:
        raise ValueError(f"rule {rule!r} is not linear (use {' or '.join(ld.LINEAR_RULES)})")
    dim = 3 if rotates else 2
    z = ca.SX.sym("z", 3 * dim)
    c, cp, cpp = z[:dim], z[dim:2 * dim], z[2 * dim:]
    branches = ca.SX.sym("branch", len(arms))
    sizes = [3 if g == "rigid" else 2 for _, g in arms]
    m = sum(sizes)
    N0 = ca.SX.sym("N0", m * (m - dim))
    arm_count = sum(_arm_size(n) for n, _ in arms)
    p = ca.SX.sym("p", arm_count + 4 + m)                              # ``numbers``' layout
    mass, izz, gravity, weights = p[arm_count], p[arm_count + 1], p[arm_count + 2:arm_count + 4], p[arm_count + 4:]
    rd = _Reader(p)
    models = [_Arm(n, rd, gravity) for n, _ in arms]
    t = [_grasp_terms(arm, g, k, c, cp, cpp, rotates, branches[a])
         for a, ((_, g), arm, k) in enumerate(zip(arms, models, sizes))]
    cat = {name: ca.vertcat(*[x[name] for x in t]) for name in ("q", "qp", "qpp", "elbow", "Jr", "tau_h", "tau_g")}
    if part == "kinematic_values":
        out = [cat["q"], cat["qp"], cat["qpp"], cat["elbow"], cat["Jr"]]
    elif part == "kinematic_derivatives":
        out = [ca.jacobian(ca.vertcat(cat["qp"], cat["qpp"], cat["elbow"], cat["q"]), z)]
    else:
        A, G_blocks = ca.diagcat(*[x["A"] for x in t]), [x["G"] for x in t]              # (n_total, m), (r, m_a)
        wp = cpp[2] if rotates else 0.0
        W = ca.horzcat(ca.vertcat(mass * cpp[0], mass * cpp[1], *([izz * wp] if rotates else [])),
                       ca.vertcat(-mass * gravity[0], -mass * gravity[1], *([0.0] if rotates else [])))
        psi = _distribute(rule, A, ca.horzcat(cat["tau_h"], cat["tau_g"]), W, G_blocks, sizes, weights)
        E = _internal_torques(A, ca.horzcat(*G_blocks), weights, ca.reshape(N0, m, m - dim))
        if part == "values":
            out = [cat["q"], cat["qp"], cat["qpp"], psi[:, 0], psi[:, 1], E, cat["elbow"], cat["Jr"]]
        else:
            out = [ca.jacobian(ca.vertcat(cat["qp"], cat["qpp"], psi[:, 0], psi[:, 1], E, cat["elbow"], cat["q"]),
                               z)]
    out = [ca.densify(o) for o in out]            # dense: buffers hold every entry (``Evaluator``)
    names = {"values": list(OUTPUTS[:-1]), "kinematic_values": ["q", "qp", "qpp", "elbow", "Jr"]}.get(part, ["D"])
    return ca.Function(_name(key, part), [z, branches, N0, p], out, ["z", "branches", "N0", "p"], names)


class Evaluator:
    """A compiled per-sample function evaluated on N samples at once
    straight into numpy arrays (casadi's buffer interface: no conversion
    per call): ``run(*args)``, the first ``mapped`` arguments per sample.
    Samples are evaluated CHUNK at a time by maps over a multiple of PAD
    samples (the last chunk padded with its last sample): the same values
    as one call per sample. The maps' buffers are this evaluator's, shared
    by every caller of its structure: one call at a time (a lock)."""

    def __init__(self, f: ca.Function, mapped: int = 1):
        self.f, self.mapped = f, mapped             # the first ``mapped`` inputs are per sample
        self._maps: dict[int, tuple] = {}
        self._lock = threading.Lock()

    def _map(self, N: int):
        """The map over N samples and its buffers (built once per N: ~0.08 ms per sample)."""
        if N not in self._maps:
            fm = self.f.map(f"{self.f.name()}_{N}", "serial", N, list(range(self.mapped, self.f.n_in())), [])
            buf, run = fm.buffer()
            outs = [np.empty(fm.size_out(i)[::-1]) for i in range(fm.n_out())]
            for i, o in enumerate(outs):
                buf.set_res(i, memoryview(o))
            self._maps[N] = (buf, run, outs)
        return self._maps[N]

    def _chunk(self, per_sample: list[np.ndarray], fixed: list[np.ndarray]) -> list[np.ndarray]:
        """The outputs of at most CHUNK samples (per-sample inputs (N, ...)), sample-major (copies)."""
        N = len(per_sample[0])
        size = -(-N // PAD) * PAD
        buf, run, outs = self._map(size)
        alive = []                                          # alive until run(): the buffer reads them
        for i, x in enumerate(per_sample):
            if size > N:
                x = np.vstack([x, np.repeat(x[-1:], size - N, axis=0)])
            alive.append(np.ascontiguousarray(x, dtype=float))
            buf.set_arg(i, memoryview(alive[-1]))
        for i, a in enumerate(fixed, start=len(per_sample)):
            buf.set_arg(i, memoryview(a))
        run()
        return [o[:N * len(o) // size].copy() for o in outs]

    def run(self, *args) -> list[np.ndarray]:
        """The raw outputs (N, size) of N samples: the first ``mapped``
        arguments per sample (N, ...), the others the same for all."""
        per_sample, N = args[:self.mapped], len(args[0])
        if N == 0:
            return [np.empty((0, self.f.numel_out(i))) for i in range(self.f.n_out())]
        fixed = [np.ascontiguousarray(a, dtype=float) for a in args[self.mapped:]]
        with self._lock:
            parts = [self._chunk([x[i:i + CHUNK] for x in per_sample], fixed) for i in range(0, N, CHUNK)]
        return parts[0] if len(parts) == 1 else [np.concatenate(o) for o in zip(*parts)]


def per_sample_E(E: np.ndarray, n_total: int) -> np.ndarray:
    """A function's raw E (N, n_total * n_int, column-major) as (N, n_total, n_int)."""
    return E.reshape(len(E), -1, n_total).transpose(0, 2, 1)


def per_sample_D(D: np.ndarray, N: int, width: int) -> np.ndarray:
    """A function's raw D on N samples (each an outputs x width matrix,
    column-major) as (N, outputs, width)."""
    return D.reshape(N, width, -1).transpose(0, 2, 1)


class ChainEvaluator:
    """A planar chain structure's compiled functions (``chain_function``'s
    ``PARTS``, by part). ``__call__(z, branches, N0, p)`` with z (N, len(z))
    returns the ``OUTPUTS`` as (N, ...) arrays: q, q', q'', H, G (N,
    n_total), E (N, n_total, n_int), elbow (N, arms), Jr (N, per-arm r*n
    column-major), and None for D, which ``derivatives(z, branches, N0, p)``
    gives: (N, outputs, len(z)). ``kinematic``: without the torques (H, G
    and E None; D = d(q', q'', elbow, q) / dz): the kinematic parts."""

    def __init__(self, functions: dict[str, ca.Function]):
        self._run = {part: Evaluator(f) for part, f in functions.items()}

    def __call__(self, z: np.ndarray, branches: np.ndarray, N0: np.ndarray, p: np.ndarray, kinematic: bool = False):
        if kinematic:
            q, qp, qpp, elbow, Jr = self._run["kinematic_values"].run(z, branches, N0, p)
            return q, qp, qpp, None, None, None, elbow, Jr, None
        q, qp, qpp, H, G, E, elbow, Jr = self._run["values"].run(z, branches, N0, p)
        return q, qp, qpp, H, G, per_sample_E(E, q.shape[1]), elbow, Jr, None

    def derivatives(self, z: np.ndarray, branches: np.ndarray, N0: np.ndarray, p: np.ndarray,
                    kinematic: bool = False) -> np.ndarray:
        D = self._run["kinematic_derivatives" if kinematic else "derivatives"].run(z, branches, N0, p)[0]
        return per_sample_D(D, len(z), z.shape[1])


def _particular_and_null(blocks, sizes, dim, W):
    """A solution w_p (m, k) of G w = W and a basis N (m, m - dim) of
    null(G), from a grasp whose block G_s of G is square: every planar
    block is I + L with L nonzero only in its moment row, L^2 = 0, so
    G_s^-1 = 2 I - G_s exactly (no factorisation to lose digits in, as a
    symbolic QR of the KKT matrix does at ~1e-8)."""
    s = next(i for i, k in enumerate(sizes) if k == dim)
    inv = 2.0 * ca.SX.eye(dim) - blocks[s]
    parts_p, parts_n = [], []
    others = [i for i in range(len(blocks)) if i != s]
    cols = sum(sizes[i] for i in others)
    for i in range(len(blocks)):
        if i == s:
            parts_p.append(ca.mtimes(inv, W))
            parts_n.append(-ca.mtimes(inv, ca.horzcat(*[blocks[o] for o in others])))
        else:
            parts_p.append(ca.SX.zeros(sizes[i], W.shape[1]))
            before = sum(sizes[o] for o in others if o < i)
            parts_n.append(ca.horzcat(ca.SX.zeros(sizes[i], before), ca.SX.eye(sizes[i]),
                                      ca.SX.zeros(sizes[i], cols - before - sizes[i])))
    return ca.vertcat(*parts_p), ca.vertcat(*parts_n)


# -- compiled, cached -------------------------------------------------------------------
def _name(key: tuple, part: str = "values") -> str:
    return f"planar_{part}_" + _digest(key)[:16]


def _digest(key: tuple) -> str:
    return hashlib.sha256(repr((key, ca.__version__)).encode() + _SOURCE).hexdigest()


def cache_dir() -> pathlib.Path:
    """Where compiled functions are kept: $COOP_CACHE_DIR, else
    $XDG_CACHE_HOME/coop, else ~/.cache/coop."""
    if os.environ.get("COOP_CACHE_DIR"):
        return pathlib.Path(os.environ["COOP_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "coop"


def compiled(chain, rule: str) -> ChainEvaluator | None:
    """The chain's compiled functions (``chain_function``) as a
    ``ChainEvaluator``: built and compiled on first use (1-3 s), loaded from the
    cache after (under a millisecond). Where the cache directory cannot be
    written the function is built into a temporary directory for this
    process (and built again by the next). None where the chain is not
    planar with closed-form IK (2-joint arms with point grasps, 3-joint arms
    with rigid grasps) or the rule is not linear, and, with a warning,
    where no C compiler is found or compiling fails: the numeric path."""
    if not chain.system.planar or rule not in ld.LINEAR_RULES:
        return None
    key = structure(chain, rule)
    if any(not ((n == 2 and g == "point") or (n == 3 and g == "rigid")) for n, g in key[0]):
        return None
    with _LOCK:
        if key not in _LOADED:
            libs = {}
            for part in PARTS:
                name = _name(key, part)
                lib = _library(name, lambda: chain_function(key, part))
                if lib is None:
                    return None
                libs[part] = ca.external(name, str(lib))
            _LOADED[key] = ChainEvaluator(libs)
        return _LOADED[key]


def _library(name: str, build, fallback: str = "chains are evaluated numerically (slower)") -> pathlib.Path | None:
    """The compiled library ``name``: the cached file, or a new build of
    the function ``build()`` returns; None, warning that ``fallback`` is
    what happens instead, where it cannot be compiled."""
    lib = cache_dir() / f"{name}.so"
    if lib.is_file():
        return lib
    compiler = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if compiler is None:
        warnings.warn(f"coop: no C compiler (gcc or cc) found: {fallback}")
        return None
    f = build()
    try:
        _build(f, lib, compiler)
    except OSError:                                     # an unwritable cache: this process's own copy
        lib = pathlib.Path(tempfile.mkdtemp(prefix="coop_")) / lib.name
        _build(f, lib, compiler)
    except subprocess.CalledProcessError as e:
        warnings.warn(f"coop: compiling {name} failed ({e.stderr.decode(errors='replace')[:200]}): {fallback}")
        return None
    return lib


def _build(f: ca.Function, lib: pathlib.Path, compiler: str) -> None:
    """Generate f as C and compile it into lib (written whole, then renamed:
    a concurrent build or reader never sees half a file)."""
    lib.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        gen = ca.CodeGenerator(f"{f.name()}.c")
        gen.add(f)
        src = gen.generate(tmp + os.sep)
        part = os.path.join(tmp, lib.name)
        subprocess.run([compiler, "-shared", "-fPIC", "-O1", src, "-o", part, "-lm"], check=True, capture_output=True)
        os.replace(part, lib)
