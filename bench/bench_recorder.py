"""Recording throughput (issue 6): how many messages per second (and MB/s)
the recorder takes without drops, and its CPU share during a demo run.

1. A publisher process sends COUNT JointState messages (12 joints, the size
   of the suite's per-sample streams) at a target rate to a reliable topic
   with a deep queue; the recorder records it; the bag is read back and the
   recorded count compared with the published one.
2. The demo pipeline (coop_bringup.demo, default requests) with the
   recorder's CPU time (utime + stime from /proc) over the run's wall time.
Writes bench/results/recorder.json.
"""
import os
import pathlib
import random
import subprocess
import sys
import tempfile
import time

from benchio import write_results

ROOT = pathlib.Path(__file__).resolve().parents[1]
RATES = [1000, 5000, 20000, 0]        # messages/s; 0 = as fast as the publisher can
COUNT = 5000

PUBLISHER = r"""
import sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
rate, count = float(sys.argv[1]), int(sys.argv[2])
rclpy.init()
n = rclpy.create_node("coop_bench_publisher")
pub = n.create_publisher(JointState, "/coop_bench/stream", QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))
while pub.get_subscription_count() == 0:
    time.sleep(0.05)
time.sleep(1.0)
names = [f"j{i}" for i in range(12)]
t0 = time.perf_counter()
for k in range(count):
    m = JointState(name=names, position=[0.1 * k] * 12, velocity=[0.2] * 12, effort=[0.3] * 12)
    m.header.stamp.sec = k
    pub.publish(m)
    if rate > 0:
        due = t0 + (k + 1) / rate
        while time.perf_counter() < due:
            pass
elapsed = time.perf_counter() - t0
print(f"published {count} in {elapsed:.3f}", flush=True)
time.sleep(2.0)
"""


def cpu_s(pid: int) -> float:
    f = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


def throughput(rate: int, tmp: pathlib.Path):
    from coop_bringup.processes import NodeProcess
    from coop_record.reading import raw_messages
    name = f"rate{rate}"
    rec = NodeProcess("recorder", tmp, ["-p", f"output_dir:={tmp}", "-p", f"bag_name:={name}",
                                        "-p", "include:=['/coop_bench/.*']"])
    rec.wait_for("ready:")
    pub = subprocess.run([sys.executable, "-c", PUBLISHER, str(rate), str(COUNT)], capture_output=True, text=True,
                         timeout=300)
    elapsed = float(pub.stdout.split()[-1])
    cpu = cpu_s(rec.proc.pid)
    rec.stop()
    msgs = list(raw_messages(tmp / name))
    size = sum(len(m[3]) for m in msgs)
    return {"target_rate": rate or None, "published": COUNT, "recorded": len(msgs), "dropped": COUNT - len(msgs),
            "publish_rate": COUNT / elapsed, "mb_per_s": size / elapsed / 1e6, "message_bytes": size / max(len(msgs), 1),
            "recorder_cpu_s": cpu}


def main():
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 100)))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="coop_bench_rec_"))
    rows = [throughput(r, tmp) for r in RATES]
    print(f"{'target msg/s':>13}{'achieved':>10}{'recorded':>10}{'dropped':>9}{'MB/s':>8}")
    for r in rows:
        print(f"{r['target_rate'] or 'max':>13}{r['publish_rate']:>10.0f}{r['recorded']:>10}{r['dropped']:>9}"
              f"{r['mb_per_s']:>8.2f}")
    # CPU share of the recorder during a demo run
    from coop_bringup import demo
    cpu = {}
    t0 = time.perf_counter()
    res = demo.run(runs_dir=tmp / "runs", out=lambda *_: None,
                   before_stop=lambda procs: cpu.update({n: cpu_s(p.proc.pid) for n, p in procs.items()},
                                                        wall=time.perf_counter() - t0))
    demo_row = {"demo_wall_s": cpu["wall"], "recorder_cpu_s": cpu["recorder"],
                "recorder_cpu_share": cpu["recorder"] / cpu["wall"],
                "planner_cpu_s": cpu["planner"], "dynamics_cpu_s": cpu["dynamics"],
                "bag_mb": sum(f.stat().st_size for f in res["bag"].glob("*.mcap")) / 1e6}
    print(f"demo run: {demo_row['demo_wall_s']:.1f} s wall; recorder CPU {demo_row['recorder_cpu_s']:.2f} s "
          f"({100 * demo_row['recorder_cpu_share']:.1f} % of one core), planner {demo_row['planner_cpu_s']:.2f} s, "
          f"dynamics {demo_row['dynamics_cpu_s']:.2f} s; bag {demo_row['bag_mb']:.2f} MB")
    write_results("recorder", {"throughput": rows, "demo": demo_row})


if __name__ == "__main__":
    sys.exit(main())
