"""What the planner plans: the closed chain's independent coordinates and
what a shape of them means for the joints.

The independent coordinates are the object's pose (method.md sec. 5;
``coop_dynamics.coordinates``): planar (x, y, yaw) in m and rad, world frame,
or (x, y) for a point-mass object (a sphere held at its centre, whose spin is
free); spatial (x, y, z, r) with r the rotation vector relative to the
start's orientation. A shape c(lambda) of them gives both arms' joints by IK
on every grid sample (closed forms with one elbow branch per planar arm;
for URDF arms Newton's method from a nearby shape's joints, else numeric IK
continuous along the path from the posture), their
lambda-derivatives by the grasp Jacobians, and with the closed-chain dynamics
the normalised torques psi = H / T^2 + G. Why the object pose and not one
arm's joints (the thesis's choice): it treats the arms alike, fixes the
object's path exactly, and the closure then holds to machine precision.

A problem also validates a request's endpoints (reach, joint limits, static
load) and proposes initial shapes. ``PlanningError`` carries a code named as
in ``coop_msgs/PlanError``.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from coop_dynamics.closed_chain import start_internal_directions, torque_split
from coop_dynamics import symbolic
from coop_dynamics.closure import MAX_STEP, IKError, fit_ranges, object_pose, solve_ik
from coop_dynamics.coordinates import Coordinates
from coop_dynamics.kinematics import SingularError, joint_rates, singular_samples
from coop_dynamics.model import ArmTerms, Chain, tool_pose
from coop_dynamics.ring import NearestRing


CLEARANCE_MARGIN = 0.05    # m: pairs farther apart than clearance + this do not shape a plan
CLEARANCE_PADDING = 1e-4   # m: the search keeps this much more (its grid's samples; the final grid checks between)
ENDPOINT_PATH_SAMPLES = 41  # samples of the straight path along which a goal's IK follows the start's (``endpoint_joints``)
PROBE_STEP = 1e-7          # a difference's step per coordinate, relative: times max(1, |the coordinate's values|)
STEP_FROM_START = 0.5      # rad: URDF arms' Newton joints this close to their start are the same branch
SOLVED_POOL = 1024         # URDF arms: samples solved before (object coordinates -> joints), Newton's other start
ROTATION_WEIGHT = 0.3      # m/rad: an object rotation's weight, against its position's, in "the nearest solved sample"


class PlanningError(ValueError):
    """A request or a shape that cannot be planned. ``code``: the name of a
    ``coop_msgs/PlanError`` constant (e.g. 'UNREACHABLE')."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code


