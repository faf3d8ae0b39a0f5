"""The signed distances of a planar chain's swept-sphere pairs as one
compiled function per sample.

Where every checked pair of a collision model is of swept spheres
(``swept_spheres``) and every arm is planar, a sample's distances follow
from its joints and object pose alone: the arms' joint frames (the base
turned by the cumulative joint angles and moved along the links, as
``collision.planar_joint_poses``), each body's segment carried by its
frame, and the closed forms (``swept_spheres.signed_distance``, whose
numpy evaluation the tests hold against brute force). One casadi function
gives, per sample
x = (all arms' joints q (rad), the object pose's rotation (row-major) and
origin (m), world frame), every pair's signed distance d (m) and its
closest points' parameters s, t (and where a cylinder is in penetration,
how far the other body stays inside its caps: ``swept_spheres.margin``); a
second gives d's Jacobian in x. A
clearance call is then one call of compiled code over every sample and
pair, not a few hundred numpy operations on small arrays.

The functions depend on the model's structure only (each arm's joints,
which frame carries each body, the pairs): the bases, link lengths, the
bodies' segments and radii and the fixed bodies' places are inputs, so a
study that moves an obstacle keeps them. Compiled and cached like the
chain's (``symbolic._library``: gcc -O1, about a second once, keyed by the
structure, these modules' sources and casadi's version); None where no C
compiler is found (coal measures, ``collision``'s pruned path).
"""
from __future__ import annotations

import hashlib
import pathlib
import threading

import casadi as ca
import numpy as np

from . import collision, swept_spheres, symbolic

_LOCK = threading.Lock()
_LOADED: dict[tuple, "CompiledClearance"] = {}
_SOURCE = pathlib.Path(__file__).read_bytes() + pathlib.Path(swept_spheres.__file__).read_bytes()
PARTS = ("values", "jacobian")


def structure(model) -> tuple:
    """What the expressions depend on: joints per arm, each body's carrier
    (arm, ``collision.OBJECT`` or ``collision.FIXED``), joint and whether
    it is a cylinder, the checked pairs."""
    return (tuple(am.n for am in model.chain.arms),
            tuple((b.arm, b.joint, bool(c)) for b, c in zip(model.bodies, capped(model))),
            tuple(map(tuple, model.pairs.tolist())))


def swept_bodies(model) -> list[swept_spheres.Swept] | None:
    """Every body of a collision model as a swept segment (bodies in no
    checked pair: a point of radius 0), or None where a checked pair has
    a body of another shape."""
    shapes = [swept_spheres.swept(b.geometry) for b in model.bodies]
    if not len(model.pairs) or any(shapes[b] is None for b in np.unique(model.pairs).tolist()):
        return None
    return [sh or swept_spheres.Swept(0.0, 0.0, False) for sh in shapes]


def capped(model) -> np.ndarray:
    """(B,) whether each body's segment ends in flat caps (a cylinder)."""
    return np.array([sh.capped for sh in swept_bodies(model)], bool)


def numbers(model) -> np.ndarray:
    """The inputs the structure leaves: per arm its base's rotation
    (row-major) and origin and the length before each joint (0 before the
    first), per body its segment's ends in its carrier's frame and its
    radius (a fixed body's in the world)."""
    shapes = swept_bodies(model)
    out = []
    for am in model.chain.arms:
        lengths = [0.0] + [link.length for link in am.spec.links[:-1]]
        out += list(am.spec.base[:3, :3].ravel()) + list(am.spec.base[:3, 3]) + lengths
    for body, sh in zip(model.bodies, shapes):
        M = body.placement
        h = M[:3, 2] * sh.half
        out += list(M[:3, 3] - h) + list(M[:3, 3] + h) + [sh.radius]
    return np.array(out, float)


def _frames(n: int, base_R, base_t, lengths, q) -> list[tuple]:
    """A planar arm's joint frames (R, t) as expressions, joints 1..n
    (``collision.planar_joint_poses``)."""
    out, th, x, y, prev = [], 0.0, 0.0, 0.0, 0.0
    for j in range(n):
        x, y = x + lengths[j] * ca.cos(prev), y + lengths[j] * ca.sin(prev)
        th = th + q[j]
        c, s = ca.cos(th), ca.sin(th)
        R = ca.horzcat(c * base_R[:, 0] + s * base_R[:, 1], c * base_R[:, 1] - s * base_R[:, 0], base_R[:, 2])
        out.append((R, base_t + x * base_R[:, 0] + y * base_R[:, 1]))
        prev = th
    return out


