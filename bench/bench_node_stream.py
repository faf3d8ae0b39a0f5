"""Benchmark of the planning node's answer time under a joint-state stream:
the node (its own process, this run's private domain) plans presets through
its service, without joint states and with a robot's stream (another
process publishing the arms' joint states at RATE Hz, as the simulation
does at 250 Hz). Per preset and case the median of REPEATS round trips
(client side) and of the planner's own wall time, after one warm-up.
Writes bench/results/node_stream.json.

    python bench/bench_node_stream.py
"""
from __future__ import annotations

import os
import pathlib
import platform
import statistics
import subprocess
import sys
import time

from coop_msgs.srv import PlanTransfer

from benchio import write_results
from plan_client import PlanClient

ROOT = pathlib.Path(__file__).resolve().parents[1]
RATE = 250.0
REPEATS = 6
SCENARIOS = ["demo", "seed_example2", "vertical_3r_time_torque"]

STREAM = """
import sys, time, rclpy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node("bench_joint_state_stream")
pub = node.create_publisher(JointState, "/joint_states", 10)
msg = JointState(name=sys.argv[1].split(","), position=[float(x) for x in sys.argv[2].split(",")])
msg.velocity = [0.0] * len(msg.position)
period, nxt = 1.0 / float(sys.argv[3]), time.monotonic()
while rclpy.ok():
    msg.header.stamp = node.get_clock().now().to_msg()
    pub.publish(msg)
    nxt += period
    time.sleep(max(0.0, nxt - time.monotonic()))
"""


def env() -> dict:
    out = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", COOP_CONFIG_DIR=str(ROOT / "config"),
               PYTHONUNBUFFERED="1")
    out.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 100 + 1))
    return out


def measure(client, scenario: str) -> dict:
    client.call(PlanTransfer.Request(scenario=scenario))                    # warm-up
    trips, walls = [], []
    for _ in range(REPEATS):
        dt, r = client.call(PlanTransfer.Request(scenario=scenario))
        assert r.success, r.message
        trips.append(dt)
        walls.append(r.stats.wall_time)
    return {"round_trip_s": statistics.median(trips), "planner_wall_s": statistics.median(walls),
            "T": r.transfer_time}


def main() -> int:
    e = env()
    os.environ.update({k: v for k, v in e.items() if k.startswith("ROS_")})
    node_proc = subprocess.Popen([sys.executable, "-m", "coop_planner.node"], env=e, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.STDOUT)
    client = PlanClient("bench_node_stream")
    stream = None
    try:
        assert client.wait(120), "no planning node"
        rows = []
        for case in ("no stream", f"{RATE:g} Hz stream"):
            if case != "no stream":
                _, r = client.call(PlanTransfer.Request(scenario="demo"))
                joints = [n for t in r.trajectories for n in t.joint_names]
                q = [str(x) for t in r.trajectories for x in t.points[0].positions]
                stream = subprocess.Popen([sys.executable, "-c", STREAM, ",".join(joints), ",".join(q), str(RATE)],
                                          env=e)
                time.sleep(2.0)
            for scenario in SCENARIOS:
                row = {"scenario": scenario, "case": case, **measure(client, scenario)}
                rows.append(row)
                print(f"{scenario:26s} {case:16s} round trip {row['round_trip_s']:.3f} s  planner "
                      f"{row['planner_wall_s']:.3f} s", flush=True)
    finally:
        if stream is not None:
            stream.terminate()
        node_proc.terminate()
        node_proc.wait(10)
        client.close()
    write_results("node_stream", {"machine": platform.node(), "cpus": os.cpu_count(), "rate_hz": RATE,
                                  "repeats": REPEATS, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