class ShapeError(ValueError):
    """A shape that no transfer time can run: an arm cannot follow it (out of
    reach, beyond a joint range, singular) or the torques cannot fit."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


@dataclasses.dataclass
class JointSamples:
    """One shape on a lambda grid (N samples). Joint arrays are both arms'
    joints stacked (N, n_total), rad and rad per unit lambda (q', q'');
    H, G: normalised torque split (None in kinematic mode); X: object poses
    (N, 4, 4); c: object coordinates (N, d)."""
    lam: np.ndarray
    c: np.ndarray
    X: np.ndarray
    Q: np.ndarray
    Qp: np.ndarray
    Qpp: np.ndarray
    H: np.ndarray | None = None
    G: np.ndarray | None = None
    elbow: np.ndarray | None = None                  # (N, arms) cos of each arm's elbow angle
    E: np.ndarray | None = None                      # (N, n_total, n_int) psi per unit internal wrench
    coords: tuple | None = None                      # (c, c', c''), set by the search
    clearance: np.ndarray | None = None              # (N,) smallest signed distance of a checked pair, m
    pair: np.ndarray | None = None                   # (N,) its index (CollisionModel.pairs), -1: none near
    cache: dict = dataclasses.field(default_factory=dict)


class ClosedChainProblem:
    """The transfer of one object between two poses by a closed chain.

    chain: the built chain; start, goal: object poses (4x4, world frame);
    branches: elbow branch per planar arm; rule: a linear load-distribution
    rule (``coop_dynamics.load_distribution.LINEAR_RULES``). N0: the
    internal wrench directions at the start (``ld.internal_directions``).
    collision: the chain's ``coop_dynamics.collision.CollisionModel`` (None:
    no geometry); clearance: the least distance (m) every checked pair keeps;
    samples compute each sample's clearance exactly up to clearance + margin."""

    def __init__(self, chain: Chain, start: np.ndarray, goal: np.ndarray, branches: list[int],
                 rule: str = "torque_optimal", collision=None, clearance: float = 0.0, compiled=None):
        self.chain, self.branches, self.rule = chain, list(branches), rule
        self.compiled = compiled          # coop_dynamics.symbolic's function of the chain, or None (numeric)
        self.collision, self.clearance = collision, float(clearance)
        self.margin = CLEARANCE_MARGIN
        self.padding = CLEARANCE_PADDING       # m: what the search keeps beyond the clearance
        self.room = math.inf                   # m: the endpoints' closest pair beyond the clearance (check_endpoints)
        self._endpoint_joints: dict = {}       # "start" / "goal": each arm's joints there, or the IKError (``endpoint_joints``)
        system = chain.system
        self.rotates, self.planar = system.object_rotates, system.planar
        self.coordinates, self.start, self.goal = endpoint_coordinates(system.planar, self.rotates, start, goal)
        self.dim = len(self.start)
        arms = chain.arms
        self.joint_names = [j.name for am in arms for j in am.spec.joints]
        self.arm_slices, i = [], 0
        for am in arms:
            self.arm_slices.append(slice(i, i + am.n))
            i += am.n
        self._rank_blocks, k = [], 0              # per arm: (column, rows, free joints) in the compiled Jr
        for am, rows in zip(arms, chain.grasp_rows):
            n = int((~am.spec.held).sum())
            self._rank_blocks.append((k, len(rows), n))
            k += len(rows) * n
        self.lower_q = np.concatenate([am.spec.limits("lower") for am in arms])
        self.upper_q = np.concatenate([am.spec.limits("upper") for am in arms])
        self.qd_max = np.concatenate([am.spec.limits("velocity") for am in arms])
        self.qdd_max = np.concatenate([am.spec.limits("acceleration") for am in arms])
        self.lower, self.upper = self._knot_box()
        self.N0 = start_internal_directions(chain, np.asarray(start, float))
        self.n_internal = self.N0.shape[1]
        if compiled is not None and self.planar:
            self._inputs = (np.array(self.branches, float), self.N0.ravel(order="F"), symbolic.numbers(chain))
        elif compiled is not None:
            self._inputs = (self.coordinates.R0.ravel(order="F"), self.N0.ravel(order="F"))
        self._last = None       # URDF arms, compiled: the last shape's (lambda, joints), where Newton starts
        self._solved = None if self.planar else NearestRing(     # URDF arms: the samples solved (``_starts``)
            SOLVED_POOL, np.r_[np.ones(3), np.full(self.dim - 3, ROTATION_WEIGHT)], Q=(len(self.lower_q),))

    # -- coordinates -> joints ------------------------------------------------
    def poses(self, c: np.ndarray) -> np.ndarray:
        """Object poses (N, 4, 4) of coordinates (N, d)."""
        return self.coordinates.poses(c)

    def samples(self, lam, c, cp, cpp, dynamic: bool = True, near: JointSamples | None = None,
                internal: bool = False, clearance: bool = True, known: JointSamples | None = None) -> JointSamples:
        """Joints, their lambda-derivatives and (if ``dynamic``) the torque
        split of the object coordinates c, c', c'' (N, d) on grid lam; with
        ``internal`` also E, the torques of the internal wrench directions N0.
        ``clearance``: also each sample's clearance (where the problem has
        collision geometry). ``near``: samples of a nearby shape on the same grid (a derivative
        probe): its joints and arm geometry are reused when c is unchanged,
        else URDF arms take one Newton step from its joints. ``known``:
        samples of the same shape on a coarser grid (a refinement round):
        what depends on a sample alone is taken from it where it holds the
        sample (``_held``): the compiled function's values and the clearance
        (``measure_clearance``). Raises ShapeError."""
        if self.compiled is not None:
            return self._compiled_samples(lam, c, cp, cpp, dynamic, near, internal, clearance, known)
        X, Vp, Ap = self.coordinates.motion(c, cp, cpp)
        geometry = None
        try:
            if near is not None and np.array_equal(c, near.c):
                Qs, geometry = self.arm_joints(near.Q), near.cache["geometry"]
            else:
                Qs = solve_ik(self.chain, X, self.branches,
                              near=None if near is None else (self.arm_joints(near.Q), near.cache["geometry"]))
            Qp, Qpp, terms = joint_rates(self.chain, Qs, X, Vp, Ap, geometry=geometry)
        except IKError as e:
            raise ShapeError(e.kind, str(e)) from None
        except SingularError as e:
            raise ShapeError("singular", str(e)) from None
        out = JointSamples(lam, c, X, np.hstack(Qs), np.hstack(Qp), np.hstack(Qpp), elbow=self.elbow_cos(Qs))
        out.cache["geometry"] = terms
        if self.collision is not None and clearance:
            self._clearance(out, near, known)
        if dynamic:
            split = torque_split(self.chain, Qs, Qp, Qpp, terms, X, Vp, Ap, self.rule,
                                 self.N0 if internal else None)
            out.H, out.G = split[:2]
            out.E = split[2] if internal else None
        return out

    def _compiled_samples(self, lam, c, cp, cpp, dynamic, near, internal, clearance, known) -> JointSamples:
        """``samples`` by the compiled function: the same values (to rounding)
        and their exact derivatives in (c, c', c'') per sample (cache["D"],
        evaluated on first use: ``_derivatives``), from which
        ``probe_samples`` builds its probes. Where the function finds no
        joints (out of reach) the numeric IK says why."""
        z = np.hstack([c, cp, cpp])
        kinematic = self.planar and not dynamic          # the functions without the torques (planar chains)
        try:
            if self.planar:
                raw, new = self._evaluate(lam, z, known, kinematic)
                q = raw[0]
                if not np.isfinite(q).all():
                    solve_ik(self.chain, self.poses(c), self.branches)         # raises IKError: why
                    raise IKError(self.chain.arms[0].spec.name, None, "unreachable", "no joints for this pose")
                Qs = self.arm_joints(fit_ranges(self.chain.arms, q, lo=self.lower_q, hi=self.upper_q))
            else:
                raw, new = self._evaluate_spatial(lam, z, known)
                Qs = self.arm_joints(raw[0])
            q, qp, qpp, H, G, E, elbow, Jr, D = raw
            self._check_ranks(Jr, new)
        except IKError as e:
            raise ShapeError(e.kind, str(e)) from None
        except SingularError as e:
            raise ShapeError("singular", str(e)) from None
        X = self.poses(c)
        out = JointSamples(lam, c, X, np.hstack(Qs), qp, qpp, elbow=elbow if self.planar else None)
        if dynamic:
            out.H, out.G = H, G
            out.E = E if internal else None
        out.cache["D_inputs"] = (z,) if self.planar else (z, out.Q)        # D on first use (``_derivatives``)
        out.cache["kinematic"] = kinematic
        out.cache["HG"] = (out.H, out.G)        # unsqueezed: the search's squeeze replaces H and G, and the
                                                # probes start from these (the search squeezes them itself)
        out.cache["raw"] = (z, raw)             # per sample: what a refined grid's samples take (``_evaluate``)
        if self.collision is not None and clearance:
            self._clearance(out, near, known)
        return out

    def _check_ranks(self, Jr: np.ndarray, new: np.ndarray) -> None:
        """Each arm's grasp Jacobian (``Jr``, the compiled function's) at the
        samples ``new`` (the others passed where they were evaluated) has
        full rank (``check_rank``; raises SingularError naming the arm and
        the sample of this grid, the first arm first). Arms whose grasp
        Jacobians have one shape share one call (``singular_samples``)."""
        at = np.flatnonzero(new)
        if not at.size:
            return
        rows = Jr if len(at) == len(new) else Jr[at]
        blocks = [rows[:, k:k + r * n].reshape(len(at), n, r).transpose(0, 2, 1) for k, r, n in self._rank_blocks]
        if len({b.shape for b in blocks}) == 1:
            bad, rcond = singular_samples(np.concatenate(blocks))
            arm, sample = np.divmod(bad, len(at))
            found = [(sample[arm == a], rcond[arm == a]) for a in range(len(blocks))]
        else:
            found = [singular_samples(b) for b in blocks]
        for am, (bad, rc) in zip(self.chain.arms, found):
            if bad.size:
                raise SingularError(am.spec.name, int(at[bad[0]]), float(rc[0]))

    def _evaluate(self, lam, z, known: JointSamples | None, kinematic: bool) -> tuple[list[np.ndarray], np.ndarray]:
        """The compiled function's outputs on the samples z (N, 3 d) at
        lam (``kinematic``: without the torques, ``symbolic.ChainEvaluator``),
        and which samples it evaluated: at the samples that ``known`` holds
        with the same inputs its values (bitwise the same: the function maps
        each sample alone, ``symbolic.Evaluator``), at the others evaluated."""
        if known is None or "raw" not in known.cache or known.cache.get("kinematic") != kinematic:
            return list(self.compiled(z, *self._inputs, kinematic=kinematic)), np.ones(len(lam), bool)
        z0, raw0 = known.cache["raw"]
        old, k = _held(known.lam, z0, lam, z)
        if old.all():
            return [None if a is None else a[k] for a in raw0], ~old
        return _merged(raw0, k, old, self.compiled(z[~old], *self._inputs, kinematic=kinematic)), ~old

    def _evaluate_spatial(self, lam, z, known: JointSamples | None) -> tuple[list[np.ndarray], np.ndarray]:
        """``_evaluate`` for URDF arms, whose joints are the compiled
        function's input: at the samples ``known`` holds with the same z its
        joints and values, at the others the joints by ``_spatial_joints``
        (from known's joints there, else from the last shape's) and the
        function's values."""
        raw0 = known.cache.get("raw") if known is not None else None
        if raw0 is None:
            Q = self._spatial_joints(lam, z, self._last)
            self._last = (lam, Q)
            return list(self.compiled(z, Q, *self._inputs)), np.ones(len(lam), bool)
        z0, raw0 = raw0
        old, k = _held(known.lam, z0, lam, z)
        Q = np.empty((len(lam), raw0[0].shape[1]))
        Q[old] = raw0[0][k[old]]
        Q[~old] = self._spatial_joints(lam[~old], z[~old], (known.lam, raw0[0]), fixed=(lam[old], Q[old]))
        self._last = (lam, Q)
        return _merged(raw0, k, old, self.compiled(z[~old], Q[~old], *self._inputs)), ~old

    def _spatial_joints(self, lam, z, start, fixed=None) -> np.ndarray:
        """Both URDF arms' joints (N, n_total) holding the object at c (z's
        first d columns) on grid lam: Newton's method on all samples at once
        (``symbolic_spatial.Evaluator.newton``) from ``start``, a nearby
        shape's (lambda, joints) interpolated to lam, else from each
        sample's nearest solved sample (``_starts``), accepted where it
        converges within STEP_FROM_START rad of its start, inside the joint
        ranges and continuous (no joint moves more than
        ``closure.MAX_STEP`` between samples, counting the
        ``fixed`` (lambda, joints) of the same grid); else the numeric IK
        from the posture, continuous along the path (``solve_ik``: raises
        IKError where no joints hold the object)."""
        Q = None
        for guess in self._starts(lam, z[:, :self.dim], start):
            Q = self.compiled.newton(z, guess, self._inputs[0])
            if Q is not None and self._acceptable(lam, Q, guess, fixed):
                break
            Q = None
        if Q is None:
            Q = np.hstack(solve_ik(self.chain, self.poses(z[:, :self.dim]), self.branches))
        self._solved.add(z[:, :self.dim], Q=Q)
        return Q

    def _starts(self, lam, c, start):
        """Newton's starts for ``_spatial_joints``, in order (lazily): the
        nearby shape's joints, then each sample's nearest solved sample's
        (the object coordinates c compared; a new initial shape, a detour)."""
        if start is not None:
            lam0, Q0 = start
            yield np.stack([np.interp(lam, lam0, col) for col in Q0.T], axis=1)
        if len(self._solved):
            yield self._solved.rows["Q"][self._solved.nearest(c)]

    def _acceptable(self, lam, Q, guess, fixed) -> bool:
        """Newton's joints Q stay within STEP_FROM_START of the guess, inside
        every joint range (1e-9 rad) and continuous along lambda."""
        if not np.abs(Q - guess).max() <= STEP_FROM_START:
            return False
        if not ((Q >= self.lower_q - 1e-9) & (Q <= self.upper_q + 1e-9)).all():
            return False
        if fixed is not None and len(fixed[0]):
            order = np.argsort(np.concatenate([fixed[0], lam]), kind="stable")
            Q = np.vstack([fixed[1], Q])[order]
        return len(Q) < 2 or bool(np.abs(np.diff(Q, axis=0)).max() <= MAX_STEP)

    def _parts(self, base: JointSamples, a: np.ndarray) -> list[np.ndarray]:
        """The compiled derivatives' rows (``a``: (N, outputs, ...), their
        order) per field: q', q'', H, G, E, elbow, q (H, G and E empty
        where the kinematic functions evaluated the shape)."""
        n, n_arms = base.Q.shape[1], 0 if base.elbow is None else base.elbow.shape[1]
        t = 0 if base.cache.get("kinematic") else n
        cut = np.cumsum([0, n, n, t, t, t * self.n_internal, n_arms, n])
        return [a[:, cut[i]:cut[i + 1]] for i in range(7)]

    def derivatives(self, base: JointSamples) -> dict | None:
        """A compiled shape's exact derivatives per sample in its local
        variables z = (c, c', c'') (3 d; every sample depends only on its
        own): field name -> (N, columns, 3 d) for Qp, Qpp, H, G, elbow (H, G
        unsqueezed), E -> (N, n_total, n_int, 3 d); H, G and E None where the
        kinematic functions evaluated it. None for a shape the numeric path
        evaluated (no derivatives)."""
        D = self._derivatives(base)
        if D is None:
            return None
        N, n = len(base.lam), base.Q.shape[1]
        qp, qpp, H, G, E, elbow, _ = self._parts(base, D)
        if base.cache.get("kinematic"):
            return {"Qp": qp, "Qpp": qpp, "H": None, "G": None, "elbow": elbow, "E": None}
        return {"Qp": qp, "Qpp": qpp, "H": H, "G": G, "elbow": elbow,
                "E": E.reshape(N, self.n_internal, n, -1).transpose(0, 2, 1, 3)}

    def clearance_derivative(self, base: JointSamples) -> np.ndarray | None:
        """(N, 3 d): d clearance / d(local variables) per sample: the
        derivative of each sample's closest pair's distance as c moves the
        joints (the compiled derivatives of q) and the object (c' and c''
        move neither); 0 where no pair is within clearance + margin. Pairs
        apart: exactly, from their witness points
        (``CollisionModel.distance_derivatives``); pairs in penetration:
        differenced (EPA's normal need not be the depth's gradient: two
        crossing capsules' depth is constant, their normal in their plane).
        None for a shape without derivatives or with geometry the collision
        model cannot differentiate (the search then differences its probes)."""
        D = self._derivatives(base)
        if D is None or base.clearance is None:
            return None
        N, d = len(base.lam), self.dim
        dq = self._parts(base, D)[6][:, :, :d]                          # (N, n_total, d)
        inside = (base.pair >= 0) & (base.clearance <= 0)
        dd = self.collision.distance_derivatives(self.arm_joints(base.Q), base.X, np.where(inside, -1, base.pair),
                                                 self.arm_joints(dq), self.coordinates.twists(base.c))
        if dd is None:
            return None
        if inside.any():
            dd[inside] = self._differenced_clearance(base, np.flatnonzero(inside), dq)
        return np.hstack([dd, np.zeros((N, 2 * d))])

    def _differenced_clearance(self, base: JointSamples, rows: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """(len(rows), d): the closest pairs' distances at samples ``rows``
        differenced forward along each coordinate of c (the joints moved to
        first order, ``dq``; the object's pose exactly), all in one call."""
        d, n = self.dim, len(rows)
        h = probe_steps(base.c[rows])
        c = np.repeat(base.c[rows][None], d, axis=0) + np.eye(d)[:, None, :] * h[:, None, None]   # (d, n, d)
        Q = base.Q[rows][None] + np.moveaxis(dq[rows], 2, 0) * h[:, None, None]
        moved = self.collision.pair_distances(self.arm_joints(Q.reshape(d * n, -1)), self.poses(c.reshape(d * n, d)),
                                              np.tile(base.pair[rows], d), np.tile(base.clearance[rows], d))
        return ((moved.reshape(d, n) - base.clearance[rows]) / h[:, None]).T

    def _derivatives(self, base: JointSamples) -> np.ndarray | None:
        """A compiled shape's D (N, outputs, 3 d), evaluated on first use;
        None for a shape the numeric path evaluated."""
        if "D" not in base.cache and "D_inputs" in base.cache:
            extra = {"kinematic": True} if base.cache.get("kinematic") else {}
            base.cache["D"] = self.compiled.derivatives(*base.cache.pop("D_inputs"), *self._inputs, **extra)
        return base.cache.get("D")

    def _linear_probes(self, base: JointSamples, probes: list, dynamic: bool, internal: bool) -> list[JointSamples]:
        """Probes of a compiled shape, to first order from its exact
        derivatives (each probe moves one column of c, c' or c'')."""
        D = self._derivatives(base)
        n, N = base.Q.shape[1], len(base.lam)
        base_z = np.hstack(base.coords)
        out, moving = [], []                  # moving: the probes that move the object (their clearance moves)
        X = self._probe_poses(base, probes)
        for i, pr in enumerate(probes):
            dz = np.hstack(pr) - base_z
            part = self._parts(base, np.einsum("nok,nk->no", D, dz))
            c, same_c = pr[0], i not in X
            elbow = None if base.elbow is None else base.elbow + part[5]
            moved = JointSamples(base.lam, c, X.get(i, base.X), base.Q + part[6],
                                 base.Qp + part[0], base.Qpp + part[1], elbow=elbow)
            H, G = base.cache["HG"]
            if dynamic and H is not None:
                moved.H, moved.G = H + part[2], G + part[3]
                if internal and base.E is not None:
                    moved.E = base.E + part[4].reshape(N, self.n_internal, n).transpose(0, 2, 1)
            if base.clearance is not None:
                moved.clearance, moved.pair = base.clearance, base.pair
                if not same_c:
                    moving.append(moved)
            out.append(moved)
        self._probe_clearances(base, moving)
        return out

    def _probe_poses(self, base: JointSamples, probes: list) -> dict[int, np.ndarray]:
        """The object poses (N, 4, 4) of the probes that move c, by their
        index in ``probes``: one call for all of them."""
        moved = [i for i, pr in enumerate(probes) if not np.array_equal(pr[0], base.c)]
        if not moved:
            return {}
        X = self.poses(np.concatenate([probes[i][0] for i in moved]))
        return dict(zip(moved, np.split(X, len(moved))))

    def _probe_clearances(self, base: JointSamples, probes: list[JointSamples]) -> None:
        """The clearance of probes that move the object (in place): base's
        closest pair per sample measured at each (``_clearance``), all
        probes in one call."""
        if not probes:
            return
        N = len(base.lam)
        Q, X = np.vstack([m.Q for m in probes]), np.concatenate([m.X for m in probes])
        d = self.collision.pair_distances(self.arm_joints(Q), X, np.tile(base.pair, len(probes)),
                                          np.tile(base.clearance, len(probes)))
        for i, m in enumerate(probes):
            m.clearance = d[i * N:(i + 1) * N]

    def _clearance(self, s: JointSamples, near, known) -> None:
        """s's clearance and closest pair (in place): a shape's own exactly (up
        to clearance + margin), taken from ``known`` where it holds them
        (``measure_clearance``); a probe of a nearby shape (``near``) reuses
        its value where c is unchanged, else measures near's closest pair
        only (the min over pairs moves with its argmin)."""
        if known is not None or near is None or near.clearance is None:
            self.measure_clearance(s, known)
        elif np.array_equal(s.c, near.c):
            s.clearance, s.pair = near.clearance, near.pair
        else:
            s.clearance = self.collision.pair_distances(self.arm_joints(s.Q), s.X, near.pair, near.clearance)
            s.pair = near.pair

    def measure_clearance(self, s: JointSamples, known: JointSamples | None = None) -> JointSamples:
        """s with each sample's clearance and closest pair (in place, like
        ``samples``): taken from ``known`` (samples of the same shape, with
        their clearance) at the lambdas it holds, measured at the others (a
        sample's clearance depends on its joints and object pose alone: a
        refined grid measures only its new samples). The same values as
        measuring every sample: bitwise for planar arms, to the numeric IK's
        tolerance for URDF arms (their joints at a lambda depend on the
        Newton iteration's start, the samples before it: 1e-12 rad)."""
        up_to = self.target + self.margin
        if known is None or known.clearance is None:
            s.clearance, s.pair = self.collision.clearance(self.arm_joints(s.Q), s.X, up_to)
            return s
        value, pair = np.empty(len(s.lam)), np.full(len(s.lam), -1)
        old, k = _held(known.lam, known.X, s.lam, s.X)
        value[old], pair[old] = known.clearance[k[old]], known.pair[k[old]]
        if not old.all():
            new = ~old
            value[new], pair[new] = self.collision.clearance([Q[new] for Q in self.arm_joints(s.Q)], s.X[new], up_to)
        s.clearance, s.pair = value, pair
        return s

    def probe_samples(self, base: JointSamples, probes: list, dynamic: bool = True,
                      internal: bool = False) -> list[JointSamples]:
        """``samples`` of several probes of one shape in one stacked call
        (the per-sample work is the same, the per-call overhead is paid
        once): probes are (c, c', c'') on base's grid, all moving c or none
        of them (then base's joints and geometry are reused). Raises
        ShapeError if any probe fails. Compiled shapes: to first order from
        their exact derivatives (no new evaluation)."""
        if "D" in base.cache or "D_inputs" in base.cache:                # compiled
            return self._linear_probes(base, probes, dynamic, internal)
        P, N = len(probes), len(base.lam)
        coords = [np.concatenate([pr[i] for pr in probes]) for i in range(3)]
        near = JointSamples(np.tile(base.lam, P), *(np.tile(a, (P,) + (1,) * (a.ndim - 1))
                                                    for a in (base.c, base.X, base.Q, base.Qp, base.Qpp)))
        if base.clearance is not None:
            near.clearance, near.pair = np.tile(base.clearance, P), np.tile(base.pair, P)
        near.cache["geometry"] = [ArmTerms(np.tile(t.pose, (P, 1, 1)), np.tile(t.J, (P, 1, 1)), None, None, None)
                                  for t in base.cache["geometry"]]
        out = self.samples(near.lam, *coords, dynamic=dynamic, near=near, internal=internal)
        return [_rows(out, slice(i * N, (i + 1) * N)) for i in range(P)]

    def elbow_cos(self, Qs: list[np.ndarray]) -> np.ndarray:
        """cos of each planar arm's elbow angle (N, arms): +-1 where an arm is
        stretched or folded (the edge of its workspace, a singularity); None
        for spatial systems."""
        if not self.planar:
            return None              # URDF arms: singularities show as rank loss and joint rates
        out = []
        for am, Q in zip(self.chain.arms, Qs):
            th = Q[:, 1]
            if am.spec.n == 2:
                tool = am.spec.tool
                th = th + math.atan2(tool[1, 3], am.spec.links[1].length + tool[0, 3])
            out.append(np.cos(th))
        return np.stack(out, axis=1)

    # -- knot bounds and initial shapes ---------------------------------------
    def _knot_box(self):
        """Knot values are bounded by the workspace: the box around both
        bases that each arm's reach (plus its grasp offset) allows, and a
        rotation within half a turn of the start and goal (planar yaw; each
        rotation-vector component, spatial)."""
        n = 2 if self.planar else 3
        lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        for am, g in zip(self.chain.arms, self.chain.system.grasps):
            reach = am.reach + float(np.linalg.norm(g.pose[:n, 3]))
            base = am.spec.base[:n, 3]
            lo, hi = np.maximum(lo, base - reach), np.minimum(hi, base + reach)
        if self.rotates:
            a, b = np.minimum(self.start[n:], self.goal[n:]), np.maximum(self.start[n:], self.goal[n:])
            lo, hi = np.append(lo, a - math.pi / 2), np.append(hi, b + math.pi / 2)
        return lo, hi

    def straight(self, K: int, fractions: np.ndarray | None = None) -> np.ndarray:
        """Knot values (K, d) on the straight line from start to goal, at the
        path fractions ``fractions`` (K,) (evenly spaced by default)."""
        s = _fractions(K, fractions)[:, None]
        return self.start + s * (self.goal - self.start)

    def joint_interpolations(self, K: int, fractions: np.ndarray | None = None) -> list[np.ndarray]:
        """Knot values (K, d) of the object path that each arm's straight
        joint-space interpolation between its start and goal joints gives
        (the thesis's own construction, 5.2), where that path exists, at the
        interpolation's fractions ``fractions`` (K,) (evenly spaced by
        default)."""
        ends = [self.endpoint_joints(label) for label in ("start", "goal")]
        s = _fractions(K, fractions)
        out = []
        for a, am in enumerate(self.chain.arms):
            if not self.planar and self.rotates and self.chain.system.grasps[a].type != "rigid":
                continue                      # a point grasp's joints do not fix the rotation
            q0, q1 = ends[0][a][0], ends[1][a][0]
            knots = []
            for sk in s:
                yaw = self.start[2] + sk * (self.goal[2] - self.start[2]) if self.rotates and self.planar else None
                X = object_pose(self.chain, a, tool_pose(am, q0 + sk * (q1 - q0)), yaw)
                if not self.planar and not self.rotates:
                    X[:3, :3] = self.coordinates.R0
                knots.append(self.coordinates.of(X))
            out.append(np.array(knots))
        return out

    def endpoint_joints(self, label: str) -> list[np.ndarray]:
        """Each arm's joints (1, n_a) at the "start" or "goal" pose
        (``solve_ik`` on the problem's branches; raises its IKError), solved
        once per problem: the endpoint checks and every start timing's joint
        interpolations ask for them (on the UR5 pair, 2.7 ms a solve). A
        URDF arm's numeric IK starts from its posture; where that fails at
        the goal, the goal's joints are followed from the start's along the
        straight path (``ENDPOINT_PATH_SAMPLES``), as a shape's samples
        reach them: ur5_box_lift_turn's goal moved 12 mm was out of reach
        from the right arm's posture (residual 0.15), in reach from the
        start's joints and from the preset goal's."""
        if label not in self._endpoint_joints:
            pose = self.start if label == "start" else self.goal
            try:
                self._endpoint_joints[label] = solve_ik(self.chain, self.poses(np.array([pose])), self.branches)
            except IKError as err:
                self._endpoint_joints[label] = self._followed_goal(err) if label == "goal" else err
        got = self._endpoint_joints[label]
        if isinstance(got, IKError):
            raise got
        return got

    def _followed_goal(self, err: IKError):
        """The goal's joints at the end of the straight path's IK from the
        start (``endpoint_joints``), or err where that fails too; the path's
        samples join the solved ones, from which the compiled samples'
        Newton iterations start (the goal's endpoint checks among them)."""
        c = self.start + np.linspace(0.0, 1.0, ENDPOINT_PATH_SAMPLES)[:, None] * (self.goal - self.start)
        try:
            Qs = solve_ik(self.chain, self.poses(c), self.branches)
        except IKError:
            return err
        if self._solved is not None:               # the compiled samples' Newton starts there (``_starts``)
            self._solved.add(c, Q=np.hstack(Qs))
        return [Q[-1:] for Q in Qs]

    # -- endpoint checks ------------------------------------------------------
    def check_endpoints(self, dynamic: bool) -> None:
        """Raise PlanningError when the start or goal is out of reach, beyond
        a joint range, or (dynamic) needs more than the torque limits to hold
        still, or when start equals goal; keep how far beyond the clearance
        their closest pair is (``room``: the search's target stays within)."""
        if np.allclose(self.start, self.goal, rtol=0.0, atol=1e-9):
            raise PlanningError("START_EQUALS_GOAL",
                                "start and goal are the same pose (to 1e-9 m / rad): nothing to plan")
        self.room = math.inf
        for label, e in (("start", self.start), ("goal", self.goal)):
            c = np.array([e])
            try:
                Qs = self.endpoint_joints(label)
            except IKError as err:
                code = "JOINT_LIMIT" if err.kind == "joint_limit" else "UNREACHABLE"
                raise PlanningError(code, f"{label} pose {_fmt(e)}: {err}") from None
            if self.collision is not None:
                d, pair = self.collision.clearance(Qs, self.poses(c), self.clearance + self.margin)
                if d[0] < self.clearance:
                    raise PlanningError("IN_COLLISION", f"{label} pose {_fmt(e)}: {self.gap(int(pair[0]), d[0])}")
                self.room = min(self.room, float(d[0]) - self.clearance)
            if dynamic:
                zero = np.zeros((1, self.dim))
                try:
                    s = self.samples(np.zeros(1), c, zero, zero, dynamic=True)
                except ShapeError as err:
                    raise PlanningError("UNREACHABLE", f"{label} pose {_fmt(e)}: {err}") from None
                j = int(np.argmax(np.abs(s.G[0])))
                if abs(s.G[0, j]) > 1.0:
                    lim = np.concatenate([am.spec.limits("effort") for am in self.chain.arms])
                    raise PlanningError(
                        "STATIC_OVERLOAD",
                        f"{label} pose {_fmt(e)}: holding the object still needs "
                        f"{abs(s.G[0, j]) * lim[j]:.2f} N.m at joint {self.joint_names[j]} "
                        f"(limit {lim[j]:.2f} N.m, rule {self.rule})")

    @property
    def target(self) -> float:
        """m: the distance the search keeps between checked pairs: the
        clearance plus the padding, at most what the start and goal poses
        keep themselves (a wider target no shape could meet at its ends)."""
        return self.clearance + min(self.padding, self.room)

    def detours(self, K: int, amplitudes=(0.15, 0.3), profile: str = "sine") -> list[np.ndarray]:
        """Knot values (K, d) of the straight path bowed along each translation
        axis, both ways, by each amplitude times the shorter arm's reach (m)
        at its middle, in a ``DETOUR_PROFILES`` profile over lambda: "sine",
        a half sine; "plateau", the half sine scaled to reach the full
        amplitude by a quarter of the path and held to three quarters (a
        carry that rises sooner and stays up)."""
        reach = min(am.reach for am in self.chain.arms)
        s = np.linspace(0.0, 1.0, K + 2)[1:-1, None]
        bump = DETOUR_PROFILES[profile](s)
        out = []
        for axis in range(2 if self.planar else 3):
            for a in amplitudes:
                for sign in (1.0, -1.0):
                    knots = self.straight(K)
                    knots[:, axis:axis + 1] += sign * a * reach * bump
                    out.append(knots)
        return out

    def gap(self, pair: int, distance: float) -> str:
        """'<a> and <b> are 0.0123 m apart (clearance 0.0200 m)' for a
        pair that comes closer than the clearance."""
        a, b = self.collision.pair_names(pair)
        how = f"are {distance:.4f} m apart" if distance >= 0 else f"overlap by {-distance:.4f} m"
        return f"{a} and {b} {how}; the clearance asked is {self.clearance:.4f} m"

    def arm_joints(self, Q: np.ndarray) -> list[np.ndarray]:
        """Split stacked joint columns (N, n_total) per arm."""
        return [Q[:, s] for s in self.arm_slices]


# The detours' bow profiles over the path fraction s (``ClosedChainProblem.detours``), which the search
# tries in this order while no shape holds the clearance (``Search.run``): the half sine, then the
# plateau. ur5_over_barrier with its goal moved 3 cm up and aside (two of three seeded directions):
# every sine detour came 2.6-10.9 mm short of the clearance or failed the IK, the nearest miss polished
# to a local optimum the final grid put at 7.5-8.0 s; the plateau's 0.15 lift cleared, and those goals
# planned 0.99 and 1.04 s. Offered together with the sine ones, the plateaus ranked first on the
# preset's own goal too and led it to 1.83 s instead of 1.03 s: a later tier, not more shapes.
DETOUR_PROFILES = {
    "sine": lambda s: np.sin(np.pi * s),
    "plateau": lambda s: np.minimum(1.0, np.sin(np.pi * s) / np.sin(np.pi / 4)),
}


def probe_steps(values: np.ndarray) -> np.ndarray:
    """(d,): the differencing step of each column of values (N, d): PROBE_STEP x max(1, |column|)."""
    return PROBE_STEP * np.maximum(1.0, np.abs(values).max(axis=0))


def endpoint_coordinates(planar: bool, rotates: bool, start: np.ndarray, goal: np.ndarray):
    """The chart of a transfer from pose start to pose goal (4x4, world
    frame; spatial rotations relative to the start's orientation) and both
    endpoints' coordinates (d,) in it; a planar yaw turns the short way."""
    coordinates = Coordinates(planar, rotates, np.asarray(start)[:3, :3])
    a, b = coordinates.of(start), coordinates.of(goal)
    if rotates and planar:
        d = b[2] - a[2]
        b[2] = a[2] + math.atan2(math.sin(d), math.cos(d))
    return coordinates, a, b


def _held(lam0: np.ndarray, x0: np.ndarray, lam: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which samples (lam, x) a sorted grid lam0 with per-sample inputs x0
    already holds: (mask (N,), their rows in lam0), matched by lambda and
    by bitwise equal inputs (the same shape there)."""
    k = np.minimum(np.searchsorted(lam0, lam), len(lam0) - 1)
    same = (lam0[k] == lam) & (x0[k] == x).reshape(len(lam), -1).all(axis=1)
    return same, k


def _merged(raw0: list, k: np.ndarray, old: np.ndarray, fresh: list) -> list:
    """Outputs on a grid from a coarser grid's (``raw0``, rows k where
    ``old``) and fresh ones at the other samples; None stays None."""
    out = []
    for a, b in zip(raw0, fresh):
        if a is None:
            out.append(None)
            continue
        m = np.empty((len(old),) + a.shape[1:])
        m[old], m[~old] = a[k[old]], b
        out.append(m)
    return out


def _rows(s: JointSamples, rows: slice) -> JointSamples:
    """The samples ``rows`` of s (views; a fresh cache)."""
    def cut(a):
        return None if a is None else a[rows]
    return JointSamples(s.lam[rows], s.c[rows], s.X[rows], s.Q[rows], s.Qp[rows], s.Qpp[rows],
                        cut(s.H), cut(s.G), cut(s.elbow), cut(s.E), clearance=cut(s.clearance), pair=cut(s.pair))


def _fmt(c) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in c) + ")"


def _fractions(K: int, fractions: np.ndarray | None) -> np.ndarray:
    """The K path fractions of an initial shape's knots: ``fractions``, or evenly spaced (the thesis's)."""
    return np.linspace(0.0, 1.0, K + 2)[1:-1] if fractions is None else np.asarray(fractions, float)
