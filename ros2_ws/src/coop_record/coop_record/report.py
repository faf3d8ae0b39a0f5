"""A recording turned into PNG plots and a markdown summary (no rclpy).

    python -m coop_record.report <bag directory or .mcap> [-o <folder>]

Per successful plan in the recording (one PlanSummary, both arms'
trajectories with its stamp, the ClosedChainDynamics with its plan id): the
object path with the arms drawn at several instants; joint positions,
velocities and accelerations against their limits; joint torques against
their limits; contact forces (manipulating and internal parts); the bounds
on T; where the simulation (coop_sim) executed the plan, the planned
against the simulated object position and the tracking summary; an animated
GIF of the arms and the object (``animation.gif``). Limits and link lengths come from the configuration
(``$COOP_CONFIG_DIR`` or ``--config``). Exit status 2 with a one-line reason
when the recording cannot be read.
"""
from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np
from coop_msgs.msg import ClosedChainDynamics

from coop_dynamics import names
from coop_dynamics.convert import effort_array
from coop_planner.messages import BINDING_NAMES, CRITERION_NAMES

from .reading import RecordingError, decoded

TOPICS_FIXED = {names.PLAN_SUMMARY, names.DYNAMICS, names.OBJECT_PATH}
SIM_TOPICS = {names.SIM_TRACKING, names.SIM_OBJECT_POSE}


def _stamp(h) -> tuple[int, int]:
    return (h.stamp.sec, h.stamp.nanosec)


def collect(path, arm_names: set[str]):
    """Plans of a recording: list of dicts with summary, trajectories (by arm)
    and dynamics (or None)."""
    topics = TOPICS_FIXED | SIM_TOPICS | {names.trajectory(a) for a in arm_names}
    summaries, trajs, dyns, paths, tracking, poses = [], {}, {}, {}, {}, []
    for topic, _, m in decoded(path, topics):
        if topic == names.SIM_OBJECT_POSE:
            p = m.pose.position
            poses.append((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, p.x, p.y, p.z))
        elif topic == names.SIM_TRACKING:
            if m.plan_id and m.status != 2:
                tracking[m.plan_id] = m
        elif topic == names.PLAN_SUMMARY:
            if m.success and all(s.plan_id != m.plan_id for s in summaries):
                summaries.append(m)
        elif topic == names.DYNAMICS:
            dyns[m.plan_id] = m
        elif topic == names.OBJECT_PATH:
            paths[_stamp(m.header)] = m
        else:
            trajs.setdefault(_stamp(m.header), {})[topic.split("/")[2]] = m
    plans = []
    for s in summaries:
        t = trajs.get(_stamp(s.header), {})
        if all(a in t for a in s.arm_names):
            plans.append({"summary": s, "trajectories": [t[a] for a in s.arm_names],
                          "dynamics": dyns.get(s.plan_id), "path": paths.get(_stamp(s.header)),
                          "tracking": tracking.get(s.plan_id), "sim_poses": poses})
    return plans


ANIMATION_FRAMES = 40       # frames of a plan's animation (GIF, 25 frames/s, looping)


