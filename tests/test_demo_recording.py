"""The demo pipeline (the same code `make demo` runs, smaller budget) and its
recording, read back by readers nobody here wrote (rosbags, mcap,
mcap-ros2-support); a recorder killed with SIGKILL; damaged files."""
import signal
import subprocess
import sys
import time
from collections import Counter

import pytest
import yaml

from coop_dynamics import names
from coop_bringup import demo
from coop_bringup.processes import NodeProcess
from conftest import wait_until


def test_demo_pipeline_plans_computes_and_reports(demo_run):
    rows = demo_run["rows"]
    assert [(r["scenario"], r["criterion"]) for r in rows] == demo.DEFAULT_REQUESTS
    for r in rows:
        assert r["result"].success and r["dynamics"].status == 0
        assert r["dynamics"].plan_id == r["result"].plan_id
    # dynamic plans respect their torque limits, on the dynamics node's own computation
    for r in rows:
        if r["scenario"] != "seed_example1":         # the kinematic one may overload, and says so
            assert r["dynamics"].feasible and r["dynamics"].max_abs_effort_ratio <= 1 + 1e-9
    text = demo.table(rows)
    assert "demo" in text and "seed_example1" in text and "ur5_box_lift_turn" in text
    report = demo_run["report"]
    n = len(demo.DEFAULT_REQUESTS) + len(demo_run["saturation"])
    assert report.is_file() and report.read_text().count("| plan-") == n
    pngs = sorted(p.name for p in report.parent.rglob("*.png"))
    assert pngs.count("torques.png") == n and pngs.count("path_and_arms.png") == n
    assert pngs.count("simulated.png") == n                  # every plan executed by the simulation
    gifs = list(report.parent.rglob("animation.gif"))
    assert len(gifs) == n and all(g.read_bytes()[:6] == b"GIF89a" for g in gifs)


def test_demo_plans_are_executed_by_the_simulation(demo_run):
    """Every plan tracked by the simulated arms; the thesis's saturation case
    (seed example 1, dynamic) tracks under its own load distribution and
    leaves its path under the torque-optimal rule's clipped torques."""
    for r in demo_run["rows"]:
        tr = r["tracking"]
        assert tr.status == 0 and tr.plan_id == r["result"].plan_id and tr.steps > 0
        if r["scenario"] != "seed_example1":
            assert tr.max_object_position_error < 0.5e-3 and tr.saturated_steps == 0
        else:                                   # kinematic: beyond the torque limits
            assert tr.max_object_position_error > 10e-3 and tr.saturated_steps > 0
    sat = {(r["pd"] == 0.0, r["tracking"].feed_forward): r["tracking"] for r in demo_run["saturation"]}
    assert set(sat) == {(False, "torque_qp"), (False, "torque_optimal"), (True, "torque_qp"),
                        (True, "torque_optimal")}
    assert sat[False, "torque_qp"].max_object_position_error < 0.5e-3
    assert sat[False, "torque_optimal"].saturated_steps > 1.5 * sat[False, "torque_qp"].saturated_steps
    assert sat[True, "torque_qp"].saturated_steps == 0
    assert sat[True, "torque_optimal"].max_object_position_error > 5 * sat[True, "torque_qp"].max_object_position_error


def test_bag_layout_and_metadata(demo_run):
    bag = demo_run["bag"]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap" and meta["version"] == 9
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    for name in ("/coop/left/joint_trajectory", "/coop/right/joint_trajectory", "/coop/object_path",
                 "/coop/plan_summary", "/coop/closed_chain_dynamics", "/coop/left/joint_states",
                 "/coop/object/wrench", "/rosout", "/parameter_events",
                 f"{names.PLAN_SERVICE}/_action/feedback", f"{names.PLAN_SERVICE}/_action/status"):
        assert name in topics, name
    latched = topics["/coop/plan_summary"]["topic_metadata"]["offered_qos_profiles"][0]
    assert latched["durability"] == "transient_local"
    assert (bag / meta["relative_file_paths"][0]).is_file()


