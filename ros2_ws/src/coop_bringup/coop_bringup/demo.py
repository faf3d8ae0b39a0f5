"""The main job: recorder, dynamics, planning and simulation nodes as real
processes, requests over the real action (with progress), the closed-chain
dynamics of every plan, each plan executed by the simulated arms (MuJoCo,
reset to the plan's scenario first) and its tracking, the thesis's
saturation case (seed example 1, dynamic: the plan's own load distribution
against the torque-optimal rule's clipped torques), a clean stop, a summary
table, and the report of the recording.

    python -m coop_bringup.demo [--scenario S --criterion C] [--max-iterations N]

Exits non-zero with the reason if any step fails.
"""
from __future__ import annotations

import argparse
import datetime
import math
import pathlib
import sys
import threading
import time

DEFAULT_REQUESTS = [("demo", "min_time"), ("demo", "time_torque"), ("seed_example1", "default"),
                    ("ur5_box_lift_turn", "default"), ("ur5_over_barrier", "default")]


class DemoError(RuntimeError):
    pass


def _client(domain_ready_timeout=30.0):
    import rclpy
    from rclpy.action import ActionClient
    from rclpy.executors import SingleThreadedExecutor
    from coop_dynamics import names
    from coop_dynamics.qos import SUMMARIES
    from coop_msgs.action import PlanTransfer
    from coop_msgs.msg import ClosedChainDynamics, TrackingSummary
    from rcl_interfaces.srv import GetParameters, SetParameters
    from .spinning import Spinning
    ctx = rclpy.Context()              # its own context: callers may have rclpy running already
    rclpy.init(context=ctx)
    node = rclpy.create_node("coop_demo_client", context=ctx)
    dyn, lock = {}, threading.Lock()

    def on_dyn(m):
        with lock:
            dyn[m.plan_id] = m
    node.create_subscription(ClosedChainDynamics, names.DYNAMICS, on_dyn, SUMMARIES)

    def on_tracking(m):
        with lock:
            dyn.setdefault("tracking", {})[m.plan_id] = m
    node.create_subscription(TrackingSummary, names.SIM_TRACKING, on_tracking, SUMMARIES)
    node.sim_params = node.create_client(SetParameters, f"{names.NAMESPACE}/{names.SIM_NODE}/set_parameters")
    node.sim_get = node.create_client(GetParameters, f"{names.NAMESPACE}/{names.SIM_NODE}/get_parameters")
    action = ActionClient(node, PlanTransfer, names.PLAN_SERVICE)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    spinning = Spinning(ex)
    if not action.wait_for_server(timeout_sec=domain_ready_timeout):
        spinning.stop()
        node.destroy_node()
        ctx.try_shutdown()
        raise DemoError(f"the planning action {names.PLAN_SERVICE} did not appear")
    return ctx, node, action, dyn, spinning


def _wait(pred, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.02)
    return False


def set_sim(node, timeout=20.0, **values) -> None:
    """Set parameters of the simulation node (``scenario`` rebuilds its
    workcell at rest at that scenario's start)."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    client = node.sim_params
    if not client.wait_for_service(timeout_sec=timeout):
        raise DemoError("the simulation node's parameter service did not appear")
    req = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    fut = client.call_async(req)
    if not _wait(fut.done, timeout):
        raise DemoError(f"the simulation node did not answer setting {values}")
    bad = [r.reason for r in fut.result().results if not r.successful]
    if bad:
        raise DemoError(f"the simulation node refused {values}: {'; '.join(bad)}")


def get_sim(node, name: str, timeout=20.0):
    """A parameter's value on the simulation node."""
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python
    if not node.sim_get.wait_for_service(timeout_sec=timeout):
        raise DemoError("the simulation node's parameter service did not appear")
    fut = node.sim_get.call_async(GetParameters.Request(names=[name]))
    if not _wait(fut.done, timeout):
        raise DemoError(f"the simulation node did not answer for {name}")
    return parameter_value_to_python(fut.result().values[0])


def request_plan(node, action, scenario: str, criterion: str, max_iterations: int, out=print):
    """Send one goal, print progress, return the result."""
    from coop_msgs.action import PlanTransfer
    from .actions import get_result, send_goal
    from coop_planner.messages import CRITERION_NAMES
    code = {name: c for c, name in CRITERION_NAMES.items()}[criterion]
    goal = PlanTransfer.Goal(scenario=scenario, criterion=code, max_iterations=max_iterations)
    last = [0.0]

    def feedback(fb):
        f = fb.feedback
        if time.monotonic() - last[0] > 0.25:
            last[0] = time.monotonic()
            out(f"    iteration {f.iteration:4d}  shapes {f.evaluations:5d}  best T {f.best_transfer_time:.4f} s  "
                f"{f.elapsed:5.2f} s")
    t0 = time.monotonic()
    send = send_goal(node, action, goal, feedback)
    if not _wait(send.done, 20) or not send.result().accepted:
        raise DemoError(f"{scenario}: the goal was not accepted")
    res = get_result(node, send.result())
    if not _wait(res.done, 120):
        raise DemoError(f"{scenario}: no result within 120 s")
    result = res.result().result
    return result, time.monotonic() - t0


