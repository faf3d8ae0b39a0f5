"""Build the models and compiled evaluators of every configured system
(``Planner.prepare``), so that the first start of a planning node loads
them from the disk cache instead of compiling (``make setup`` runs it):

    python -m coop_planner.prepare [CONFIG_DIR]    (default: $COOP_CONFIG_DIR or the repository's config/)
"""
from __future__ import annotations

import pathlib
import sys
import time

from coop_dynamics import symbolic
from coop_dynamics.loading import default_config_dir, load_config

from .planner import Planner


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    config = pathlib.Path(argv[0]) if argv else default_config_dir()
    t = time.perf_counter()
    Planner(load_config(config)).prepare()
    print(f"compiled evaluators of {config} ready in {symbolic.cache_dir()} ({time.perf_counter() - t:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