def test_rosbags_reads_every_message_with_the_stored_definitions(demo_run):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys.msg import normalize_msgtype
    bag = demo_run["bag"]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    expected = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    counts = Counter()
    with AnyReader([bag]) as reader:          # no default typestore: only the file's definitions
        for conn, _, raw in reader.messages():
            # rosbags 0.11 files service types under pkg/srv/msg/X (its normalisation)
            name = normalize_msgtype(conn.msgtype) if "/srv/" in conn.msgtype else conn.msgtype
            reader.deserialize(raw, name)
            counts[conn.topic] += 1
    assert dict(counts) == {k: v for k, v in expected.items() if v}
    rows = demo_run["rows"] + demo_run["saturation"]
    # what was published: one trajectory per arm and plan, one summary and dynamics per plan,
    # one per-sample JointState per sample, one tracking per simulated motion
    n = len(rows)
    assert counts["/coop/plan_summary"] == n and counts["/coop/closed_chain_dynamics"] == n
    assert counts["/coop/sim/tracking"] == n
    with_left = [r for r in rows if "left" in r["result"].arm_names]      # demo twice, the UR5 pair twice
    assert counts["/coop/left/joint_trajectory"] == len(with_left) == 4
    assert counts["/coop/arm1/joint_trajectory"] == 1 + len(demo_run["saturation"])
    assert counts["/coop/left/joint_states"] == sum(len(r["dynamics"].time_from_start) for r in with_left)
    assert counts["/coop/object/wrench"] == sum(len(r["dynamics"].time_from_start) for r in rows)
    assert counts["/joint_states"] > 0 and counts["/coop/sim/object_pose"] > 0
    # the 3D scene: live (the simulated arms) and each plan on its timeline
    assert counts["/coop/scene/live"] > len(rows) and counts["/coop/scene/plan"] > 10 * len(rows)


def test_the_recording_says_which_robots_it_came_from(demo_run):
    """/coop/system_description holds every system file's text and the URDF
    of URDF arms; /robot_description is a URDF pinocchio builds with the
    demo workcell's masses."""
    import pinocchio as pin
    from coop_record.reading import decoded
    from coop_dynamics.loading import load_config
    got = {t: m for t, _, m in decoded(demo_run["bag"], {"/coop/system_description", "/robot_description"})}
    systems = yaml.safe_load(got["/coop/system_description"].data)["systems"]
    config = load_config()
    assert set(systems) == set(config.systems)
    for name, entry in systems.items():
        doc = yaml.safe_load(entry["text"])
        assert doc["system"]["name"] == name
        urdf_arms = [a["name"] for a in doc["system"]["arms"] if "urdf" in a]
        assert sorted(entry["urdf"]) == sorted(urdf_arms) and all("<robot" in u for u in entry["urdf"].values())
    model = pin.buildModelFromXML(got["/robot_description"].data)
    demo = config.system_of("demo")
    assert list(model.names)[1:] == [n for a in demo.arms for n in a.joint_names]
    assert sum(I.mass for I in model.inertias) == pytest.approx(sum(l.mass for a in demo.arms for l in a.links))