TRAJECTORY_SUBSCRIBERS = 3          # the demo's nodes that take every arm's trajectories: dynamics, scene, sim


def run(scenario=None, criterion=None, max_iterations=0, runs_dir="runs", out=print, before_stop=None) -> dict:
    """Run the whole pipeline; returns paths and rows. Raises DemoError.
    ``before_stop(procs)``: called with the node processes before they stop
    (benchmarks read their CPU time there)."""
    from coop_planner.node import SUBSCRIBERS_MATCHED
    from coop_sim.node import PUBLISHERS_MATCHED
    from .processes import KEY_TOPICS, SIM_KEY_TOPICS, NodeProcess, wait_recorded, wait_subscribed
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    runs = pathlib.Path(runs_dir).resolve()
    bag_dir = runs / stamp
    logs = runs / f"{stamp}_logs"
    logs.mkdir(parents=True, exist_ok=True)
    requests = [(scenario or "demo", criterion or "default")] if (scenario or criterion) else DEFAULT_REQUESTS
    out(f"== starting the recorder, the dynamics node and the planning node (logs: {logs})")
    procs = {"recorder": NodeProcess("recorder", logs, ["-p", f"output_dir:={runs}", "-p", f"bag_name:={stamp}"])}
    rows, saturation, client = [], [], None
    try:
        procs["recorder"].wait_for("ready:")
        procs["dynamics"] = NodeProcess("dynamics", logs)
        procs["planner"] = NodeProcess("planner", logs)
        procs["sim"] = NodeProcess("sim", logs)
        procs["scene"] = NodeProcess("scene", logs)
        for name in ("dynamics", "planner", "sim", "scene"):
            procs[name].wait_for("ready:")
        # the plans' trajectories are published once and taken volatile: the first one must not
        # go out before the planner and the simulation have matched, on both sides (on a loaded
        # machine discovery took seconds; once the simulation's subscription had matched the planner
        # while the planner's publisher matched it only 1.3 s after a plan was published)
        procs["sim"].wait_for(PUBLISHERS_MATCHED)
        try:
            wait_subscribed(procs["planner"], SUBSCRIBERS_MATCHED, TRAJECTORY_SUBSCRIBERS)
        except TimeoutError as e:
            raise DemoError(str(e)) from None
        wait_recorded(procs["recorder"], KEY_TOPICS + SIM_KEY_TOPICS)
        client = _client()
        _, node, action, dyn, _ = client

        def execute(sc, cr, feed_forward="points", pd_frequency=None, budget=max_iterations):
            extra = {} if pd_frequency is None else {"pd_frequency": float(pd_frequency)}
            set_sim(node, scenario=sc, feed_forward=feed_forward, **extra)
            result, wall = request_plan(node, action, sc, cr, budget, out)
            if not result.success:
                raise DemoError(f"{sc} ({cr}): planning failed with code {result.error_code}: {result.message}")
            out(f"   {result.message}")
            if not _wait(lambda: result.plan_id in dyn, 30):
                raise DemoError(f"{sc}: no closed-chain dynamics for {result.plan_id} within 30 s")
            d = dyn[result.plan_id]
            if d.status != 0:
                raise DemoError(f"{sc}: the dynamics node rejected {result.plan_id}: {d.status_message}")
            if not _wait(lambda: result.plan_id in dyn.get("tracking", {}), result.transfer_time + 30):
                raise DemoError(f"{sc}: the simulation reported no tracking of {result.plan_id}")
            tr = dyn["tracking"][result.plan_id]
            if tr.status != 0:
                raise DemoError(f"{sc}: the simulation did not execute {result.plan_id}: {tr.message}")
            out(f"   simulated: object {1e3 * tr.max_object_position_error:.3f} mm, {tr.saturated_steps} of "
                f"{tr.steps} steps saturated (feed-forward {tr.feed_forward})")
            return {"scenario": sc, "criterion": cr, "result": result, "dynamics": d, "wall": wall, "tracking": tr,
                    "pd": pd_frequency}

        for sc, cr in requests:
            out(f"== planning {sc} ({cr})")
            rows.append(execute(sc, cr))
        if not (scenario or criterion):
            out("== the thesis's point, executed: seed_example1_dynamic with its own load distribution, then "
                "with the torque-optimal rule's torques (beyond the limits: the motors clip them)")
            pd0 = get_sim(node, "pd_frequency")
            for pd in (pd0, 0.0):
                for ff in ("points", "torque_optimal"):
                    # the node's own budget: the case needs the converged (fast, squeezing) plan
                    saturation.append(execute("seed_example1_dynamic", "default", ff, pd, budget=0))
            set_sim(node, feed_forward="points", pd_frequency=float(pd0))
        time.sleep(1.0)        # let the recorder take the last per-sample streams
    finally:
        if before_stop is not None:
            before_stop(procs)
        if client is not None:
            client[4].stop()                # before the context, or its thread raises
            client[1].destroy_node()
            client[0].try_shutdown()        # the client's own context
        status = {n: procs[n].stop() for n in ("scene", "sim", "planner", "dynamics") if n in procs}
        status["recorder"] = procs["recorder"].stop()
    bad = {n: s for n, s in status.items() if s not in (0, -2, 130)}
    if bad:
        raise DemoError(f"nodes exited with errors: {bad} (logs in {logs})")
    if not (bag_dir / "metadata.yaml").is_file():
        raise DemoError(f"the recording {bag_dir} was not closed (no metadata.yaml)")
    from coop_record.report import report
    summary = report(bag_dir, bag_dir / "report")
    return {"rows": rows, "saturation": saturation, "bag": bag_dir, "report": summary, "logs": logs}




