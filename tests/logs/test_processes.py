"""The recorder and replay as real processes over a loopback router."""
from __future__ import annotations

import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from wolfnav.logs.reader import read_log
from tests.logs._logs import map_bytes, odom_bytes, scan_bytes, small_log
from tests.procs import kill, spawn, stop

pytestmark = pytest.mark.process
KEYS = ("scan", "odom", "not/in/the/table")


def _publishers(node, keys=KEYS):
    # block: a burst of 900 messages from a tight loop met full queues under CI load, and zenoh's
    # default drops there (234 of 300 per key arrived once); this test counts what the recorder
    # writes of what reaches it, the bench measures throughput
    pubs = {k: node.raw_publisher(k, block=True) for k in keys}
    for k, p in pubs.items():
        deadline = time.monotonic() + 10
        while not p.matching_status.matching:
            assert time.monotonic() < deadline, f"the recorder never subscribed to {k}"
            time.sleep(0.005)
    return pubs


def _wait_recorded(path, want: dict, timeout_s=10.0):
    """Poll the growing file (streaming read) until it holds `want` messages per key."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            got = {k: len(read_log(path).of(k)) for k in want}
        except Exception:
            got = {}
        if got == want or time.monotonic() > deadline:
            return got
        time.sleep(0.05)


def test_recorder_counts_match_and_sigint_finishes_the_file(router, bus, tmp_path):
    path = str(tmp_path / "rec.mcap")
    proc = spawn(["recorder", "-o", path, "--meta", "robot_radius_m=0.2"], router)
    node = bus("test", strict=False)
    latched = node.raw_publisher("map", latched=True)
    latched.put(map_bytes())
    pubs = _publishers(node)
    # One message per key first, seen in the file: then the route to the recorder is
    # established end to end (matching alone was seen to lose a first burst under CI load).
    pubs["scan"].put(scan_bytes(0.0))
    pubs["odom"].put(odom_bytes(0.0))
    pubs["not/in/the/table"].put(b"x0")
    first = {"scan": 1, "odom": 1, "not/in/the/table": 1, "map": 1}
    assert _wait_recorded(path, first) == first
    n = 300
    for k in range(1, n):
        pubs["scan"].put(scan_bytes(k * 0.1))
        pubs["odom"].put(odom_bytes(k * 0.1))
        pubs["not/in/the/table"].put(b"x%d" % k)
    want = {"scan": n, "odom": n, "not/in/the/table": n, "map": 1}
    assert _wait_recorded(path, want) == want
    assert stop(proc) == 0, proc.stderr.read().decode()
    log = read_log(path)
    assert not log.recovered and log.profile == "ros2"
    assert log.meta["robot_radius_m"] == "0.2"
    for key, count in want.items():
        assert log.counts[f"received/{key}"] == log.counts[f"written/{key}"] == str(count)
        assert len(log.of(key)) == count
    assert [m.data for m in log.of("scan")] == [scan_bytes(k * 0.1) for k in range(n)]
    assert log.of("not/in/the/table")[0].type == ""
    assert "received/written per key" in proc.stderr.read().decode()


def test_sigkill_leaves_a_file_recoverable_up_to_the_last_second(router, bus, tmp_path):
    path = str(tmp_path / "killed.mcap")
    proc = spawn(["recorder", "-o", path], router)
    node = bus("test", strict=False)
    pubs = _publishers(node)
    t_end = time.monotonic() + 2.0
    k = 0
    while time.monotonic() < t_end:
        pubs["odom"].put(odom_bytes(k * 0.01))
        k += 1
        time.sleep(0.005)  # a 200 Hz stream
    assert _wait_recorded(path, {"odom": k}, timeout_s=5.0)["odom"] >= 1
    kill_ns = time.time_ns()
    kill(proc)
    log = read_log(path)
    assert log.recovered
    last = max(m.log_time_ns for m in log.messages)
    assert kill_ns - last < 1_000_000_000, f"lost {(kill_ns - last) / 1e9:.2f} s"
    rep = subprocess.run([sys.executable, "-m", "wolfnav.cli", "report", path, "--json"], capture_output=True, text=True,
                         timeout=60)
    assert rep.returncode == 0 and "recovered" in rep.stderr and rep.stderr.count("\n") == 1
    play = spawn(["replay", path, "--rate", "0", "--wait-s", "0"], router)
    assert play.wait(30) == 0, play.stderr.read().decode()


def test_replay_reproduces_bytes_order_and_timing(router, bus, tmp_path):
    path = str(tmp_path / "short.mcap")
    small_log(path, seconds=2.0)
    recorded = read_log(path).messages
    got = []
    node = bus("listener", strict=False)
    node.subscribe_raw("**", lambda key, data, ns: got.append((key, data, ns)), history=False)
    proc = spawn(["replay", path, "--rate", "1"], router)
    assert proc.wait(30) == 0, proc.stderr.read().decode()
    deadline = time.monotonic() + 5
    while len(got) < len(recorded) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert [(k, d) for k, d, _ in got] == [(m.key, m.data) for m in recorded]
    # arrival offsets against the recording's, aligned on their median (not on the first message,
    # whose delivery also pays for zenoh's first routing): a loaded test machine may stall a
    # process for a moment, so 90 % of the messages must be within 10 ms and the median within 5 ms
    t_rec = np.array([m.log_time_ns for m in recorded], dtype=float) * 1e-9
    t_got = np.array([ns for _, _, ns in got], dtype=float) * 1e-9
    err = (t_got - t_rec) - np.median(t_got - t_rec)
    assert np.median(np.abs(err)) < 0.005
    assert np.percentile(np.abs(err), 90) < 0.010, f"timing off by up to {np.abs(err).max() * 1e3:.1f} ms"


def test_garbage_and_a_foreign_tf_leave_no_schemaless_channel(router, bus, tmp_path):
    """What a bridged robot adds to the bus: its own /tf, stray bytes on our keys, keys we do not know."""
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    from wolfnav.schemas import codec

    path = tmp_path / "mixed.mcap"
    proc = spawn(["recorder", "-o", str(path)], router)
    node = bus("robot", strict=False)
    pubs = _publishers(node, ("scan", "tf", "not/in/the/table"))
    tf = codec.encode("tf2_msgs/msg/TFMessage", codec.msg_class("tf2_msgs/msg/TFMessage")(transforms=[]))
    sent = {"scan": [scan_bytes(0.0), b"\x00\x01garbage", scan_bytes(0.1)], "tf": [tf, tf],
            "not/in/the/table": [b"opaque"]}
    for k, payloads in sent.items():
        for data in payloads:
            pubs[k].put(data)
    want = {k: len(v) for k, v in sent.items()}
    assert _wait_recorded(str(path), want) == want
    assert stop(proc) == 0, proc.stderr.read().decode()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    channels = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values() if c.schema_id}
    assert len(channels) == len(summary.channels) == 2
    assert channels == {"/scan": "sensor_msgs/msg/LaserScan", "/tf": "tf2_msgs/msg/TFMessage"}
    with Reader(tmp_path / "mixed") as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {"/scan": 2, "/tf": 2}
    log = read_log(path)
    assert log.counts["undecoded/scan"] == log.counts["undecoded/not/in/the/table"] == "1"
    assert log.counts["undecoded"] == "2"
    assert sorted(m.data for m in log.messages if not m.type) == [b"\x00\x01garbage", b"opaque"]


def test_a_stopped_recorder_takes_what_still_arrives_until_the_bus_is_quiet(router, bus, tmp_path):
    # At the end of a loaded lockstep run the sim's last seconds were still on their way to the
    # recorder when it was told to stop, and a recorder that closed at once lost them (bench nav:
    # the recording of large-0100 ended 14 m before the goal the launcher saw reached). A quiet of
    # 1 s here, so that a publisher paused by the machine's load does not end the wait early.
    params = tmp_path / "params.yaml"
    params.write_text("recorder:\n  ros__parameters:\n    drain_quiet_s: 1.0\n    drain_max_s: 8.0\n")
    path = str(tmp_path / "drained.mcap")
    proc = spawn(["recorder", "-o", path, "--params", str(params)], router)
    node = bus("test", strict=False)
    pubs = _publishers(node, ("odom",))
    pubs["odom"].put(odom_bytes(0.0))
    assert _wait_recorded(path, {"odom": 1}) == {"odom": 1}
    k = 1
    t_sigint = time.monotonic() + 0.3
    t_end = t_sigint + 0.7
    sent = False
    while time.monotonic() < t_end:
        if not sent and time.monotonic() >= t_sigint:
            proc.send_signal(signal.SIGINT)
            sent, k_at_sigint = True, k
        pubs["odom"].put(odom_bytes(k * 0.01))
        k += 1
        time.sleep(0.005)
    t_quiet = time.monotonic()
    assert proc.wait(20) == 0, proc.stderr.read().decode()
    waited = time.monotonic() - t_quiet
    log = read_log(path)
    assert not log.recovered
    assert k - k_at_sigint > 50  # the stream went on well after the SIGINT
    assert len(log.of("odom")) == k, f"{k - len(log.of('odom'))} of {k} messages lost"
    assert 0.9 <= waited < 8.0, f"exited {waited:.2f} s after the bus went quiet"
