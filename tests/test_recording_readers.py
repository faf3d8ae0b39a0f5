"""Recordings read by readers nobody here wrote, strict ones included:
Foxglove's own ROS 2 decoders (the JavaScript libraries the app uses, pinned
in tests/foxglove, installed by `make test` with npm ci), rosbags with no
type store of its own, and mcap-ros2-support. Every message of a `make demo`
recording and of a recording with service events must decode, and decode to
what rclpy itself deserialises from the same bytes."""
import json
import math
import os
import shutil
import subprocess
import sys
import time
from collections import Counter

import numpy as np
import pytest
import yaml
from rclpy.serialization import deserialize_message

from coop_dynamics import names
from coop_record.reading import raw_messages
from coop_record.recorder import message_class
from conftest import REPO, NodeProcess, wait_until

FOXGLOVE = REPO / "tests" / "foxglove"
OLD_RECORDING = REPO / "tests" / "data" / "recording_msg_headers_v1"


def foxglove_decode(mcap_file):
    """{topic: summary} and {(topic, sequence): value}, as Foxglove decodes the file."""
    node = shutil.which("node")
    if node is None or not (FOXGLOVE / "node_modules" / "@foxglove" / "rosmsg").is_dir():
        pytest.fail("Foxglove's decoders are not installed: this test needs Node.js >= 18 with npm "
                    "(Debian/Ubuntu: apt-get install nodejs npm), then `make setup` runs npm ci in tests/foxglove")
    r = subprocess.run([node, str(FOXGLOVE / "decode.mjs"), str(mcap_file)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    lines = [json.loads(line) for line in r.stdout.splitlines()]
    values = {(x["topic"], x["sequence"]): x["value"] for x in lines[:-1]}
    return lines[-1]["topics"], values


def plain(msg):
    """An rclpy message as nested dicts / lists of plain numbers and strings."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == "array" or isinstance(msg, np.ndarray):
        return [plain(x) for x in msg]
    if isinstance(msg, bytes):
        return list(msg)
    if isinstance(msg, (np.floating, np.integer)):
        return msg.item()
    return msg


def same(ours, theirs, path=""):
    """Assert that Foxglove's value equals rclpy's (exactly; non-finite numbers as their names)."""
    if isinstance(ours, dict):
        assert isinstance(theirs, dict) and set(ours) <= set(theirs), f"{path}: fields {set(ours) ^ set(theirs)}"
        for k in ours:
            same(ours[k], theirs[k], f"{path}.{k}")
    elif isinstance(ours, list):
        assert isinstance(theirs, list) and len(ours) == len(theirs), f"{path}: length"
        for i, (a, b) in enumerate(zip(ours, theirs)):
            same(a, b, f"{path}[{i}]")
    elif isinstance(ours, float) and not math.isfinite(ours):
        assert theirs == {"nan": "NaN", "inf": "Infinity", "-inf": "-Infinity"}[str(ours)], path
    elif isinstance(ours, bool):
        assert theirs is ours, path
    elif isinstance(ours, int) and isinstance(theirs, str):          # 64-bit integers come as bigints
        assert int(theirs) == ours, path
    else:
        assert theirs == ours, f"{path}: {theirs!r} != {ours!r}"


def expected_counts(bag):
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}


def check_foxglove_decodes_everything(bag):
    mcap_file = next(bag.glob("*.mcap"))
    topics, values = foxglove_decode(mcap_file)
    failing = {t: e["error"] for t, e in topics.items() if e["failed"] or e["error"]}
    assert not failing, f"Foxglove cannot decode: {failing}"
    counts = {t: e["decoded"] for t, e in topics.items()}
    assert counts == expected_counts(bag)
    seq = Counter()                   # the recorder numbers each topic's messages from 0
    for topic, msgtype, _, data, _ in raw_messages(bag):
        msg = deserialize_message(data, message_class(msgtype))
        same(plain(msg), values[(topic, seq[topic])], topic)
        seq[topic] += 1
    assert sum(seq.values()) == sum(counts.values())
    return counts


def check_rosbags_reads_everything(bag):
    """rosbags (its AnyReader, no type store of its own: the bag's definitions
    only, type hashes checked against metadata.yaml)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys.msg import normalize_msgtype
    counts = Counter()
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            # rosbags files a service's types under pkg/srv/msg/X (its own normalisation)
            name = normalize_msgtype(conn.msgtype) if "/srv/" in conn.msgtype else conn.msgtype
            assert reader.deserialize(raw, name) is not None
            counts[conn.topic] += 1
    assert dict(counts) == {k: v for k, v in expected_counts(bag).items() if v}


def check_mcap_ros2_reads_everything(bag):
    """mcap-ros2-support decodes every message but those of the service event
    and action feedback types, whose names it refuses (it checks a root name
    against rosidl's rule for .msg names, which generated types break: the
    README's reader note); a change of that shows here."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    counts, refused = Counter(), {}
    factory = DecoderFactory()
    with open(next(bag.glob("*.mcap")), "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            try:
                msg = factory.decoder_for(channel.message_encoding, schema)(message.data)
            except Exception as e:
                refused[channel.topic] = (schema.name, f"{type(e).__name__}: {e}")
                continue
            assert msg is not None
            counts[channel.topic] += 1
    generated = ("_Event", "_FeedbackMessage")
    for topic, (name, error) in refused.items():
        assert name.endswith(generated) and "invalid message name" in error, (topic, error)
    expected = {k: v for k, v in expected_counts(bag).items() if v}
    assert dict(counts) == {k: v for k, v in expected.items() if k not in refused}


@pytest.fixture(scope="module")
def service_recording(tmp_path_factory, ros_client):
    """A recording with the service's events (a plan and a refused request)
    and the action's feedback and status."""
    from coop_bringup import actions
    from coop_msgs.action import PlanTransfer as PlanTransferAction
    from coop_msgs.srv import PlanTransfer
    from rclpy.action import ActionClient
    tmp = tmp_path_factory.mktemp("srvrec")
    rec = NodeProcess("coop_record.recorder", tmp, "-p", f"output_dir:={tmp}", "-p", "bag_name:=srv")
    planner = NodeProcess("coop_planner.node", tmp)
    try:
        rec.wait_for("ready:")
        planner.wait_for("ready:")
        rec.wait_for(f"recording {names.PLAN_SERVICE}/_service_event", 30)
        client = ros_client.create_client(PlanTransfer, names.PLAN_SERVICE)
        assert client.wait_for_service(timeout_sec=20)
        for req in (PlanTransfer.Request(scenario="seed_example2", max_iterations=3),
                    PlanTransfer.Request(scenario="no_such_scenario")):
            fut = client.call_async(req)
            assert wait_until(fut.done, 60)
        action = ActionClient(ros_client, PlanTransferAction, names.PLAN_SERVICE)
        assert action.wait_for_server(timeout_sec=20)
        send = actions.send_goal(ros_client, action, PlanTransferAction.Goal(scenario="seed_example1",
                                                                             max_iterations=3))
        assert wait_until(send.done, 20) and send.result().accepted
        res = actions.get_result(ros_client, send.result())
        assert wait_until(res.done, 60)
        rec.wait_for(f"recording {names.PLAN_SERVICE}/_action/feedback", 20)
        time.sleep(1.5)                            # the recorder's queues drain
    finally:
        planner.stop()
        rec.stop()
    return tmp / "srv"


def test_foxglove_decodes_every_message_of_the_demo(demo_run):
    counts = check_foxglove_decodes_everything(demo_run["bag"])
    for topic in ("/coop/closed_chain_dynamics", "/coop/plan_summary", "/coop/left/joint_trajectory",
                  "/coop/left/joint_states", "/coop/object/wrench", "/coop/object_path",
                  f"{names.PLAN_SERVICE}/_action/feedback", f"{names.PLAN_SERVICE}/_action/status"):
        assert counts[topic] > 0, topic


def test_foxglove_decodes_service_events_and_action_feedback(service_recording):
    counts = check_foxglove_decodes_everything(service_recording)
    assert counts[f"{names.PLAN_SERVICE}/_service_event"] >= 4       # request + response, twice
    assert counts[f"{names.PLAN_SERVICE}/_action/feedback"] >= 1


@pytest.mark.parametrize("check", [check_rosbags_reads_everything, check_mcap_ros2_reads_everything])
def test_python_readers_decode_every_message(demo_run, service_recording, check):
    check(demo_run["bag"])
    check(service_recording)


def test_standard_schemas_are_byte_for_byte_what_rosbag2_writes():
    """rosbag2's rule, spelled out here from the installed .msg files: the
    root's text, then each dependency (sorted, depth first, once) after a
    line of 80 '=' and 'MSG: ' + its name as the field lines write it."""
    from ament_index_python.packages import get_package_share_directory
    from coop_record.definitions import full_definition

    def msg(pkg, name):
        return (os.path.join(get_package_share_directory(pkg), "msg", f"{name}.msg"))

    def text(pkg, name):
        with open(msg(pkg, name)) as f:
            return f.read()
    sep = "\n" + "=" * 80 + "\nMSG: "
    header = text("std_msgs", "Header") + sep + "builtin_interfaces/Time\n" + text("builtin_interfaces", "Time")
    assert full_definition("sensor_msgs/msg/JointState") == (
        text("sensor_msgs", "JointState") + sep + "std_msgs/Header\n" + header)
    assert full_definition("trajectory_msgs/msg/JointTrajectory") == (
        text("trajectory_msgs", "JointTrajectory") + sep + "std_msgs/Header\n" + header
        + sep + "trajectory_msgs/JointTrajectoryPoint\n" + text("trajectory_msgs", "JointTrajectoryPoint")
        + sep + "builtin_interfaces/Duration\n" + text("builtin_interfaces", "Duration"))
    wrench = (text("geometry_msgs", "WrenchStamped") + sep + "geometry_msgs/Wrench\n" + text("geometry_msgs", "Wrench")
              + sep + "geometry_msgs/Vector3\n" + text("geometry_msgs", "Vector3")
              + sep + "std_msgs/Header\n" + header)
    assert full_definition("geometry_msgs/msg/WrenchStamped") == wrench


def test_a_recording_from_before_the_schema_change_still_reads(tmp_path):
    """tests/data/recording_msg_headers_v1 was recorded by the recorder that
    headed dependencies 'MSG: pkg/msg/Type' (files in users' hands): the
    suite's reader, report and replay still take it."""
    from coop_record.reading import decoded
    from mcap.reader import make_reader
    with open(next(OLD_RECORDING.glob("*.mcap")), "rb") as f:
        schemas = make_reader(f).get_summary().schemas.values()
    assert any("MSG: std_msgs/msg/Header" in s.data.decode() for s in schemas)      # really the old form
    got = Counter(t for t, _, _ in decoded(OLD_RECORDING, {"/coop/closed_chain_dynamics", "/coop/plan_summary",
                                                           "/coop/arm1/joint_states"}))
    assert got["/coop/closed_chain_dynamics"] == got["/coop/plan_summary"] == 1 and got["/coop/arm1/joint_states"] > 5
    r = subprocess.run([sys.executable, "-m", "coop_record.report", str(OLD_RECORDING), "--output", str(tmp_path / "rep")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "rep" / "summary.md").read_text().count("| plan-") == 1
    r = subprocess.run([sys.executable, "-m", "coop_record.replay", str(OLD_RECORDING), "--rate", "20",
                        "--hold", "0"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "done" in r.stdout, r.stderr