def _planned(result) -> tuple[str, str]:
    """(criterion, mode) a plan was made with, from its result message
    ("<scenario> (<criterion>, <mode>): ..."): the scenario's defaults resolved."""
    head = result.message.split(":")[0]
    criterion, mode = head[head.index("(") + 1:head.index(")")].split(", ")
    return criterion, mode


def _mode(result) -> str:
    return _planned(result)[1]


def table(rows) -> str:
    from coop_planner.messages import BINDING_NAMES
    head = ("scenario", "criterion", "mode", "T (s)", "T_v", "T_a", "T_l", "T_r", "binding", "peak |tau|/limit per arm",
            "max internal (N)", "closure (m)", "plan (s)", "sim object (mm)", "sim saturated")
    lines = [head]
    for r in rows:
        res, d = r["result"], r["dynamics"]
        b = res.bounds
        peaks = " ".join(f"{a.arm} {max(a.peak_ratio):.3f}" for a in d.arms)
        mode = _mode(res)
        lines.append((r["scenario"], _planned(res)[0], mode, f"{res.transfer_time:.4f}", f"{b.t_velocity:.4f}",
                      f"{b.t_acceleration:.4f}", f"{b.t_torque_lower:.4f}",
                      "inf" if math.isinf(b.t_torque_upper) else f"{b.t_torque_upper:.4f}",
                      BINDING_NAMES[b.binding], peaks, f"{d.max_internal_force:.2f}",
                      f"{d.max_closure_position_residual:.1e}", f"{res.stats.wall_time:.2f}",
                      f"{1e3 * r['tracking'].max_object_position_error:.3f}",
                      f"{r['tracking'].saturated_steps}/{r['tracking'].steps}"))
    widths = [max(len(str(l[i])) for l in lines) for i in range(len(head))]
    fmt = lambda l: "  ".join(str(v).ljust(w) for v, w in zip(l, widths))
    return "\n".join([fmt(lines[0]), "  ".join("-" * w for w in widths)] + [fmt(l) for l in lines[1:]])


def saturation_lines(rows) -> str:
    """The thesis's saturation case as executed by the simulation."""
    lines = ["seed_example1_dynamic executed in the simulation (MuJoCo, motors saturating at the torque limits):"]
    for r in rows:
        tr = r["tracking"]
        pd = "PD" if r["pd"] is None else (f"PD {r['pd']:g} Hz" if r["pd"] else "PD off")
        lines.append(f"  {pd:9s} feed-forward {tr.feed_forward:15s} object error {1e3 * tr.max_object_position_error:6.3f} mm, "
                     f"joints {max(tr.max_joint_error):.2e} rad, {tr.saturated_steps} of {tr.steps} steps saturated")
    return "\n".join(lines)


def main(argv=None):
    from coop_planner.messages import CRITERION_NAMES
    ap = argparse.ArgumentParser(description="Run the coop pipeline once and report")
    ap.add_argument("--scenario", default=None)
    ap.add_argument("--criterion", default=None, choices=list(CRITERION_NAMES.values()))
    ap.add_argument("--max-iterations", type=int, default=0, help="search budget (0: the node's default)")
    ap.add_argument("--runs-dir", default="runs")
    args = ap.parse_args(argv)
    t0 = time.monotonic()
    try:
        res = run(args.scenario, args.criterion, args.max_iterations, args.runs_dir)
    except (DemoError, RuntimeError, TimeoutError) as e:
        print(f"demo FAILED: {e}", file=sys.stderr, flush=True)
        return 1
    print()
    print(table(res["rows"]))
    if any(_mode(r["result"]) == "kinematic" for r in res["rows"]):
        print("(kinematic mode, as in the thesis's examples, limits velocities and accelerations only: its "
              "torques may exceed their limits, which the dynamics node reports)")
    if res["saturation"]:
        print()
        print(saturation_lines(res["saturation"]))
    print()
    print(f"recording (rosbag2 / MCAP): {res['bag']}")
    print(f"report (plots + summary):   {res['report']}")
    print(f"node logs:                  {res['logs']}")
    print(f"done in {time.monotonic() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
