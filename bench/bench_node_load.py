"""What the suite's nodes cost while nothing is asked of them, and what that
costs a plan: the five nodes (planning, dynamics, scene, simulation,
recorder; each its own process, this run's private domain, the
repository's parameters) start, settle, and then

1. idle: each node's CPU share (utime + stime from /proc over IDLE_S s of
   wall time; 100 % = one core) with no request at all;
2. plans: PLANS service calls per request in REQUESTS, GAP s apart (so the
   simulation has executed the previous plan and the other nodes are idle
   again), after one warm-up; the median of the planning node's own wall
   time and of the round trip.

Cases: the planning node alone (plans only), the five nodes of this tree,
and, given REV, the five nodes of revision REV (``git archive`` of its node
packages and its config/ into a temporary directory, imported first). The
cases alternate over ROUNDS rounds (the order flips each round), so that
they see the same machine load; per case the median over rounds. Writes
bench/results/node_load.json.

    python bench/bench_node_load.py [REV]
"""
from __future__ import annotations

import os
import pathlib
import platform
import random
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time

from coop_bringup.processes import NodeProcess
from coop_msgs.srv import PlanTransfer

from benchio import ROOT, write_results
from plan_client import PlanClient

NODES = ("planner", "dynamics", "scene", "sim", "recorder")
PACKAGES = ("coop_dynamics", "coop_planner", "coop_record", "coop_scene", "coop_sim")
REQUESTS = ("ur5_box_lift_turn", "demo")
IDLE_S, SETTLE_S, PLANS, GAP, ROUNDS = 20.0, 5.0, 5, 3.0, 2


def revision(rev: str, into: pathlib.Path) -> dict:
    """The environment that runs revision rev's nodes: its packages first on
    PYTHONPATH, its config/ (COOP_ROOT, so its parameters file too)."""
    archive = into / "rev.tar"
    paths = [f"ros2_ws/src/{p}/{p}" for p in PACKAGES] + ["config"]
    subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(archive), rev, *paths], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    path = os.pathsep.join(str(into / "ros2_ws" / "src" / p) for p in PACKAGES)
    return dict(os.environ, PYTHONPATH=os.pathsep.join([path, os.environ.get("PYTHONPATH", "")]),
                COOP_ROOT=str(into), COOP_CONFIG_DIR=str(into / "config"))


def cpu_s(pid: int) -> float:
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def call(client: PlanClient, scenario: str) -> tuple[float, float]:
    """(round trip s, the planning node's wall time s) of one plan."""
    trip, r = client.call(PlanTransfer.Request(scenario=scenario))
    assert r.success, r.message
    return trip, r.stats.wall_time


def run_case(nodes: tuple, env: dict, client) -> dict:
    """Start ``nodes``, measure idle CPU (all five only) and plans, stop them."""
    logs = pathlib.Path(tempfile.mkdtemp(prefix="coop_node_load_"))
    args = {"recorder": ["-p", f"output_dir:={logs}"]}
    procs = {n: NodeProcess(n, logs, args.get(n, ()), env=env) for n in nodes}
    out = {}
    try:
        for p in procs.values():
            p.wait_for("ready", timeout=300)
        assert client.wait(60), "no planning node"
        time.sleep(SETTLE_S)
        if len(nodes) > 1:
            c0, w0 = {n: cpu_s(p.proc.pid) for n, p in procs.items()}, time.monotonic()
            time.sleep(IDLE_S)
            wall = time.monotonic() - w0
            out["idle_cpu"] = {n: (cpu_s(p.proc.pid) - c0[n]) / wall for n, p in procs.items()}
        for scenario in REQUESTS:
            call(client, scenario)                                   # warm-up
            trips = []
            for _ in range(PLANS):
                time.sleep(GAP)
                trips.append(call(client, scenario))
            out[scenario] = {"round_trip_s": statistics.median(t for t, _ in trips),
                             "plan_s": statistics.median(w for _, w in trips)}
    finally:
        for p in procs.values():
            p.stop()
    return out


def merged(results: list[dict]) -> dict:
    """Per case the median over rounds of every number."""
    first = results[0]
    return {k: ({n: statistics.median(r[k][n] for r in results) for n in first[k]}) for k in first}


def main(argv: list[str]) -> int:
    rev = argv[1] if len(argv) > 1 else None
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 100)))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.setdefault("COOP_ROOT", str(ROOT))
    this = dict(os.environ)
    cases = {"planner alone": (("planner",), this), "all nodes": (NODES, this)}
    tmp = tempfile.TemporaryDirectory(prefix="coop_node_load_rev_")
    if rev:
        cases[f"all nodes at {rev}"] = (NODES, revision(rev, pathlib.Path(tmp.name)))
    client = PlanClient("bench_node_load")
    runs = {c: [] for c in cases}
    try:
        for k in range(ROUNDS):
            for case in (list(cases) if k % 2 == 0 else list(cases)[::-1]):
                nodes, env = cases[case]
                runs[case].append(run_case(nodes, env, client))
                print(f"round {k + 1} {case}: {runs[case][-1]}", flush=True)
    finally:
        client.close()
        tmp.cleanup()
    rows = [{"case": c, **merged(r)} for c, r in runs.items()]
    for r in rows:
        idle = r.get("idle_cpu")
        print(f"{r['case']:24s} " + (" ".join(f"{n} {100 * v:.0f} %" for n, v in idle.items()) + "  " if idle else "")
              + "  ".join(f"{s} {r[s]['plan_s']:.3f} s" for s in REQUESTS), flush=True)
    write_results("node_load", {"machine": platform.node(), "cpus": os.cpu_count(), "rev": rev,
                                "idle_s": IDLE_S, "plans": PLANS, "gap_s": GAP, "rounds": ROUNDS, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
