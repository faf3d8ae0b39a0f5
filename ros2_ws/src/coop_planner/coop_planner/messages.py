"""Plans to ROS messages and service requests to planner requests (message
types only, no rclpy node: tested with plain pytest)."""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import Path
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from coop_dynamics.convert import add_time, s_to_duration
from coop_msgs.msg import PlanError, PlanSummary, SearchStats, TimeBounds
from coop_msgs.srv import PlanTransfer

from .planner import WARM_USED, Plan, PlanRequest

CRITERIA = {PlanTransfer.Request.CRITERION_MIN_TIME: "min_time",
            PlanTransfer.Request.CRITERION_TIME_TORQUE: "time_torque",
            PlanTransfer.Request.CRITERION_TIME_TORQUE_POWER: "time_torque_power"}
CRITERION_CODES = {v: k for k, v in CRITERIA.items()}
MODES = {PlanTransfer.Request.MODE_DYNAMIC: "dynamic", PlanTransfer.Request.MODE_KINEMATIC: "kinematic"}
MODE_CODES = {v: k for k, v in MODES.items()}
BINDINGS = {"none": TimeBounds.BINDING_NONE, "velocity": TimeBounds.BINDING_VELOCITY,
            "acceleration": TimeBounds.BINDING_ACCELERATION, "torque": TimeBounds.BINDING_TORQUE,
            "criterion": TimeBounds.BINDING_CRITERION, "torque_upper": TimeBounds.BINDING_TORQUE_UPPER}
BINDING_NAMES = {v: k for k, v in BINDINGS.items()}
CRITERION_NAMES = {PlanTransfer.Request.CRITERION_DEFAULT: "default", **CRITERIA}   # every code a message carries
MAX_NAME = 64


class RequestError(ValueError):
    """A request field the planner cannot even read (code as in PlanError)."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code


def error_code(name: str) -> int:
    """The PlanError constant of a code name ('UNREACHABLE' -> 5)."""
    return int(getattr(PlanError, name, PlanError.INTERNAL_ERROR))


def _pose_tuple(p: Pose):
    return ((p.position.x, p.position.y, p.position.z),
            (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w))


def plan_request(req) -> PlanRequest:
    """A PlanTransfer service request (or action goal) as a PlanRequest:
    0 (and alpha -1) mean "the default". Raises RequestError for an unknown
    criterion or mode constant or an unreadable scenario name."""
    if len(req.scenario) > MAX_NAME:
        raise RequestError("UNKNOWN_SCENARIO", f"scenario name of {len(req.scenario)} characters; "
                           f"names are at most {MAX_NAME} characters")
    if req.criterion and req.criterion not in CRITERIA:
        raise RequestError("BAD_CRITERION", f"criterion = {req.criterion} is not a criterion; accepted: "
                           + ", ".join(f"{k} ({v})" for k, v in CRITERIA.items()) + ", 0 (default)")
    if req.mode and req.mode not in MODES:
        raise RequestError("BAD_MODE", f"mode = {req.mode} is not a mode; accepted: "
                           + ", ".join(f"{k} ({v})" for k, v in MODES.items()) + ", 0 (default)")
    return PlanRequest(
        scenario=req.scenario,
        start=_pose_tuple(req.start) if req.use_custom_poses else None,
        goal=_pose_tuple(req.goal) if req.use_custom_poses else None,
        criterion=CRITERIA.get(req.criterion), mode=MODES.get(req.mode),
        mu=None if req.mu == 0.0 else req.mu,
        alpha=None if req.alpha == -1.0 else req.alpha,
        knots=req.knots or None, knot_spacing=req.knot_spacing[:MAX_NAME] or None,
        max_iterations=req.max_iterations or None,
        max_seconds=None if req.max_seconds == 0.0 else req.max_seconds,
        seed=req.seed, sample_period=None if req.sample_period == 0.0 else req.sample_period,
        effort=True if req.effort else None, clearance=req.clearance or None)


def unit_quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    """A rotation matrix's unit quaternion (x, y, z, w), w >= 0."""
    q = pin.Quaternion(np.array(R, dtype=float))
    q.normalize()
    x, y, z, w = q.coeffs() * (1.0 if q.w >= 0 else -1.0)
    return float(x), float(y), float(z), float(w)


def pose_msg(X: np.ndarray) -> Pose:
    """A 4x4 pose as geometry_msgs/Pose (unit quaternion, w >= 0)."""
    x, y, z, w = unit_quaternion(X[:3, :3])
    return Pose(position=Point(x=float(X[0, 3]), y=float(X[1, 3]), z=float(X[2, 3])),
                orientation=Quaternion(x=x, y=y, z=z, w=w))


def trajectories(plan: Plan, stamp: Time, frame_id: str = "world") -> list[JointTrajectory]:
    """One JointTrajectory per arm (system order), header stamp = the plan's
    start (t = 0, as joint_trajectory_controller reads it): positions,
    velocities, accelerations (and the feed-forward efforts where the plan has
    them) at every point, time_from_start strictly increasing, the last point at T."""
    out = []
    durations = [s_to_duration(float(t)) for t in plan.t]
    efforts = plan.effort if plan.effort is not None else [None] * len(plan.Q)
    for names, Q, Qd, Qdd, E in zip(plan.joint_names, plan.Q, plan.Qd, plan.Qdd, efforts):
        pts = [JointTrajectoryPoint(positions=q.tolist(), velocities=qd.tolist(), accelerations=qdd.tolist(),
                                    effort=[] if E is None else E[k].tolist(), time_from_start=d)
               for k, (q, qd, qdd, d) in enumerate(zip(Q, Qd, Qdd, durations))]
        out.append(JointTrajectory(header=Header(stamp=stamp, frame_id=frame_id), joint_names=list(names),
                                   points=pts))
    return out


