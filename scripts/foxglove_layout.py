"""Write the suite's Foxglove layout, docs/foxglove/coop_layout.json, with
Foxglove's own SDK (foxglove.layouts): a 3D panel in frame `world` with the
scene topics and the workcell's URDF from /robot_description posed by
/joint_states; plots of the demo arms' planned torques and grasp forces; the
plan summaries and the simulation's tracking as raw messages.

    python scripts/foxglove_layout.py [--check]   # --check: fail if the committed file differs
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

from foxglove import layouts as L
from coop_dynamics import names

OUT = pathlib.Path(__file__).resolve().parents[1] / "docs" / "foxglove" / "coop_layout.json"


def layout() -> L.Layout:
    three_d = L.ThreeDeePanel(title="workcell", config=L.ThreeDeeConfig(
        fixed_frame="world", follow_mode="follow-none",
        topics={names.SCENE_LIVE: L.BaseRendererRosMarkerTopicSettings(visible=True),
                names.SCENE_PLAN: L.BaseRendererRosMarkerTopicSettings(visible=True)},
        layers={"urdf": L.BaseRendererUrdfLayerSettings(
            visible=True, layer_id="foxglove.Urdf", label="workcell (URDF)", source_type="topic",
            topic=names.ROBOT_DESCRIPTION, control_mode="jointStates", joint_states_topic=names.JOINT_STATES,
            opacity=0.6)}))
    torques = L.PlotPanel(title="planned torques, left arm (N.m)", config=L.PlotConfig(paths=[
        L.PlotSeries(value=f"{names.arm_stream('left', 'joint_states')}.effort[{j}]", label=f"left_joint{j + 1}",
                     timestamp_method="headerStamp", enabled=True) for j in range(3)]))
    forces = L.PlotPanel(title="grasp forces (N)", config=L.PlotConfig(paths=[
        L.PlotSeries(value=f"{names.arm_stream(arm, 'grasp_wrench')}.wrench.force.{c}", label=f"{arm} f{c}",
                     timestamp_method="headerStamp", enabled=True)
        for arm in ("left", "right") for c in ("x", "y")]))
    summary = L.RawMessagesPanel(title="plan summary", config=L.RawMessagesConfig(topic_path=names.PLAN_SUMMARY))
    tracking = L.RawMessagesPanel(title="simulated tracking", config=L.RawMessagesConfig(topic_path=names.SIM_TRACKING))
    right = L.SplitContainer(direction="column", items=[
        L.SplitItem(proportion=1, content=torques), L.SplitItem(proportion=1, content=forces),
        L.SplitItem(proportion=1, content=summary), L.SplitItem(proportion=1, content=tracking)])
    return L.Layout(content=L.SplitContainer(direction="row", items=[
        L.SplitItem(proportion=2, content=three_d), L.SplitItem(proportion=1, content=right)]))


def text() -> str:
    return json.dumps(json.loads(layout().to_json()), indent=1, sort_keys=True) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    if args.check:
        if not OUT.is_file() or OUT.read_text() != text():
            print(f"{OUT} is not what scripts/foxglove_layout.py writes: run it", file=sys.stderr)
            return 1
        return 0
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(text())
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