def animate(plan, system, out: pathlib.Path) -> list[str]:
    """An animated GIF of the arms and the object over the plan (planar:
    the plane; spatial: a 3D view), ``ANIMATION_FRAMES`` frames evenly in
    time, drawn with matplotlib and written by Pillow; [] without samples."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from coop_dynamics.model import arm_terms, build_chain

    chain = build_chain(system)
    data = [_arrays(tr) for tr in plan["trajectories"]]
    t = data[0][0]
    if len(t) < 2:
        return []
    dims = 2 if system.planar else 3
    pts = [[joint_points(am, d[1][k], dims) for k in range(len(t))] for am, d in zip(chain.arms, data)]
    tools = [arm_terms(am, d[1], dynamics=False).pose[:, :dims, 3] for am, d in zip(chain.arms, data)]
    allp = np.concatenate([np.concatenate(p) for p in pts])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.1 * float(np.max(hi - lo)) + 1e-3
    fig = plt.figure(figsize=(5.5, 5))
    ax = fig.add_subplot(projection="3d") if dims == 3 else fig.add_subplot()
    colours = ["tab:blue", "tab:red"]
    arms = [ax.plot(*p[0].T, "-o", color=c, ms=4, lw=3)[0] for p, c in zip(pts, colours)]
    obj = ax.plot(*np.array([tp[0] for tp in tools]).T, color="tab:orange", lw=7, alpha=0.8)[0]
    trail = [ax.plot(*tp[:1].T, ":", color=c, lw=1)[0] for tp, c in zip(tools, colours)]
    for i, (l, h) in enumerate(zip(lo - pad, hi + pad)):
        (ax.set_xlim, ax.set_ylim, getattr(ax, "set_zlim", None))[i](l, h)
    if dims == 2:
        ax.set_aspect("equal")
    title = ax.set_title("")
    s = plan["summary"]
    frames = np.unique(np.linspace(0, len(t) - 1, ANIMATION_FRAMES).astype(int))

    def draw(k):
        for line, p in zip(arms, pts):
            line.set_data(p[k][:, 0], p[k][:, 1])
            if dims == 3:
                line.set_3d_properties(p[k][:, 2])
        seg = np.array([tp[k] for tp in tools])
        obj.set_data(seg[:, 0], seg[:, 1])
        if dims == 3:
            obj.set_3d_properties(seg[:, 2])
        for line, tp in zip(trail, tools):
            line.set_data(tp[:k + 1, 0], tp[:k + 1, 1])
            if dims == 3:
                line.set_3d_properties(tp[:k + 1, 2])
        title.set_text(f"{s.scenario}: t = {t[k]:.3f} / {t[-1]:.3f} s")
        return arms + [obj, title] + trail

    FuncAnimation(fig, draw, frames=frames, blit=False).save(out / "animation.gif", writer=PillowWriter(fps=25),
                                                              dpi=70)
    plt.close(fig)
    return ["animation.gif"]


def plot_simulated(plan, out: pathlib.Path) -> list[str]:
    """Planned against simulated object position over the motion (the
    simulation's /coop/sim/object_pose against the plan's /coop/object_path,
    both by stamp); [] when the plan was not simulated."""
    tr, path = plan["tracking"], plan["path"]
    if tr is None or path is None or not plan["sim_poses"]:
        return []
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t0 = tr.header.stamp.sec + 1e-9 * tr.header.stamp.nanosec
    P = np.array([[q.header.stamp.sec + 1e-9 * q.header.stamp.nanosec, q.pose.position.x, q.pose.position.y,
                   q.pose.position.z] for q in path.poses])
    S = np.array([x for x in plan["sim_poses"] if P[0, 0] <= x[0] <= P[-1, 0]])
    if len(S) < 2:
        return []
    planned = np.stack([np.interp(S[:, 0], P[:, 0], P[:, i]) for i in (1, 2, 3)], axis=1)
    fig, (ax, ax_e) = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True)
    for i, c in enumerate("xyz"):
        ax.plot(P[:, 0] - t0, P[:, i + 1], "-", lw=1.2, label=f"{c} planned")
        ax.plot(S[:, 0] - t0, S[:, i + 1], "--", lw=1.0, label=f"{c} simulated")
    ax.set_ylabel("object position (m)")
    ax.legend(ncol=3, fontsize=7)
    ax.set_title(f"{plan['summary'].plan_id}: executed in MuJoCo (feed-forward {tr.feed_forward}, "
                 f"{tr.saturated_steps}/{tr.steps} steps saturated)", fontsize=9)
    ax_e.plot(S[:, 0] - t0, 1e3 * np.linalg.norm(S[:, 1:] - planned, axis=1))
    ax_e.set_ylabel("|simulated - planned| (mm)")
    ax_e.set_xlabel("t (s) from the plan's start")
    fig.tight_layout()
    fig.savefig(out / "simulated.png", dpi=110)
    plt.close(fig)
    return ["simulated.png"]


def _arrays(traj):
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in traj.points])
    Q = np.array([p.positions for p in traj.points])
    Qd = np.array([p.velocities for p in traj.points])
    Qdd = np.array([p.accelerations for p in traj.points])
    return t, Q, Qd, Qdd


def _forces(ws):
    return np.array([[w.force.x, w.force.y, w.force.z] for w in ws])


def joint_points(am, q, dims: int = 2) -> np.ndarray:
    """World coordinates (x, y[, z]) of the arm's base, every joint origin
    and the tool (the arm drawn as a polyline), from its pinocchio model."""
    import pinocchio as pin
    pin.framesForwardKinematics(am.model, am.data, np.asarray(q, dtype=float))
    pts = [am.spec.base[:dims, 3]] + [am.data.oMi[j].translation[:dims] for j in range(1, am.model.njoints)]
    pts.append(am.data.oMf[am.tool].translation[:dims])
    return np.array(pts)


def draw_obstacle(ax, o, dims: int) -> None:
    """An obstacle's outline (planar: its cross-section with the plane; 3D:
    a box's edges, a cylinder's end circles, a sphere's three great circles)."""
    kind, d = o.shape
    R, c = o.pose[:3, :3], o.pose[:3, 3]
    u = np.linspace(0.0, 2.0 * np.pi, 41)
    if kind == "box":
        h = np.asarray(d) / 2.0
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
        edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
        if dims == 2:
            edges = [(0, 2), (2, 6), (6, 4), (4, 0)]
        loops = [np.array([corners[i], corners[j]]) for i, j in edges]
    elif kind == "cylinder" and dims == 3:
        ring = np.column_stack([d[0] * np.cos(u), d[0] * np.sin(u), np.zeros_like(u)])
        loops = [ring + [0.0, 0.0, z] for z in (-d[1] / 2.0, d[1] / 2.0)]
    else:                                  # a sphere, or a cylinder's cross-section with the plane
        r = d[0]
        circle = [np.column_stack([r * np.cos(u), r * np.sin(u), np.zeros_like(u)])]
        if dims == 3:
            circle += [np.column_stack([r * np.cos(u), np.zeros_like(u), r * np.sin(u)]),
                       np.column_stack([np.zeros_like(u), r * np.cos(u), r * np.sin(u)])]
        loops = circle
    for k, L in enumerate(loops):
        W = L @ R.T + c
        ax.plot(*W[:, :dims].T, color="0.45", lw=1.2, label=f"obstacle {o.name}" if k == 0 else None)


