"""What the 3D scene costs (coop_scene): building one MarkerArray per preset
(live, and a plan's with its path and force arrows; median of 50, and its
size on the wire), and the pipeline's latency (request -> closed-chain
dynamics) with and without the scene node running, side by side in one run
(alternating A B A B, 16 requests each), plus the share of a `make demo`
recording the scene topics take. Writes bench/results/scene.json.

    python bench/bench_scene.py [recording]   # recording: a make demo bag for the size share
"""
from __future__ import annotations

import pathlib
import statistics
import sys
import time

import numpy as np
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from bench_pipeline import SCENARIOS, run
from benchio import write_results
from coop_dynamics import names
from coop_dynamics.model import build_chain
from coop_dynamics.loading import load_config
from coop_scene.markers import scene

ROOT = pathlib.Path(__file__).resolve().parents[1]


def build_rows(config):
    rows = []
    for name, system in sorted(config.systems.items()):
        chain = build_chain(system)
        Q = [np.zeros(am.n) + 0.3 for am in chain.arms]
        W = [(np.ones(6), np.ones(6)) for _ in chain.arms]
        path = np.zeros((100, 3))
        for kind, kw in (("live", {}), ("plan", {"path": path, "wrenches": W})):
            times = []
            for _ in range(50):
                t0 = time.perf_counter()
                msg = scene(chain, Q, Header(frame_id="world"), kind, **kw)
                times.append(time.perf_counter() - t0)
            rows.append({"system": name, "scene": kind, "markers": len(msg.markers) - 1,
                         "build_ms_median": 1e3 * statistics.median(times), "bytes": len(serialize_message(msg))})
    return rows


def share(bag) -> dict:
    from coop_record.reading import raw_messages
    sizes = {}
    for topic, _, _, data, _ in raw_messages(bag):
        sizes[topic] = sizes.get(topic, 0) + len(data)
    total = sum(sizes.values())
    sc = sum(v for k, v in sizes.items() if k in (names.SCENE_LIVE, names.SCENE_PLAN))
    return {"recording": str(bag), "message_bytes": total, "scene_bytes": sc, "scene_share": sc / total}


def main(argv) -> int:
    config = load_config(ROOT / "config")
    rows = build_rows(config)
    for r in rows:
        print(f"{r['system']:<16}{r['scene']:<6}{r['markers']:>5} markers {r['build_ms_median']:7.2f} ms "
              f"{r['bytes']:>7} B")
    lat = {"without": [], "with": []}
    for label in ("without", "with", "without", "with"):
        got, failures, _, _ = run(SCENARIOS, 16, extra_nodes=("scene",) if label == "with" else ())
        lat[label] += [x for xs in got.values() for x in xs]
        assert not failures, failures
    p50 = {k: statistics.median(v) for k, v in lat.items()}
    print(f"pipeline latency p50: without the scene node {p50['without']:.3f} s, with {p50['with']:.3f} s "
          f"(ratio {p50['with'] / p50['without']:.3f})")
    out = {"build": rows, "latency_p50_s": p50, "latency_ratio": p50["with"] / p50["without"],
           "requests_each": len(lat["with"])}
    if len(argv) > 1:
        out["recording"] = share(argv[1])
        print(f"scene topics: {100 * out['recording']['scene_share']:.1f} % of the recording's message bytes")
    write_results("scene", out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
