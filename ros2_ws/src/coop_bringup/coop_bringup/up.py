"""``make up``: the nodes in the foreground until Ctrl-C, on the ROS domain of
ROS_DOMAIN_ID (``--sim``, ``make up SIM=1``: with the MuJoCo simulation of the
arms); Ctrl-C stops them cleanly and closes the recording."""
from __future__ import annotations

import argparse
import datetime
import pathlib
import signal
import sys
import time

from coop_dynamics import names

from .processes import KEY_TOPICS, SIM_KEY_TOPICS, NodeProcess, wait_recorded


def main(argv=None):
    ap = argparse.ArgumentParser(description="Run the coop suite until Ctrl-C")
    ap.add_argument("--runs-dir", default="runs")
    ap.add_argument("--no-record", action="store_true")
    ap.add_argument("--sim", action="store_true", help="also run the MuJoCo simulation of the arms (coop_sim)")
    args = ap.parse_args(argv)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    runs = pathlib.Path(args.runs_dir).resolve()
    logs = runs / f"{stamp}_logs"
    logs.mkdir(parents=True, exist_ok=True)
    procs = []
    if not args.no_record:
        procs.append(NodeProcess("recorder", logs, ["-p", f"output_dir:={runs}", "-p", f"bag_name:={stamp}"]))
    procs += [NodeProcess("dynamics", logs), NodeProcess("planner", logs), NodeProcess("scene", logs)]
    if args.sim:
        procs.append(NodeProcess("sim", logs))
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    try:
        for p in procs:
            p.wait_for("ready:")
        if not args.no_record:
            wait_recorded(procs[0], KEY_TOPICS + (SIM_KEY_TOPICS if args.sim else ()))
        print(f"coop is up (logs: {logs}{'' if args.no_record else f', recording: {runs / stamp}'}); "
              "call it from another shell after `source env.sh`, e.g.\n"
              f"  ros2 service call {names.PLAN_SERVICE} coop_msgs/srv/PlanTransfer '{{}}'\n"
              "Ctrl-C stops it.", flush=True)
        while all(p.proc.poll() is None for p in procs):
            time.sleep(0.2)
        dead = [p.name for p in procs if p.proc.poll() is not None]
        print(f"coop: {', '.join(dead)} exited; stopping the rest", file=sys.stderr)
        status = 1
    except KeyboardInterrupt:
        status = 0
    except (RuntimeError, TimeoutError) as e:
        print(f"coop: {e}", file=sys.stderr)
        status = 1
    # a second Ctrl-C or SIGTERM must not interrupt the shutdown (and orphan the nodes)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, lambda *_: None)
    for p in reversed(procs):          # the recorder last, so it sees everything
        p.stop()
    print(f"coop stopped{'' if args.no_record else f'; recording: {runs / stamp}'}")
    return status


if __name__ == "__main__":
    sys.exit(main())