def test_plans_rebuild_from_the_recording_alone(demo_run, tmp_path, monkeypatch):
    """Every plan's continuous motion, rebuilt from the recording alone (its
    system description and plan summaries; no configuration directory), is
    the recorded trajectory at its points (positions 1e-9 rad, 1e-8 rad on
    URDF arms, whose numeric IK stops at a 1e-12 pose residual that their
    conditioning amplifies, from another starting guess; velocities
    and accelerations within what the points' times, rounded to the
    nanosecond on the wire, allow: 1 ns x the largest acceleration, 1e-6
    rad/s^2), and its
    closed-chain torques are the recorded dynamics' (1e-6 of the limits)."""
    import numpy as np
    from coop_dynamics.closed_chain import inverse_dynamics
    from coop_planner.planner import Planner
    from coop_record import reconstruct
    from coop_record.reading import decoded
    monkeypatch.setenv("COOP_CONFIG_DIR", str(tmp_path / "no_configuration_here"))
    bag = demo_run["bag"]
    config = reconstruct.configuration(bag, tmp_path / "rebuilt")
    planner = Planner(config)
    trajs, dyns = {}, {}
    topics = {"/coop/closed_chain_dynamics"} | {f"/coop/{a}/joint_trajectory" for a in ("left", "right", "arm1", "arm2")}
    for topic, _, m in decoded(bag, topics):
        if topic == "/coop/closed_chain_dynamics":
            dyns[m.plan_id] = m
        else:
            trajs.setdefault((m.header.stamp.sec, m.header.stamp.nanosec), {})[topic.split("/")[2]] = m
    plans = reconstruct.summaries(bag)
    assert len(plans) == len(demo_run["rows"]) + len(demo_run["saturation"])
    for s in plans:
        tr = trajs[(s.header.stamp.sec, s.header.stamp.nanosec)]
        t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in tr[s.arm_names[0]].points])
        Qs, Qds, Qdds, _ = reconstruct.motion(planner, s, t)
        planar = config.system_of(s.scenario).planar
        for arm, Q, Qd, Qdd in zip(s.arm_names, Qs, Qds, Qdds):
            pts = tr[arm].points
            # time_from_start holds whole ns: the points' times are rounded by up to 0.5 ns, which moves
            # positions by speed x 0.5 ns, velocities by acceleration x 0.5 ns, accelerations by jerk x 0.5 ns
            np.testing.assert_allclose(Q, [p.positions for p in pts],
                                       atol=(1e-9 if planar else 1e-8) + 1e-9 * np.abs(Qd).max(), rtol=0)
            np.testing.assert_allclose(Qd, [p.velocities for p in pts], atol=1e-9 * (1 + np.abs(Qdd).max()), rtol=0)
            jerk = np.abs(np.diff(Qdd, axis=0) / np.diff(t)[:, None]).max()
            np.testing.assert_allclose(Qdd, [p.accelerations for p in pts], atol=1e-6 + 1e-9 * jerk, rtol=0)
        d = dyns[s.plan_id]
        dyn = inverse_dynamics(planner.chain(config.scenarios[s.scenario].system), Qs, Qds, Qdds,
                               rule=d.distribution_rule)
        for a, tau in zip(d.arms, dyn.tau):
            n = len(a.joint_names)
            np.testing.assert_allclose(np.reshape(a.effort, (-1, n)), tau, atol=1e-6 * max(a.effort_limit), rtol=0)


