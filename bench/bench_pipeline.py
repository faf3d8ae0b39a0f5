"""End-to-end latency and memory of the pipeline (issue 5).

Starts the planning node and the dynamics node as processes on a private ROS
domain, sends REQUESTS service calls (round robin over the planar presets),
and measures for each the time from the call to the ClosedChainDynamics
message of the same plan id. Resident memory (VmRSS) of each node after a
warm-up request and after the last request. Writes bench/results/pipeline.json.
Targets: latency median under 1.5 s per planar preset; no memory growth
beyond noise. Then a burst (``coop_bringup.burst``): BURST requests back to
back (long plans at fine sample periods, every fourth malformed) with the
recorder running, and what the recording holds against what the plans imply
(target: nothing lost).
"""
import os
import pathlib
import random
import statistics
import sys
import tempfile
import threading
import time

from benchio import write_results

ROOT = pathlib.Path(__file__).resolve().parents[1]
REQUESTS = int(os.environ.get("COOP_BENCH_REQUESTS", "100"))
BURST = int(os.environ.get("COOP_BENCH_BURST", "60"))
SCENARIOS = ["demo", "seed_example1", "seed_example2", "seed_example3"]


def rss_mb(pid: int) -> float:
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def run(scenarios, requests, progress_every=20, extra_nodes=()):
    """Start the nodes (planner, dynamics, and ``extra_nodes`` such as
    "scene"), send ``requests`` calls round robin over ``scenarios``; returns
    latencies per scenario, failures, RSS (MB) of each node after the warm-up
    and at the end."""
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 100)))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from coop_bringup.processes import NodeProcess
    from coop_dynamics import names
    from coop_dynamics.qos import SUMMARIES
    from coop_msgs.msg import ClosedChainDynamics
    from coop_msgs.srv import PlanTransfer

    logs = pathlib.Path(tempfile.mkdtemp(prefix="coop_bench_"))
    nodes = {"planner": NodeProcess("planner", logs), "dynamics": NodeProcess("dynamics", logs)}
    nodes.update({n: NodeProcess(n, logs) for n in extra_nodes})
    for p in nodes.values():
        p.wait_for("ready:")
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("coop_bench_client", context=ctx)
    arrived, lock = {}, threading.Lock()

    def on_dyn(m):
        with lock:
            arrived.setdefault(m.plan_id, time.perf_counter())
    node.create_subscription(ClosedChainDynamics, names.DYNAMICS, on_dyn, SUMMARIES)
    client = node.create_client(PlanTransfer, names.PLAN_SERVICE)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    threading.Thread(target=ex.spin, daemon=True).start()
    assert client.wait_for_service(timeout_sec=30)
    failures = []

    def one(scenario, seed):
        t0 = time.perf_counter()
        fut = client.call_async(PlanTransfer.Request(scenario=scenario, seed=seed))
        while not fut.done():
            time.sleep(0.001)
        res = fut.result()
        if not res.success:
            failures.append(f"{scenario}: {res.message}")
            return None
        while True:
            with lock:
                if res.plan_id in arrived:
                    return arrived.pop(res.plan_id) - t0
            if time.perf_counter() - t0 > 60:
                failures.append(f"{scenario}: no dynamics for {res.plan_id}")
                return None
            time.sleep(0.001)

    one(scenarios[0], 0)                             # warm-up
    rss0 = {n: rss_mb(p.proc.pid) for n, p in nodes.items()}
    lat = {s: [] for s in scenarios}
    for i in range(requests):
        s = scenarios[i % len(scenarios)]
        x = one(s, i)
        if x is not None:
            lat[s].append(x)
        if (i + 1) % progress_every == 0:
            print(f"  {i + 1}/{requests} requests", flush=True)
    rss1 = {n: rss_mb(p.proc.pid) for n, p in nodes.items()}
    ex.shutdown()
    node.destroy_node()
    ctx.try_shutdown()
    for p in nodes.values():
        p.stop()
    return lat, failures, rss0, rss1


def quantile(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else float("nan")


def main():
    lat, failures, rss0, rss1 = run(SCENARIOS, REQUESTS)
    rows = []
    for s, xs in lat.items():
        rows.append({"scenario": s, "requests": len(xs), "latency_p50_s": statistics.median(xs),
                     "latency_p95_s": quantile(xs, 0.95),
                     **{f"{n}_rss_mb_start": rss0[n] for n in rss0}, **{f"{n}_rss_mb_end": rss1[n] for n in rss1}})
    print(f"{'scenario':<16}{'requests':>9}{'p50 s':>8}{'p95 s':>8}")
    for r in rows:
        print(f"{r['scenario']:<16}{r['requests']:>9}{r['latency_p50_s']:>8.3f}{r['latency_p95_s']:>8.3f}")
    print("resident memory (MB) after warm-up -> after all requests: "
          + ", ".join(f"{n} {rss0[n]:.1f} -> {rss1[n]:.1f}" for n in rss0))
    print(f"failures: {len(failures)}" + "".join(f"\n  {f}" for f in failures[:10]))
    from coop_bringup import burst
    b = burst.run(BURST)
    rows.append({"scenario": "burst", "requests": b.requests, "plans": b.plans, "refused": b.refused,
                 "stream_messages_expected": b.expected_messages, "stream_messages_recorded": b.recorded_messages,
                 "stream_messages_lost": b.lost_messages, "plans_missing_dynamics": len(b.missing_dynamics),
                 "plans_missing_trajectories": len(b.missing_trajectories), "burst_duration_s": b.duration_s})
    print(f"burst: {b.requests} requests, {b.plans} plans, {b.expected_messages} stream messages expected, "
          f"{b.recorded_messages} recorded, {b.lost_messages} lost, {len(b.missing_dynamics)} plans without "
          f"dynamics, in {b.duration_s:.1f} s")
    write_results("pipeline", rows)
    return 1 if failures or b.lost_messages or b.missing_dynamics or b.missing_trajectories else 0


if __name__ == "__main__":
    sys.exit(main())
