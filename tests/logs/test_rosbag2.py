"""Recordings as rosbag2 (Jazzy) writes them, checked with independent readers (rosbags,
mcap-ros2-support), and rosbag2 bags from elsewhere (rosbags' Writer, split bags, Twist cmd_vel)
through report, view and the shared reader (docs/interfaces.md §4)."""
from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from wolfnav.logs.reader import read_log
from wolfnav.recorder import rosbag2
from wolfnav.recorder.core import Recorder
from wolfnav.recorder.writer import LogWriter, key_of, key_qos, sidecar_path
from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from tests.logs._logs import T0_NS, map_bytes, odom_bytes, scan_bytes, small_log
from tests.procs import REPO, wolfnav_cmd


def test_std_msgs_string_hash_is_rosbag2s():
    assert rosbag2.type_hash("std_msgs/msg/String") == \
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"


def test_qos_text_is_yaml_cpp_block_style():
    text = rosbag2.qos_yaml((rosbag2.LATCHED,))
    lines = text.splitlines()
    assert lines[0] == "- history: keep_last" and lines[3] == "  durability: transient_local"
    assert "  deadline:\n    sec: 9223372036\n    nsec: 854775807" in text
    assert lines[-1] == "  avoid_ros_namespace_conventions: false" and not text.endswith("\n")


def rosbags_qos(offered: rosbag2.Qos) -> Qos:
    """The whole profile rosbags must read back for one the writer offers: its policies, and what
    every profile leaves unbounded (deadline, lifespan, lease) or automatic (liveliness)."""
    infinite = QosTime(*rosbag2.INFINITE)
    return Qos(QosHistory[offered.history.upper()], offered.depth, QosReliability[offered.reliability.upper()],
               QosDurability[offered.durability.upper()], infinite, infinite, QosLiveliness.AUTOMATIC, infinite,
               False)


def test_the_writer_offers_the_qos_ros_2_publishers_of_its_keys_offer():
    """The read-back test below trusts key_qos, so it is pinned here: tf2's broadcasters (tf depth
    100, tf_static transient local depth 1), a latched map, sensor keys at rclcpp's default."""
    assert key_qos("map").durability == key_qos("tf_static").durability == "transient_local"
    assert (key_qos("odom").depth, key_qos("tf").depth, key_qos("tf_static").depth) == (10, 100, 1)


@pytest.mark.parametrize("as_folder", [True, False], ids=["bag folder", "bare file"])
def test_recording_opens_with_rosbags_reader_and_qos_reads_back(tmp_path, as_folder):
    path = tmp_path / "run.mcap"
    written = small_log(str(path), with_tf=True)
    assert (tmp_path / "run" / "metadata.yaml").is_file()
    typed = [w for w in written if w[0] != "not/in/the/table"]
    with Reader(tmp_path / "run" if as_folder else path) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        assert set(by_topic) == {"/map", "/odom", "/scan", "/tf", "/tf_static"}
        for topic, conn in by_topic.items():
            assert conn.msgtype == codec.TYPESTORE.types[conn.msgtype].__msgtype__
            if as_folder:  # rosbags takes the hash from metadata.yaml (the MCAP test checks the file's)
                assert conn.digest == rosbag2.type_hash(conn.msgtype)
            assert conn.ext.offered_qos_profiles == [rosbags_qos(key_qos(key_of(topic)))], topic
        got = [(c.topic, bytes(raw), t) for c, t, raw in reader.messages()]
        assert reader.message_count == len(typed)
    assert got == [("/" + k, d, t) for k, d, t in typed]