def test_the_recorded_scene_is_where_the_recorded_joints_put_the_arms(demo_run):
    """Each recorded plan scene shows the sample its stamp names (plan start +
    t): its joint spheres are the forward kinematics of the recorded
    trajectory's joints there (1e-9 m); the live scene's are those of the
    joint states with its stamp."""
    import numpy as np
    from coop_dynamics.model import build_chain
    from coop_dynamics.loading import load_config
    from coop_record.reading import decoded
    from coop_scene.geometry import arm_points
    from visualization_msgs.msg import Marker
    config = load_config()
    bag = demo_run["bag"]
    ns = lambda st: st.sec * 1_000_000_000 + st.nanosec
    samples, states, scenes = {}, {}, []
    topics = {"/coop/scene/plan", "/coop/scene/live", "/joint_states", "/coop/plan_summary"} | {
        f"/coop/{a}/joint_trajectory" for a in ("left", "right", "arm1", "arm2")}
    summaries, trajs = {}, {}
    for topic, _, m in decoded(bag, topics):
        if topic == "/joint_states":
            states[ns(m.header.stamp)] = dict(zip(m.name, m.position))
        elif topic.startswith("/coop/scene/"):
            scenes.append((topic, m))
        elif topic == "/coop/plan_summary":
            if m.success:
                summaries[ns(m.header.stamp)] = m
        else:
            trajs.setdefault(ns(m.header.stamp), {})[topic.split("/")[2]] = m
    for start, s in summaries.items():
        chain = build_chain(config.system_of(s.scenario))
        for arm, am in zip(s.arm_names, chain.arms):
            for p in trajs[start][arm].points:
                t = p.time_from_start.sec * 1_000_000_000 + p.time_from_start.nanosec
                samples.setdefault(start + t, {})[arm] = (am, np.array(p.positions))
    checked = {"/coop/scene/plan": 0, "/coop/scene/live": 0}
    for topic, m in scenes:
        spheres = {mk.ns.split("/")[1]: mk for mk in m.markers if mk.type == Marker.SPHERE_LIST
                   and mk.ns.count("/") == 1 and not mk.ns.endswith("/object")}
        if topic == "/coop/scene/plan":
            arms = samples.get(ns(m.markers[0].header.stamp))
            if arms is None:
                continue
            for arm, (am, q) in arms.items():
                np.testing.assert_allclose([[p.x, p.y, p.z] for p in spheres[arm].points], arm_points(am, q)[:-1],
                                           atol=1e-9)
        else:
            pos = states.get(ns(m.markers[0].header.stamp))
            if pos is None:
                continue
            for name, system in config.systems.items():
                if all(j in pos for a in system.arms for j in a.joint_names):
                    chain = build_chain(system)
                    for am in chain.arms:
                        q = np.array([pos[j] for j in am.spec.joint_names])
                        np.testing.assert_allclose([[p.x, p.y, p.z] for p in spheres[am.spec.name].points],
                                                   arm_points(am, q)[:-1], atol=1e-9)
                    break
        checked[topic] += 1
    assert checked["/coop/scene/plan"] > 10 and checked["/coop/scene/live"] > 5, checked


def test_the_replay_tool_republishes_the_scene_and_the_descriptions(demo_run, ros_client):
    """The replay tool plays the scene and the latched descriptions back (as
    `ros2 bag play` would for a viewer)."""
    from std_msgs.msg import String
    from visualization_msgs.msg import MarkerArray
    from coop_dynamics.qos import LATCHED, STATE
    got = {"scene": 0, "robot": [], "system": []}
    subs = [ros_client.create_subscription(MarkerArray, "/coop/scene/plan", lambda m: got.__setitem__("scene", got["scene"] + 1), STATE),
            ros_client.create_subscription(String, "/robot_description", lambda m: got["robot"].append(m), LATCHED),
            ros_client.create_subscription(String, "/coop/system_description", lambda m: got["system"].append(m), LATCHED)]
    try:
        r = subprocess.run([sys.executable, "-m", "coop_record.replay", str(demo_run["bag"]), "--rate", "20",
                            "--wait-for-subscribers", "30", "--hold", "2",
                            "--topics", "/coop/scene/plan", "/robot_description", "/coop/system_description"],
                           capture_output=True, text=True, timeout=180)
        assert r.returncode == 0, r.stderr
        assert wait_until(lambda: got["robot"] and got["system"] and got["scene"] > 10, 20), got
        assert "<robot" in got["robot"][0].data and "systems:" in got["system"][0].data
    finally:
        for s in subs:
            ros_client.destroy_subscription(s)


def test_mcap_readers_see_chunks_summary_and_decode(demo_run):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    path = next(demo_run["bag"].glob("*.mcap"))
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.chunk_count >= 1
        assert summary.chunk_indexes and reader.get_header().profile == "ros2"
        schemas = {s.name: s for s in summary.schemas.values()}
        assert schemas["coop_msgs/msg/ClosedChainDynamics"].encoding == "ros2msg"
        decoded = 0
        # the service's and action's generated types (/coop/planner/plan_transfer/...) are the ones
        # mcap-ros2-support refuses by name (the README's reader note; test_recording_readers pins it)
        generated = ("_Event", "_FeedbackMessage")
        topics = [c.topic for c in summary.channels.values() if c.topic.startswith("/coop/")
                  and not summary.schemas[c.schema_id].name.endswith(generated)]
        for _, channel, _, msg in reader.iter_decoded_messages(topics=topics):
            decoded += 1
            if channel.topic == "/coop/closed_chain_dynamics":
                assert msg.status == 0 and msg.arms
    assert decoded > 100