def closest_approach(chain, plan, data, extra):
    """The summary's closest pair (``extra``: the scenario's own obstacles)
    at the published point nearest its time:
    a ``coop_dynamics.collision.Closest`` (witness points), or None for a
    plan without geometry (or a recording from before it was recorded)."""
    from coop_dynamics.collision import collision_model
    from coop_dynamics.convert import pose_array
    s = plan["summary"]
    pair = tuple(getattr(s, "closest_pair", ()) or ())
    if len(pair) != 2 or plan.get("path") is None:
        return None
    model = collision_model(chain, extra)
    if model is None:
        return None
    t = data[0][0]
    k = int(np.argmin(np.abs(t - s.closest_time)))
    X = pose_array(plan["path"].poses[k].pose)
    return model.closest([d[1][k:k + 1] for d in data], X[None], pairs=[pair])[0]


def plot_plan(plan, system, out: pathlib.Path) -> list[str]:
    """Write the figures of one plan into ``out``; returns the file names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from coop_dynamics.model import arm_terms, build_chain

    s, dyn = plan["summary"], plan["dynamics"]
    chain = build_chain(system)
    data = [_arrays(tr) for tr in plan["trajectories"]]
    files = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        files.append(name)

    # 1. the object path and the arms at several instants (a 3D view for spatial systems)
    dims = 2 if system.planar else 3
    if dims == 3:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    else:
        fig, ax = plt.subplots(figsize=(6.5, 5.5))
    colours = ["tab:blue", "tab:red", "tab:green"]
    for a, (am, (t, Q, _, _)) in enumerate(zip(chain.arms, data)):
        for k in np.linspace(0, len(t) - 1, 6).astype(int):
            pts = joint_points(am, Q[k], dims)
            alpha = 0.25 + 0.75 * k / max(len(t) - 1, 1)
            ax.plot(*pts.T, "-o", color=colours[a % 3], alpha=alpha, ms=3,
                    label=f"{am.spec.name} (t = 0 .. T)" if k == 0 else None)
        tool = arm_terms(am, Q, dynamics=False).pose[:, :dims, 3]
        ax.plot(*tool.T, ":", color=colours[a % 3], lw=1)
    tools = [arm_terms(am, d[1], dynamics=False).pose[:, :dims, 3] for am, d in zip(chain.arms, data)]
    for k in np.linspace(0, len(data[0][0]) - 1, 6).astype(int):
        seg = np.array([tp[k] for tp in tools])
        ax.plot(*seg.T, color="0.3", lw=4, alpha=0.5, label="object between the grasps" if k == 0 else None)
    if plan.get("path") is not None:
        obj = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in plan["path"].poses])
        ax.plot(*obj[:, :dims].T, "k-", lw=2, label="object centre of mass")
    extra = plan["scenario"].environment if plan.get("scenario") is not None else ()
    for o in tuple(system.environment) + tuple(extra):
        draw_obstacle(ax, o, dims)
    closest = closest_approach(chain, plan, data, extra)
    if closest is not None:
        ax.plot(*np.array(closest.points)[:, :dims].T, "m-", lw=2, marker="x",
                label=f"closest: {closest.pair[0]} - {closest.pair[1]}, {1e3 * closest.distance:.1f} mm")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if dims == 3:
        ax.set_zlabel("z (m)")
        ax.view_init(elev=25, azim=-60)
    ax.set_title(f"{s.scenario}: object path and arms, T = {s.transfer_time:.3f} s")
    ax.legend(fontsize=8)
    save(fig, "path_and_arms.png")

    # 2. joint positions, velocities, accelerations against their limits
    for a, (am, (t, Q, Qd, Qdd)) in enumerate(zip(chain.arms, data)):
        fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
        spec = am.spec
        for ax, X, field, unit, title in ((axes[0], Q, None, "rad", "position"),
                                          (axes[1], Qd, "velocity", "rad/s", "velocity"),
                                          (axes[2], Qdd, "acceleration", "rad/s²", "acceleration")):
            for j, joint in enumerate(spec.joints):
                line, = ax.plot(t, X[:, j], label=joint.name)
                lim = spec.limits(field)[j] if field else None
                if lim is not None and np.isfinite(lim):
                    ax.axhline(lim, color=line.get_color(), ls="--", lw=0.8)
                    ax.axhline(-lim, color=line.get_color(), ls="--", lw=0.8)
            ax.set_ylabel(f"{title} ({unit})")
            ax.grid(alpha=0.3)
        axes[0].set_title(f"{spec.name}: joints (dashed: limits)")
        axes[0].legend(fontsize=8, ncol=3)
        axes[-1].set_xlabel("t (s)")
        save(fig, f"joints_{spec.name}.png")

    if dyn is not None and dyn.status == ClosedChainDynamics.STATUS_OK:
        td = np.array(dyn.time_from_start)
        def per_arm(name, ylabel, ncol, title, draw):
            """One panel per arm against t: draw(ax, arm) plots, the rest is shared."""
            fig, axes = plt.subplots(len(dyn.arms), 1, figsize=(7, 3.2 * len(dyn.arms)), sharex=True)
            for ax, arm in zip(np.atleast_1d(axes), dyn.arms):
                draw(ax, arm)
                ax.set_ylabel(ylabel)
                ax.set_title(title(arm))
                ax.legend(fontsize=8, ncol=ncol)
                ax.grid(alpha=0.3)
            np.atleast_1d(axes)[-1].set_xlabel("t (s)")
            save(fig, name)

        def torques(ax, arm):
            E = effort_array(arm)
            for j, joint in enumerate(arm.joint_names):
                line, = ax.plot(td, E[:, j], label=joint)
                ax.axhline(arm.effort_limit[j], color=line.get_color(), ls="--", lw=0.8)
                ax.axhline(-arm.effort_limit[j], color=line.get_color(), ls="--", lw=0.8)

        def forces(ax, arm):
            M, I = _forces(arm.wrench_manipulating), _forces(arm.wrench_internal)
            for c, lab in ((0, "f_x"), (1, "f_y"), (2, "f_z"))[:dims]:
                ax.plot(td, M[:, c], label=f"{lab} manipulating")
                ax.plot(td, I[:, c], ls="--", label=f"{lab} internal")

        # 3. torques against limits; 4. contact forces: manipulating and internal
        per_arm("torques.png", "torque (N·m)", 3,
                lambda arm: f"{arm.arm}: joint torques (dashed: limits), rule {dyn.distribution_rule}", torques)
        per_arm("contact_forces.png", "force on the object (N)", 2,
                lambda arm: f"{arm.arm}: grasp force, world frame", forces)

    # 5. the bounds on T
    b = s.bounds
    fig, ax = plt.subplots(figsize=(6, 3.2))
    names = ["T_v (velocity)", "T_a (acceleration)", "T_l (torque)", "T (planned)"]
    vals = [b.t_velocity, b.t_acceleration, b.t_torque_lower, s.transfer_time]
    ax.barh(names, vals, color=["tab:blue", "tab:orange", "tab:green", "black"])
    if np.isfinite(b.t_torque_upper):
        ax.axvline(b.t_torque_upper, color="tab:red", ls="--", label="T_r (torque upper)")
        ax.legend(fontsize=8)
    ax.set_xlabel("s")
    ax.set_title("Bounds on the transfer time of the chosen shape")
    save(fig, "time_bounds.png")
    return files




def report(bag, out: pathlib.Path, config_dir=None) -> pathlib.Path:
    """Write the report of a recording into ``out``; returns summary.md's path."""
    from coop_dynamics.loading import load_config
    config = load_config(config_dir)
    arms = {a.name for s in config.systems.values() for a in s.arms}
    plans = collect(bag, arms)
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"# Report of {bag}", "", f"{len(plans)} plan(s).", "",
             "| plan | scenario | criterion | T (s) | T_v | T_a | T_l | binding | peak torque/limit | max internal force (N) | closure (m) | simulated object error (mm) | saturated steps |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    sections = []
    for i, plan in enumerate(plans):
        s, d = plan["summary"], plan["dynamics"]
        folder = out / f"{i + 1:02d}_{s.scenario}_{CRITERION_NAMES[s.criterion]}"
        folder.mkdir(exist_ok=True)
        plan["scenario"] = config.scenarios.get(s.scenario)
        files = plot_plan(plan, config.system_of(s.scenario), folder) if s.scenario in config.scenarios else []
        files += plot_simulated(plan, folder)
        if s.scenario in config.scenarios:
            files += animate(plan, config.system_of(s.scenario), folder)
        b = s.bounds
        dyn = (f"{d.max_abs_effort_ratio:.3f} | {d.max_internal_force:.2f} | {d.max_closure_position_residual:.1e}"
               if d is not None and d.status == ClosedChainDynamics.STATUS_OK else "- | - | -")
        tr = plan["tracking"]
        sim = (f"{1e3 * tr.max_object_position_error:.3f} ({tr.feed_forward}) | {tr.saturated_steps}/{tr.steps}"
               if tr is not None else "- | -")
        lines.append(f"| {s.plan_id} | {s.scenario} | {CRITERION_NAMES[s.criterion]} | {s.transfer_time:.4f} | "
                     f"{b.t_velocity:.4f} | {b.t_acceleration:.4f} | {b.t_torque_lower:.4f} | "
                     f"{BINDING_NAMES[b.binding]} | {dyn} | {sim} |")
        sections += ["", f"## {s.plan_id}: {s.scenario}", "", s.message, ""]
        sections += [f"![{f}]({folder.name}/{f})" for f in files]
    path = out / "summary.md"
    path.write_text("\n".join(lines + sections) + "\n")
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description="Plots and a markdown summary of a coop recording")
    ap.add_argument("bag", help="rosbag2 directory (metadata.yaml + .mcap) or .mcap file")
    ap.add_argument("-o", "--output", help="report folder (default: <bag>/report)")
    ap.add_argument("--config", help="configuration directory (default: $COOP_CONFIG_DIR or config/)")
    args = ap.parse_args(argv)
    bag = pathlib.Path(args.bag)
    out = pathlib.Path(args.output) if args.output else (bag if bag.is_dir() else bag.parent) / "report"
    try:
        path = report(bag, out, args.config)
    except RecordingError as e:
        print(f"report: {e}", file=sys.stderr)
        return 2
    print(f"report: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