def clearance_functions(key: tuple) -> tuple[ca.Function, ca.Function]:
    """(values, jacobian): x, p -> (d, s, t, m) per pair (m: ``_margin``),
    and x, p -> (dd/dx (P, len(x)), s, t)."""
    arms, bodies, pairs = key
    n_total = sum(arms)
    x = ca.SX.sym("x", n_total + 12)
    p = ca.SX.sym("p", sum(12 + n for n in arms) + 7 * len(bodies))
    take = symbolic._Reader(p).take
    frames, at = [], 0
    for n in arms:
        base_R = ca.reshape(take(9), 3, 3).T                 # row-major in p
        base_t, lengths = take(3), take(n)
        frames.append([None] + _frames(n, base_R, base_t, lengths, x[at:at + n]))
        at += n
    X_R, X_t = ca.reshape(x[n_total:n_total + 9], 3, 3).T, x[n_total + 9:]
    ends = []
    for owner, joint, _ in bodies:
        a, b, r = take(3), take(3), take(1)
        if owner >= 0:
            R, t = frames[owner][joint]
        elif owner == collision.OBJECT:
            R, t = X_R, X_t
        else:
            R, t = ca.SX.eye(3), ca.SX.zeros(3)
        ends.append((ca.mtimes(R, a) + t, ca.mtimes(R, b) + t, r))
    d, s, t, m = [], [], [], []
    for i, k in pairs:
        di, si, ti, _ = swept_spheres.signed_distance(*ends[i], *ends[k], ops=swept_spheres.Casadi)
        d.append(di), s.append(si), t.append(ti), m.append(_margin(bodies, ends, i, k))
    d, s, t, m = (ca.densify(ca.vertcat(*v)) for v in (d, s, t, m))      # dense: the buffers hold every entry
    name = _name(key)
    return (ca.Function(name + "_values", [x, p], [d, s, t, m], ["x", "p"], ["d", "s", "t", "m"]),
            ca.Function(name + "_jacobian", [x, p], [ca.densify(ca.jacobian(d, x)), s, t], ["x", "p"],
                        ["J", "s", "t"]))


def _margin(bodies, ends, i: int, k: int):
    """Pair (i, k)'s ``swept_spheres.margin``: the other body's inside the
    cylinder's caps where one of them is a cylinder; -1 where both are (coal
    measures their depth), 0 where neither is (not read)."""
    ci, ck = bodies[i][2], bodies[k][2]
    if ci and ck:
        return ca.SX(-1.0)
    if not (ci or ck):
        return ca.SX(0.0)
    cyl, other = (i, k) if ci else (k, i)
    return swept_spheres.margin(ends[cyl][0], ends[cyl][1], ends[other][0], ends[other][1], ends[other][2],
                                ops=swept_spheres.Casadi)


class CompiledClearance:
    """A model structure's compiled functions: ``values(x, p)`` -> d, s, t,
    m (N, P; m: ``_margin``) and ``jacobian(x, p)`` -> dd/dx (N, P, len(x)),
    s, t for per-sample inputs x (N, len(x)) (``inputs``)."""

    def __init__(self, values: ca.Function, jacobian: ca.Function):
        self._values, self._jacobian = symbolic.Evaluator(values), symbolic.Evaluator(jacobian)

    def values(self, x: np.ndarray, p: np.ndarray) -> list[np.ndarray]:
        return self._values.run(x, p)

    def jacobian(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        J, s, t = self._jacobian.run(x, p)
        return symbolic.per_sample_D(J, len(x), x.shape[1]), s, t


def inputs(Qs: list[np.ndarray], X: np.ndarray) -> np.ndarray:
    """The functions' per-sample inputs (N, n_total + 12): all arms' joints
    (per arm (N, n_a), rad), the object poses' rotations (row-major) and
    origins (X (N, 4, 4))."""
    return np.hstack(list(Qs) + [X[:, :3, :3].reshape(len(X), 9), X[:, :3, 3]])


def compiled(model) -> CompiledClearance | None:
    """The model's compiled clearance functions, or None where a pair is
    not of swept spheres, an arm is not planar, or no C compiler is found."""
    if any(am.spec.urdf is not None for am in model.chain.arms) or swept_bodies(model) is None:
        return None
    key = structure(model)
    with _LOCK:
        if key not in _LOADED:
            built, functions = {}, []
            for part in PARTS:
                name = f"{_name(key)}_{part}"
                lib = symbolic._library(name, lambda: _part(key, part, built),
                                        "clearances are measured by coal (slower)")
                if lib is None:
                    return None
                functions.append(ca.external(name, str(lib)))
            _LOADED[key] = CompiledClearance(*functions)
        return _LOADED[key]


def _part(key: tuple, part: str, built: dict) -> ca.Function:
    """One of ``clearance_functions``' two (both built once)."""
    if not built:
        built["values"], built["jacobian"] = clearance_functions(key)
    return built[part]


def _name(key: tuple) -> str:
    return "swept_" + hashlib.sha256(repr((key, ca.__version__)).encode() + _SOURCE).hexdigest()[:16]