def test_sigkill_leaves_a_readable_bag_up_to_the_last_chunk(tmp_path, ros_client):
    from rclpy.qos import QoSProfile
    from std_msgs.msg import String
    from rclpy.serialization import deserialize_message
    from coop_record.reading import RecordingError, raw_messages
    pub = ros_client.create_publisher(String, "/coop_test/kill", QoSProfile(depth=100))
    rec = NodeProcess("recorder", tmp_path, ["-p", f"output_dir:={tmp_path}", "-p", "bag_name:=killed",
                                              "-p", "include:=['/coop_test/.*']", "-p", "flush_period:=0.2"])
    rec.wait_for("ready:")
    rec.wait_for("recording /coop_test/kill", 20)
    deadline = time.monotonic() + 20      # the publisher is volatile: wait until it sees the recorder
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    for i in range(50):
        pub.publish(String(data=f"m{i}"))
        time.sleep(0.01)
    bag = tmp_path / "killed"

    def flushed():
        return [m for m in raw_messages(bag / "killed_0.mcap", recover=True) if m[0] == "/coop_test/kill"]
    deadline = time.monotonic() + 20      # a few flush periods (longer on a loaded machine)
    while len(flushed()) < 50 and time.monotonic() < deadline:
        time.sleep(0.2)
    rec.proc.send_signal(signal.SIGKILL)
    rec.proc.wait()
    assert not (bag / "metadata.yaml").exists()       # no clean close
    with pytest.raises(RecordingError):   # a plain read says the file is cut short
        list(raw_messages(bag / "killed_0.mcap"))
    got = [m for m in raw_messages(bag / "killed_0.mcap", recover=True) if m[0] == "/coop_test/kill"]
    assert len(got) == 50                 # everything flushed before the kill
    assert [deserialize_message(m[3], String).data for m in got] == [f"m{i}" for i in range(50)]


def test_unwritable_output_fails_with_a_clear_message(tmp_path):
    blocker = tmp_path / "a_file"          # a file where the output directory should be
    blocker.write_text("")
    rec = NodeProcess("recorder", tmp_path, ["-p", f"output_dir:={blocker}"])
    assert rec.proc.wait(30) == 1
    rec.stop()
    assert "cannot record" in rec.output()