def combined(trajectories: list[JointTrajectory]) -> JointTrajectory:
    """Both arms as one trajectory of all joints (one controller over both
    arms): the same stamp and points, the arms' joints side by side."""
    first = trajectories[0]
    pts = []
    for k, p in enumerate(first.points):
        parts = [t.points[k] for t in trajectories]
        pts.append(JointTrajectoryPoint(
            positions=[x for q in parts for x in q.positions], velocities=[x for q in parts for x in q.velocities],
            accelerations=[x for q in parts for x in q.accelerations], effort=[x for q in parts for x in q.effort],
            time_from_start=p.time_from_start))
    return JointTrajectory(header=first.header, joint_names=[n for t in trajectories for n in t.joint_names],
                           points=pts)


def object_path(plan: Plan, stamp: Time, frame_id: str = "world") -> Path:
    """The object's pose at every sample (stamps at plan start + t)."""
    return Path(header=Header(stamp=stamp, frame_id=frame_id),
                poses=[PoseStamped(header=Header(stamp=add_time(stamp, float(t)), frame_id=frame_id),
                                   pose=pose_msg(X)) for t, X in zip(plan.t, plan.object)])


def bounds(plan: Plan) -> TimeBounds:
    tm = plan.timing
    return TimeBounds(t_velocity=tm.t_v.value, t_acceleration=tm.t_a.value, t_torque_lower=tm.t_l.value,
                      t_torque_upper=tm.t_r.value, binding=BINDINGS[tm.binding], binding_detail=tm.binding_detail)


def stats(plan: Plan) -> SearchStats:
    return SearchStats(iterations=plan.iterations, evaluations=plan.evaluations,
                       feasible_evaluations=plan.feasible_evaluations, starts=plan.starts,
                       wall_time=plan.wall_time, seed=plan.seed, stop_reason=plan.stop_reason)


def summary(stamp: Time, plan_id: str, req: PlanRequest, plan: Plan | None, code: str, message: str,
            frame_id: str = "world", scenario: str = "", warm_start: str = "") -> PlanSummary:
    """The PlanSummary of a request, successful (plan given) or not;
    warm_start: the plan_id its search started from."""
    msg = PlanSummary(header=Header(stamp=stamp, frame_id=frame_id), plan_id=plan_id,
                      scenario=scenario or req.scenario[:MAX_NAME], success=plan is not None,
                      error_code=error_code(code), message=message, warm_start=warm_start)
    if plan is not None:
        msg.scenario = plan.scenario
        msg.criterion = CRITERION_CODES[plan.criterion]
        msg.mu, msg.alpha, msg.mode = plan.mu, plan.alpha, MODE_CODES[plan.mode]
        msg.start, msg.goal = pose_msg(plan.start), pose_msg(plan.goal)
        msg.partial, msg.transfer_time, msg.criterion_value = plan.partial, plan.T, plan.cost
        msg.distribution_rule = plan.distribution
        msg.bounds, msg.stats, msg.arm_names = bounds(plan), stats(plan), list(plan.arm_names)
        kv = np.asarray(plan.knot_values, dtype=float)
        msg.knots, msg.knot_spacing = int(plan.knots), plan.knot_spacing
        msg.knot_values, msg.knot_dimension = kv.ravel().tolist(), int(kv.shape[1]) if kv.ndim == 2 else 1
        if plan.internal is not None:
            nu = np.asarray(plan.internal, dtype=float)
            msg.internal, msg.internal_shape = nu.ravel().tolist(), list(nu.shape)
        msg.clearance, msg.clearance_min = float(plan.clearance), float(plan.min_clearance)
        msg.closest_pair = [n for n in plan.closest_pair if n]
        msg.closest_time = float(plan.closest_time)
    return msg


NO_SUBSCRIBER = "no subscriber matched"     # the phrase ``unheard`` adds to a plan's message


def unheard(topics: list[str]) -> str:
    """What a plan's message adds when an arm's trajectory topic had no
    matched subscriber as it was published."""
    return (f"; {NO_SUBSCRIBER} {', '.join(topics)} when published: no controller executes it there "
            "(controllers take trajectories volatile, as joint_trajectory_controller does: one that matches "
            "later does not get this plan)")


def one_line(plan: Plan) -> str:
    """The log line / response message of a successful plan."""
    tm = plan.timing
    return (f"{plan.scenario} ({plan.criterion}, {plan.mode}): T = {plan.T:.4f} s, bound by {tm.binding}"
            f"{' (' + tm.binding_detail + ')' if tm.binding_detail else ''}"
            f"{'; squeeze planned (limits hold under torque_qp)' if plan.internal is not None else ''}; "
            f"{_closest_phrase(plan)}"
            f"{plan.iterations} iterations, {plan.evaluations} shapes, {plan.wall_time:.2f} s"
            f"{', PARTIAL: ' + plan.stop_reason if plan.partial else ''}")


def warm_phrase(plan: Plan, plan_id: str) -> str:
    """What a plan's message adds when its search was to start warm from
    plan_id: that it did, or why not (then it searched cold)."""
    if not plan_id:
        return ""
    if plan.warm == WARM_USED:
        return f"; warm from {plan_id}"
    return f"; warm start from {plan_id} not used: {plan.warm}"


def _closest_phrase(plan: Plan) -> str:
    """'closest: a and b 0.0213 m at t = 0.31 s; ' (nothing without geometry)."""
    if not plan.closest_pair[0]:
        return "" if not math.isfinite(plan.min_clearance) else f"no pair within {plan.min_clearance:.3f} m; "
    a, b = plan.closest_pair
    return f"closest: {a} and {b} {plan.min_clearance:.4f} m at t = {plan.closest_time:.3f} s; "
