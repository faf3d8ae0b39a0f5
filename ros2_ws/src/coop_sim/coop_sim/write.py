"""Write a system's MuJoCo model to a file, to open it in MuJoCo's viewer.

    python -m coop_sim.write <system or scenario> [out.xml]
    python -m mujoco.viewer --mjcf=out.xml
"""
from __future__ import annotations

import argparse
import sys

from coop_dynamics.model import build_chain
from coop_dynamics.loading import load_config
from coop_dynamics.system import ConfigError

from .mjcf import mjcf


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Write the MJCF of a coop system")
    ap.add_argument("name", help="system name, or a scenario name (its system)")
    ap.add_argument("out", nargs="?", default=None, help="output file (default <system>.xml)")
    ap.add_argument("--config-dir", default=None)
    args = ap.parse_args(argv)
    try:
        config = load_config(args.config_dir)
    except ConfigError as e:
        print(f"coop_sim.write: {e}", file=sys.stderr)
        return 2
    name = config.scenarios[args.name].system if args.name in config.scenarios else args.name
    if name not in config.systems:
        print(f"coop_sim.write: no system or scenario {args.name!r}; systems: {', '.join(sorted(config.systems))}; "
              f"scenarios: {', '.join(sorted(config.scenarios))}", file=sys.stderr)
        return 2
    out = args.out or f"{name}.xml"
    with open(out, "w") as f:
        f.write(mjcf(build_chain(config.systems[name])))
    print(f"wrote {out}: open it with  python -m mujoco.viewer --mjcf={out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