@pytest.mark.parametrize("content", [b"", b"not an mcap file at all", None])
def test_report_on_damaged_files_says_why(tmp_path, demo_run, content):
    path = tmp_path / "bad.mcap"
    if content is None:               # truncated real recording
        real = next(demo_run["bag"].glob("*.mcap")).read_bytes()
        content = real[: len(real) // 3]
    path.write_bytes(content)
    r = subprocess.run([sys.executable, "-m", "coop_record.report", str(path)], capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and "report:" in r.stderr


def test_replay_into_a_fresh_dynamics_node_gives_the_recorded_dynamics(demo_run, ros_client, tmp_path):
    """The recorded trajectories and summaries, replayed, make a new dynamics
    node compute exactly what the recorded one published."""
    import numpy as np
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from coop_msgs.msg import ClosedChainDynamics
    from rclpy.serialization import deserialize_message
    from coop_record.reading import raw_messages
    bag = demo_run["bag"]
    recorded = {m.plan_id: m for m in (deserialize_message(r[3], ClosedChainDynamics)
                                       for r in raw_messages(bag, {"/coop/closed_chain_dynamics"}))}
    assert len(recorded) == len(demo.DEFAULT_REQUESTS) + len(demo_run["saturation"])
    got = {}
    sub = ros_client.create_subscription(
        ClosedChainDynamics, "/coop/closed_chain_dynamics", lambda m: got.setdefault(m.plan_id, m),
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE))
    dyn = NodeProcess("dynamics", tmp_path)
    try:
        dyn.wait_for("ready:")
        # a volatile subscriber misses what is published before it is matched (slow under load)
        assert wait_until(lambda: sub.get_publisher_count() >= 1, 20)
        # the replay's publishers must also match the node's subscriptions before the first plan:
        # a fixed --delay lost the first plans under CI's load (CI's run of 5bd7ba8)
        r = subprocess.run([sys.executable, "-m", "coop_record.replay", str(bag), "--rate", "5",
                            "--wait-for-subscribers", "30", "--hold", "3",
                            "--topics", r"/coop/\w+/joint_trajectory", "/coop/plan_summary"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        assert "done" in r.stdout and "no subscriber" not in r.stdout, r.stdout
        deadline = time.monotonic() + 20
        while len(got) < len(recorded) and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        dyn.stop()
    assert set(got) == set(recorded)
    for pid, m in got.items():
        ref = recorded[pid]
        assert m.status == ref.status == 0
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (ref.header.stamp.sec, ref.header.stamp.nanosec)
        for a, b in zip(m.arms, ref.arms):
            assert np.array_equal(np.array(a.effort), np.array(b.effort))
            assert [w.force.x for w in a.wrench_internal] == [w.force.x for w in b.wrench_internal]
        assert m.max_internal_force == ref.max_internal_force


def test_replay_waits_for_a_subscriber_and_says_what_nobody_heard(demo_run, ros_client):
    """--wait-for-subscribers: a volatile stream replayed without a delay
    reaches a subscriber that existed before the replay, every message of it
    (the replay ends only once its subscribers have acknowledged them all:
    CI's run of e04baf8, ending at once, lost the last 38 of 611);
    a topic nobody subscribes to is named, with the messages it lost."""
    from geometry_msgs.msg import WrenchStamped
    from coop_dynamics.loading import load_config
    from coop_dynamics.qos import STREAM
    from coop_record.reading import raw_messages
    bag = demo_run["bag"]

    def replay(topic, wait):
        r = subprocess.run([sys.executable, "-m", "coop_record.replay", str(bag), "--rate", "50", "--delay", "0",
                            "--wait-for-subscribers", str(wait), "--topics", topic],
                           capture_output=True, text=True, timeout=180)
        assert r.returncode == 0, r.stderr
        return r.stdout, sum(1 for _ in raw_messages(bag, {topic}))

    got = []
    sub = ros_client.create_subscription(WrenchStamped, names.OBJECT_WRENCH, got.append, STREAM)
    try:
        out, recorded = replay(names.OBJECT_WRENCH, 30)
        assert recorded > 10 and "no subscriber" not in out and "not acknowledged" not in out, out
        assert wait_until(lambda: len(got) >= recorded, 20), (len(got), recorded)
    finally:
        ros_client.destroy_subscription(sub)
    assert len(got) == recorded
    unheard = names.arm_stream(load_config().system_of("demo").arms[0].name, "grasp_wrench")
    out, recorded = replay(unheard, 0.5)
    assert recorded > 10
    assert f"no subscriber after 0.5 s on {unheard}" in out, out
    assert f"{recorded} messages on {unheard} went out while it had no subscriber" in out, out


@pytest.mark.parametrize("content", [b"", b"\x89MCAP0\r\n garbage"])
def test_replay_on_damaged_files_says_why(tmp_path, content):
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    r = subprocess.run([sys.executable, "-m", "coop_record.replay", str(path)], capture_output=True, text=True)
    assert r.returncode == 2 and "replay:" in r.stderr and "Traceback" not in r.stderr


def test_sigterm_closes_the_bag_cleanly(tmp_path):
    rec = NodeProcess("recorder", tmp_path, ["-p", f"output_dir:={tmp_path}", "-p", "bag_name:=termed"])
    rec.wait_for("ready:")
    rec.proc.send_signal(signal.SIGTERM)
    assert rec.proc.wait(20) == 0, rec.output()[-3000:]
    rec.stop()
    bag = tmp_path / "termed"
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    from coop_record.reading import is_complete
    assert is_complete(bag / meta["relative_file_paths"][0]) and "closed" in rec.output()
