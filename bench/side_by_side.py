"""Planning time of this tree against another revision, side by side: two
worker processes, one importing this tree's planner and dynamics packages
and one a revision's (``git archive`` of their sources into a temporary
directory), plan the same requests alternately (the order flips every
round, after one warm-up plan each), so that both see the same machine
load. Per request: both medians of REPEATS wall times and of the
processes' CPU times (less sensitive to a shared machine's other tenants),
their ratios (base / this tree: above 1 is faster here), both T and both
costs (the criterion's value: T for minimum time) and their relative
differences.
Both load this tree's config/. A revision whose compiled-function source
differs builds its own functions on its warm-up (about a minute on URDF
arm pairs, cached under its own digests). Writes
bench/results/side_by_side.json (or --name's).

    python bench/side_by_side.py REV [--repeats N] [--name NAME] [SCENARIO[:CRITERION[:MODE]] ...]

--name NAME: write bench/results/NAME.json instead (a comparison the
README quotes beside another's).

The machines these run on are shared and noisy: compare the ratios of one
run, not the times of two runs.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time

from benchio import ROOT, write_results

REPEATS = 8
PACKAGES = ("coop_planner", "coop_dynamics")
DEFAULT_REQUESTS = ["demo", "seed_example1", "seed_example1_dynamic", "seed_example2", "seed_example3",
                    "seed_example1_around_post", "ur5_box_lift_turn", "baxter_box_transfer", "ur5_over_barrier"]


def worker() -> None:
    """Plan the requests read from stdin (JSON lines), answer each with its
    wall time and T; say "ready" once the planner is built."""
    from coop_dynamics.loading import load_config
    from coop_planner.planner import Planner, PlanRequest
    planner = Planner(load_config(ROOT / "config"))
    print("ready", flush=True)
    for line in sys.stdin:
        q = json.loads(line)
        request = PlanRequest(scenario=q["scenario"], criterion=q.get("criterion") or None, mode=q.get("mode") or None)
        t0, c0 = time.perf_counter(), time.process_time()
        plan = planner.plan(request)
        print(json.dumps({"dt": time.perf_counter() - t0, "cpu": time.process_time() - c0, "T": plan.T, "cost": plan.cost}), flush=True)


def sources(rev: str, into: pathlib.Path) -> pathlib.Path:
    """The packages' sources at revision rev, unpacked under ``into``; their src/ directory."""
    paths = [f"ros2_ws/src/{p}/{p}" for p in PACKAGES]
    archive = into / "base.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(archive), rev, *paths], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    return into / "ros2_ws" / "src"


def start(src: pathlib.Path) -> subprocess.Popen:
    path = os.pathsep.join(str(src / p) for p in PACKAGES)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([path, str(ROOT / "bench"), os.environ.get("PYTHONPATH", "")]))
    w = subprocess.Popen([sys.executable, __file__, "--worker"], env=env, stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    if w.stdout.readline().strip() != "ready":
        raise SystemExit(f"the worker on {src} did not start")
    return w


def ask(w: subprocess.Popen, request: dict) -> dict:
    w.stdin.write(json.dumps(request) + "\n")
    w.stdin.flush()
    line = w.stdout.readline()
    if not line:
        raise SystemExit(f"a worker stopped on {request}")
    return json.loads(line)


def compare(workers: dict, request: dict, repeats: int) -> dict:
    """One request planned alternately by both workers: the row."""
    for w in workers.values():
        ask(w, request)                                            # warm-up (and a first build)
    got = {k: [] for k in workers}
    for r in range(repeats):
        for k in (list(workers) if r % 2 == 0 else list(workers)[::-1]):
            got[k].append(ask(workers[k], request))
    med = {k: statistics.median(g["dt"] for g in v) for k, v in got.items()}
    cpu = {k: statistics.median(g["cpu"] for g in v) for k, v in got.items()}
    T = {k: v[-1]["T"] for k, v in got.items()}
    cost = {k: v[-1]["cost"] for k, v in got.items()}
    return {**request, "base_s": med["base"], "this_s": med["this"], "ratio": med["base"] / med["this"],
            "base_cpu_s": cpu["base"], "this_cpu_s": cpu["this"], "cpu_ratio": cpu["base"] / cpu["this"],
            "T_base": T["base"], "T_this": T["this"], "T_rel": (T["this"] - T["base"]) / T["base"],
            "cost_base": cost["base"], "cost_this": cost["this"],
            "cost_rel": (cost["this"] - cost["base"]) / cost["base"]}


def revision(rev: str) -> str:
    return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], check=True,
                          capture_output=True, text=True).stdout.strip()


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description="planning time side by side against a revision", usage=__doc__)
    parser.add_argument("rev")
    parser.add_argument("--repeats", type=int, default=REPEATS)
    parser.add_argument("--name", default="side_by_side")
    parser.add_argument("requests", nargs="*", default=[], metavar="SCENARIO[:CRITERION[:MODE]]")
    args = parser.parse_intermixed_args(argv)
    rev, repeats, name = args.rev, args.repeats, args.name
    requests = [dict(zip(("scenario", "criterion", "mode"), r.split(":"))) for r in args.requests or DEFAULT_REQUESTS]
    dirty = bool(subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--", "ros2_ws/src"],
                                capture_output=True, text=True).stdout.strip())
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        workers = {"base": start(sources(rev, pathlib.Path(tmp))), "this": start(ROOT / "ros2_ws" / "src")}
        try:
            for request in requests:
                row = compare(workers, request, repeats)
                rows.append(row)
                print(f"{row['scenario']:28s} {row.get('criterion') or '':12s} {row.get('mode') or '':9s} "
                      f"base {row['base_s']:.3f} s  "
                      f"this {row['this_s']:.3f} s  x{row['ratio']:.2f}  cpu x{row['cpu_ratio']:.2f}  "
                      f"T {row['T_base']:.10f} -> "
                      f"{row['T_this']:.10f} ({row['T_rel']:+.1e})  cost {row['cost_rel']:+.1e}", flush=True)
        finally:
            for w in workers.values():
                w.terminate()
    write_results(name, {"base": revision(rev), "this": revision("HEAD") + ("+changes" if dirty else ""),
                         "repeats": repeats, "rows": rows})


if __name__ == "__main__":
    worker() if sys.argv[1:] == ["--worker"] else main(sys.argv[1:])
