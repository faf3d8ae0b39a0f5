"""python -m coop_study run STUDY.yaml --out DIR [--workers N | --ray auto|local|ADDRESS | --node]
python -m coop_study plot DIR

run: plan every variant of a study (resuming: the variants already in DIR are
kept), rows into DIR/results.parquet; plot: maps and summary.md of DIR.
Exit status 2 with a one-line reason for a bad study file or folder."""
from __future__ import annotations

import argparse
import os
import sys

from coop_dynamics import names
from coop_dynamics.loading import load_config
from coop_dynamics.system import ConfigError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m coop_study", description="Studies of many transfers")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="plan every variant of a study")
    r.add_argument("study", help="study file (config/studies/*.yaml)")
    r.add_argument("--out", required=True, help="output folder (resumed if it holds this study)")
    r.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local processes (default: the cores)")
    r.add_argument("--ray", default=None, help="plan on Ray: auto (a running cluster), local (start one here), "
                   "or a cluster address")
    r.add_argument("--num-cpus", type=int, default=None, help="with --ray local: the CPUs it may use")
    r.add_argument("--node", action="store_true", help="send each request to the running planning node "
                   f"({names.PLAN_SERVICE}) instead of planning in this process")
    r.add_argument("--config-dir", default=None)
    r.add_argument("--no-progress", action="store_true")
    r.add_argument("--flush-every", type=int, default=None, help="write finished rows every N (default 1: each as it finishes)")
    p = sub.add_parser("plot", help="maps and summary of a study's results")
    p.add_argument("folder")
    args = ap.parse_args(argv)
    try:
        if args.cmd == "plot":
            from .plot import plot
            for path in plot(args.folder):
                print(path)
            return 0
        from .run import run
        from .study import load_study
        config = load_config(args.config_dir)
        study = load_study(args.study, args.config_dir)
        backend = None
        if args.node:
            from .node_client import node_backend
            backend = node_backend
        if args.flush_every:
            from . import store
            store.FLUSH_ROWS = args.flush_every
        path = run(study, args.out, workers=args.workers, ray=args.ray, num_cpus=args.num_cpus, config=config,
                   progress=not args.no_progress, backend=backend)
        print(path)
        return 0
    except (ConfigError, FileNotFoundError) as e:
        print(f"coop_study: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
