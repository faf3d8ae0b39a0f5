"""A client in a hurry: requests sent back to back to the suite while the
recorder runs, then what the recording holds of every plan against what the
plans imply (issue 22's load; the reliability test and bench_pipeline).

    python -m coop_bringup.burst --requests 40 [--runs-dir DIR]

Starts the recorder, the dynamics node and the planning node, waits until
they have matched each other, sends the requests over the service (valid
ones with long transfers and fine sample periods, mixed with malformed
ones), waits for the dynamics of every plan and its streams, stops the
nodes and counts, per plan: its two trajectories, its
ClosedChainDynamics and every per-sample stream message
(``coop_record.audit``).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import tempfile
import threading
import time

from coop_dynamics import names

# (scenario, sample period s): long plans and fine periods; a few hundred to a few thousand samples
VALID = [("demo", 0.002), ("seed_example3", 0.002), ("seed_example1", 0.001), ("seed_example2", 0.0005),
         ("ur5_box_lift_turn", 0.004)]
TRAJECTORY_SUBSCRIBERS = 2          # the nodes that take every arm's trajectories here: dynamics, recorder
MALFORMED = [{"scenario": "no_such_scenario"}, {"scenario": "demo", "knots": 99}, {"scenario": "demo", "mu": -3.0}]


@dataclasses.dataclass
class BurstResult:
    requests: int
    plans: int                      # successful plans
    refused: int                    # requests answered with an error code
    duration_s: float               # first request sent -> last plan's dynamics received
    expected_messages: int          # stream messages the plans imply (samples x stream topics)
    recorded_messages: int          # of those, in the recording
    lost_messages: int
    incomplete_plans: list          # plan ids whose recording lacks something
    missing_dynamics: list          # plan ids with no ClosedChainDynamics in the recording
    missing_trajectories: list      # plan ids with fewer than two trajectories in the recording
    bag: str


def requests(n: int, max_iterations: int = 2):
    """``n`` requests: every fourth malformed, the others valid round robin."""
    from coop_msgs.srv import PlanTransfer
    out = []
    for i in range(n):
        if i % 4 == 3:
            out.append(PlanTransfer.Request(**MALFORMED[(i // 4) % len(MALFORMED)]))
        else:
            scenario, period = VALID[i % len(VALID)]
            out.append(PlanTransfer.Request(scenario=scenario, sample_period=period,
                                            max_iterations=max_iterations, seed=i))
    return out


def run(n: int, runs_dir=None, max_iterations: int = 2, timeout: float = 600.0) -> BurstResult:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from coop_msgs.msg import ClosedChainDynamics
    from coop_msgs.srv import PlanTransfer
    from coop_dynamics.qos import INPUT
    from coop_record.audit import plan_streams, stream_topics
    from coop_record.reading import decoded
    from coop_dynamics.loading import load_config
    from coop_planner.node import SUBSCRIBERS_MATCHED
    from .processes import NodeProcess, wait_recorded, wait_subscribed
    from .spinning import Spinning
    arms = sorted({a.name for s in load_config().systems.values() for a in s.arms})   # the nodes' arms
    out = pathlib.Path(runs_dir or tempfile.mkdtemp(prefix="coop_burst_"))
    out.mkdir(parents=True, exist_ok=True)
    rec = NodeProcess("recorder", out, ["-p", f"output_dir:={out}", "-p", "bag_name:=burst"])
    procs = [rec]
    ctx = spinning = None
    try:
        rec.wait_for("ready:")
        procs += [NodeProcess("dynamics", out), NodeProcess("planner", out)]
        for p in procs[1:]:
            p.wait_for("ready:")
        streams = stream_topics(arms)
        wait_recorded(rec, tuple(streams) + (names.PLAN_SUMMARY, names.DYNAMICS))
        wait_subscribed(procs[2], SUBSCRIBERS_MATCHED, TRAJECTORY_SUBSCRIBERS)
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node("coop_burst_client", context=ctx)
        done, lock = set(), threading.Lock()

        def on_dynamics(m):
            with lock:
                done.add(m.plan_id)
        sub = node.create_subscription(ClosedChainDynamics, names.DYNAMICS, on_dynamics, INPUT)
        client = node.create_client(PlanTransfer, names.PLAN_SERVICE)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        spinning = Spinning(ex)
        if not client.wait_for_service(timeout_sec=30):
            raise RuntimeError("the planning service did not appear")
        matched_by = time.monotonic() + 30
        while sub.get_publisher_count() == 0:       # a plan's dynamics before this: only the last one latched
            if time.monotonic() > matched_by:
                raise RuntimeError("the client's dynamics subscription matched no publisher within 30 s")
            time.sleep(0.02)
        t0 = time.monotonic()
        plans, refused = [], 0
        for req in requests(n, max_iterations):
            fut = client.call_async(req)
            while not fut.done():
                time.sleep(0.001)
            res = fut.result()
            if res.success:
                plans.append(res.plan_id)
            else:
                refused += 1
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with lock:
                if done >= set(plans):
                    break
            time.sleep(0.05)
        duration = time.monotonic() - t0
        for plan_id in plans:           # the dynamics node logs a plan once its streams are published
            try:
                procs[1].wait_for(f"plan {plan_id}: ", max(0.1, end - time.monotonic()))
            except TimeoutError:
                break
    finally:
        if spinning is not None:
            spinning.stop()
            node.destroy_node()
        if ctx is not None:
            ctx.try_shutdown()
        for p in reversed(procs):
            p.stop(60.0)              # each waits for its last messages' acknowledgments; the recorder drains
    bag = out / "burst"
    audit = {p.plan_id: p for p in plan_streams(bag)}
    trajectories = {}
    summaries = {}
    topics = {names.trajectory(a) for a in arms} | {names.PLAN_SUMMARY}
    for topic, _, msg in decoded(bag, topics):
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if topic == names.PLAN_SUMMARY:
            summaries[msg.plan_id] = key
        else:
            trajectories[key] = trajectories.get(key, 0) + 1
    expected = sum(a.expected for a in audit.values())
    recorded = sum(sum(a.recorded.values()) for a in audit.values())
    return BurstResult(
        requests=n, plans=len(plans), refused=refused, duration_s=duration,
        expected_messages=expected, recorded_messages=recorded, lost_messages=expected - recorded,
        incomplete_plans=[p for p, a in audit.items() if a.missing],
        missing_dynamics=[p for p in plans if p not in audit],
        missing_trajectories=[p for p in plans if trajectories.get(summaries.get(p), 0) < 2],
        bag=str(bag))


def main(argv=None):
    ap = argparse.ArgumentParser(description="Send requests back to back and audit the recording")
    ap.add_argument("--requests", type=int, default=40)
    ap.add_argument("--runs-dir", default=None)
    args = ap.parse_args(argv)
    r = run(args.requests, args.runs_dir)
    print(json.dumps(dataclasses.asdict(r), indent=1))
    return 0 if not (r.lost_messages or r.missing_dynamics or r.missing_trajectories) else 1


if __name__ == "__main__":
    sys.exit(main())