def test_file_carries_the_rosbag2_record_and_decodes_with_mcap_ros2(tmp_path):
    path = tmp_path / "run.mcap"
    small_log(str(path))
    for f in (path, tmp_path / "run" / "run_0.mcap"):  # the same bytes under both names
        with open(f, "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            meta = {md.name: md.metadata for md in reader.iter_metadata()}
            assert meta["rosbag2"] == {"ROS_DISTRO": "jazzy"}
            summary = reader.get_summary()
            for c in summary.channels.values():
                assert set(c.metadata) == {"offered_qos_profiles", "topic_type_hash"}
                assert c.metadata["topic_type_hash"] == rosbag2.type_hash(summary.schemas[c.schema_id].name)
            n = sum(1 for _ in reader.iter_decoded_messages())
    assert n == len(read_log(path).messages) - len(read_log(path).of("not/in/the/table"))
    assert sidecar_path(path).is_file() and read_log(tmp_path / "run").of("not/in/the/table")
    from ruamel.yaml import YAML

    info = YAML(typ="safe").load((tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["custom_data"]["wolfnav.undecoded"] == "10" and info["ros_distro"] == "jazzy"
    assert (tmp_path / "run" / info["custom_data"]["wolfnav.undecoded_file"]).is_file()


def test_a_folder_output_is_a_bag_folder_only(tmp_path):
    rec = Recorder(LogWriter(str(tmp_path / "bag")))
    rec.on_message("odom", odom_bytes(0.0), T0_NS)
    rec.finish()
    assert sorted(p.name for p in (tmp_path / "bag").iterdir()) == ["bag_0.mcap", "metadata.yaml"]
    with Reader(tmp_path / "bag") as reader:
        assert reader.message_count == 1


def test_a_foreign_tf_is_recorded_with_its_schema(tmp_path):
    path = tmp_path / "tf.mcap"
    tf = codec.msg_class("tf2_msgs/msg/TFMessage")(transforms=[])
    rec = Recorder(LogWriter(str(path)))
    rec.on_message("tf", codec.encode("tf2_msgs/msg/TFMessage", tf), T0_NS)
    rec.finish()
    with Reader(path) as reader:
        assert [(c.topic, c.msgtype) for c in reader.connections] == [("/tf", "tf2_msgs/msg/TFMessage")]


def _twist_bag(path, storage: StoragePlugin) -> int:
    """A bag as a ROS 2 robot would leave it, written by rosbags: odom, scan, a plain Twist cmd_vel."""
    ts = codec.TYPESTORE
    with Writer(path, version=9, storage_plugin=storage) as w:
        conns = {k: w.add_connection("/" + k, t, typestore=ts) for k, t in
                 (("odom", "nav_msgs/msg/Odometry"), ("scan", "sensor_msgs/msg/LaserScan"),
                  ("cmd_vel", "geometry_msgs/msg/Twist"), ("map", "nav_msgs/msg/OccupancyGrid"))}
        w.write(conns["map"], T0_NS, map_bytes())
        n = 0
        for k in range(100):
            t = k * 0.02
            ns = T0_NS + int(t * 1e9) + 1000
            w.write(conns["odom"], ns, odom_bytes(t))
            if k % 5 == 0:
                w.write(conns["scan"], ns + 1, scan_bytes(t))
                twist = m.Twist(linear=m.Vector3(x=0.1, y=0.0, z=0.0), angular=m.Vector3(x=0.0, y=0.0, z=0.05 * k))
                w.write(conns["cmd_vel"], ns + 2, codec.encode("geometry_msgs/msg/Twist", twist))
                n += 1
    return n


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3], ids=["mcap", "sqlite3"])
def test_a_twist_bag_goes_through_report_and_view(tmp_path, storage):
    bag = tmp_path / "robot"
    n = _twist_bag(bag, storage)
    log = read_log(bag)
    cmds = log.decoded("cmd_vel")
    assert len(cmds) == n and cmds[3][1].header.stamp.sec == 0 and cmds[3][1].twist.angular.z == pytest.approx(0.75)
    out = subprocess.run(wolfnav_cmd("report", str(bag), "--json"), cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1])["path_length_m"] > 0
    rrd = tmp_path / "robot.rrd"
    out = subprocess.run(wolfnav_cmd("view", str(bag), "-o", str(rrd)), cwd=REPO, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert rrd.stat().st_size > 0 and f"written to {rrd}" in out.stdout


def test_a_split_bag_is_read_across_its_files(tmp_path):
    folder = tmp_path / "split"
    folder.mkdir()
    files, topics = [], {}
    for i, (t0, t1) in enumerate(((0.0, 1.0), (1.0, 2.0))):
        w = LogWriter(str(folder / f"split_{i}.mcap"))
        times = []
        for k in range(int(t0 * 10), int(t1 * 10)):
            ns = T0_NS + k * 100_000_000
            w.write("odom", odom_bytes(k * 0.1), ns)
            times.append(ns)
        w.finish()
        files.append(rosbag2.FileEntry(f"split_{i}.mcap", times[0], times[-1] - times[0], len(times)))
        topics.setdefault("odom", rosbag2.TopicEntry("/odom", "nav_msgs/msg/Odometry", (rosbag2.VOLATILE,))).count += len(times)
    (folder / "metadata.yaml").write_text(rosbag2.bag_metadata_yaml(list(topics.values()), files))
    log = read_log(folder)
    stamps = [msg.header.stamp for _, msg in log.decoded("odom")]
    assert len(stamps) == 20 and np.all(np.diff([m.to_sec(s) for s in stamps]) > 0)
    with Reader(folder) as reader:  # and rosbags agrees it is one bag
        assert reader.message_count == 20


def test_a_bag_folder_listing_a_missing_file_is_bad_input(tmp_path):
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "metadata.yaml").write_text(rosbag2.bag_metadata_yaml([], [rosbag2.FileEntry("broken_0.mcap", 0, 0, 0)]))
    out = subprocess.run(wolfnav_cmd("report", str(folder)), cwd=REPO, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "missing" in out.stderr and out.stderr.strip().count("\n") == 0


def test_replay_converts_cmd_vel_to_the_bus_type(tmp_path):
    """A Twist bag replays as TwistStamped (stamped with the odom time before it) onto a default
    bus, and as it was onto a --cmd-vel-type twist bus; a recorded TwistStamped loses its header."""
    from wolfnav.replay.core import schedule

    bag = tmp_path / "robot"
    _twist_bag(bag, StoragePlugin.MCAP)
    messages = read_log(bag).messages
    stamped = [codec.decode("geometry_msgs/msg/TwistStamped", it.data) for it in schedule(messages, 0.0)
               if it.key == "cmd_vel"]
    assert len(stamped) == 20 and m.to_ns(stamped[3].header.stamp) == int(round(15 * 0.02 * 1e9))
    assert stamped[3].twist.angular.z == pytest.approx(0.75)
    plain = [it.data for it in schedule(messages, 0.0, cmd_vel_type="twist") if it.key == "cmd_vel"]
    assert plain == [msg.data for msg in messages if msg.key == "cmd_vel"]

    from wolfnav.logs.reader import Message

    ts = codec.encode("geometry_msgs/msg/TwistStamped", m.twist_stamped(1.5, 0.4, -0.2))
    [item] = schedule([Message("cmd_vel", "geometry_msgs/msg/TwistStamped", ts, 5, 5)], 0.0, cmd_vel_type="twist")
    assert item.data == codec.encode("geometry_msgs/msg/Twist", m.twist(0.4, -0.2))


def test_last_takes_bag_folders_and_counts_ours_once(tmp_path):
    import os

    from wolfnav.logs.latest import newest_recording

    small_log(str(tmp_path / "ours.mcap"))  # also writes the folder ours/
    assert newest_recording(tmp_path).name == "ours.mcap"
    _twist_bag(tmp_path / "robot", StoragePlugin.MCAP)
    os.utime(tmp_path / "robot", ns=(T0_NS * 2, T0_NS * 2))
    assert newest_recording(tmp_path).name == "robot"


def test_a_killed_recorders_bag_folder_is_recovered_without_metadata_yaml(tmp_path):
    w = LogWriter(str(tmp_path / "cut.mcap"))
    for k in range(5):
        w.write("odom", odom_bytes(k * 0.1), T0_NS + k)
    w.flush()  # and never finished: no summary, no metadata.yaml
    assert not (tmp_path / "cut" / "metadata.yaml").exists()
    log = read_log(tmp_path / "cut")
    assert log.recovered and len(log.of("odom")) == 5 and "recovered 5 messages" in log.note


def test_recording_paths_name_everything_a_run_leaves(tmp_path):
    from wolfnav.recorder.writer import recording_paths

    small_log(str(tmp_path / "run.mcap"))
    assert [p.name for p in recording_paths(tmp_path / "run.mcap")] == ["run.mcap", "run", "run.undecoded.jsonl"]
