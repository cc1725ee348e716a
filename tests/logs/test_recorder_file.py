"""The recorder's file: the rosbag2 MCAP layout of docs/interfaces.md §4, read back by the mcap tools."""
from __future__ import annotations

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from wolfnav.errors import InputError
from wolfnav.logs.reader import read_log
from wolfnav.recorder.core import Recorder
from wolfnav.recorder.writer import LogWriter, header_stamp_ns, sidecar_path
from tests.logs._logs import T0_NS, odom_bytes, scan_bytes, small_log


def test_layout_is_ros2_and_every_typed_channel_decodes(tmp_path):
    path = str(tmp_path / "a.mcap")
    written = small_log(path)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {"/map", "/odom", "/scan"}  # the unknown key is in the sidecar
        scan = topics["/scan"]
        schema = summary.schemas[scan.schema_id]
        assert (scan.message_encoding, schema.encoding, schema.name) == ("cdr", "ros2msg", "sensor_msgs/msg/LaserScan")
        text = schema.data.decode()
        assert text.startswith("std_msgs/Header header\n")
        assert "builtin_interfaces/Time stamp" in text and "time stamp" not in text.replace("Time stamp", "")
        assert all(c.schema_id != 0 for c in summary.channels.values())
        decoded = {}
        for _, channel, message, msg in reader.iter_decoded_messages(topics=["/map", "/odom", "/scan"]):
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
        counts = {k: sum(1 for w in written if w[0] == k) for k in ("map", "odom", "scan")}
        assert decoded == {"/" + k: n for k, n in counts.items()}
        meta = {md.name: md.metadata for md in reader.iter_metadata()}
    assert meta["wolfnav"]["namespace"] == "robot1"
    assert meta["wolfnav/counts"]["received/odom"] == meta["wolfnav/counts"]["written/odom"] == str(counts["odom"])


def test_times_bytes_and_order_come_back(tmp_path):
    path = str(tmp_path / "a.mcap")
    written = small_log(path)
    log = read_log(path)
    assert not log.recovered and log.namespace == "robot1"
    assert [(m.key, m.data, m.log_time_ns) for m in log.messages] == written
    scan = log.of("scan")[3]
    assert scan.stamp_ns == 300_000_000  # header stamp (sim time), t = 0.3 s
    assert scan.publish_time_ns == scan.log_time_ns  # as rosbag2 when the send time is unknown
    unknown = log.of("not/in/the/table")[0]
    assert unknown.type == "" and unknown.publish_time_ns == unknown.log_time_ns


def test_header_stamp_only_where_the_type_starts_with_one():
    assert header_stamp_ns("nav_msgs/msg/Odometry", odom_bytes(1.25)) == 1_250_000_000
    assert header_stamp_ns("visualization_msgs/msg/MarkerArray", b"\x00\x01\x00\x00" + bytes(8)) is None
    assert header_stamp_ns("sensor_msgs/msg/LaserScan", b"\x00\x01") is None


def test_a_bad_payload_on_a_known_key_goes_to_the_sidecar_and_is_counted(tmp_path):
    path = str(tmp_path / "b.mcap")
    rec = Recorder(LogWriter(path))
    rec.on_message("scan", scan_bytes(0.0), T0_NS)
    rec.on_message("scan", b"garbage", T0_NS + 1)
    rec.finish()
    log = read_log(path)
    assert [(m.type, m.data) for m in log.messages] == [("sensor_msgs/msg/LaserScan", scan_bytes(0.0)), ("", b"garbage")]
    assert log.counts["written/scan"] == "2" and log.counts["undecoded/scan"] == "1"
    assert log.counts["undecoded"] == "1" and sidecar_path(path).is_file()


def test_flush_period_is_honoured_in_the_core(tmp_path):
    rec = Recorder(LogWriter(str(tmp_path / "c.mcap")), flush_period_s=0.5)
    assert not rec.tick(0)
    rec.on_message("odom", odom_bytes(0.0), T0_NS)
    assert not rec.tick(400_000_000)
    assert rec.tick(500_000_000)
    assert not rec.tick(2_000_000_000)  # nothing new: no empty chunk
    rec.finish()


def test_a_truncated_file_is_recovered_up_to_its_last_whole_chunk(tmp_path):
    path = str(tmp_path / "d.mcap")
    writer = LogWriter(path)
    for k in range(100):
        writer.write("odom", odom_bytes(k * 0.02), T0_NS + k)
        if k % 10 == 9:
            writer.flush()  # one chunk per ten messages
    writer.finish()
    data = (tmp_path / "d.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    log = read_log(str(cut))
    assert log.recovered and "recovered" in log.note
    assert 10 <= len(log.messages) < 100 and len(log.messages) % 10 == 0
    assert [m.log_time_ns for m in log.messages] == [T0_NS + k for k in range(len(log.messages))]


def test_not_an_mcap_file_is_an_input_error(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"hello world, not mcap")
    with pytest.raises(InputError, match="not an MCAP file"):
        read_log(str(bad))
    with pytest.raises(InputError):
        read_log(str(tmp_path / "missing.mcap"))
