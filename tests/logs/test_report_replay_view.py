"""report, the replay schedule and view on tests/data/paper-s1.mcap and on tiny logs."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from wolfnav.schemas import messages as m
from wolfnav.logs.reader import read_log
from wolfnav.replay.core import schedule
from wolfnav.report.metrics import SUMMARY_KEYS, run_metrics, summary
from tests.logs._logs import T0_NS, small_log
from tests.procs import REPO, wolfnav_cmd

DATA = REPO / "tests" / "data" / "paper-s1.mcap"


@pytest.fixture(scope="module")
def data_log():
    return read_log(DATA)


def test_report_of_the_test_recording_matches_what_it_recorded(data_log):
    r = run_metrics(data_log)
    statuses = [msg for _, msg in data_log.decoded("sim/status")]
    assert r["reached"] is True and any(s.goal_reached for s in statuses)
    assert r["collisions"] == statuses[-1].collisions == 0
    # reached within tolerance; path at least the straight line from start to goal
    first = [msg for _, msg in data_log.decoded("sim/status") if msg.goal_reached][0]
    assert r["t_reached_s"] == pytest.approx(m.to_sec(first.header.stamp))
    assert 14.0 < r["path_length_m"] < 1.2 * math.hypot(10.0, 10.0)
    assert math.hypot(10.0, 10.0) - 0.25 <= r["path_length_m"]
    assert r["time_s"] == pytest.approx(r["t_reached_s"] - r["t_first_move_s"])
    # our clearance (50 Hz odom, obstacles only) is close to the sim's (10 Hz, walls too) and not above it by much
    assert r["min_clearance_m"] == pytest.approx(r["min_sim_clearance_m"], abs=0.02)
    assert r["min_scan_range_m"] >= 0.2  # never closer than the robot's own radius
    assert r["control_latency_ms_median"] == pytest.approx(2.0, abs=0.01)  # make_recording's 2 ms
    assert r["scans_unanswered"] == 0
    # one step per scan on the way: the answers after the goal (make_recording goes on 1 s) are not
    scan_stamps = {m.to_ns(s.header.stamp) for _, s in data_log.decoded("scan")}
    assert r["control_steps"] == sum(1 for ns in scan_stamps if ns * 1e-9 < r["t_reached_s"])
    assert r["topics"]["odom"]["rate_hz"] == pytest.approx(50.0, rel=1e-3)
    assert set(summary(data_log)) == set(SUMMARY_KEYS)


def test_report_cli_json_plot_and_exit_codes(tmp_path):
    png = tmp_path / "run.png"
    out = subprocess.run(wolfnav_cmd("report", str(DATA), "--json", "--plot", str(png)),
                         cwd=REPO, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert set(SUMMARY_KEYS) <= set(got) and got["reached"] is True
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = tmp_path / "bad.mcap"
    bad.write_text("not a recording\n")
    out = subprocess.run(wolfnav_cmd("report", str(bad)), cwd=REPO, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "not an MCAP file" in out.stderr


def test_schedule_offsets_rate_filters_and_latching(tmp_path):
    path = str(tmp_path / "s.mcap")
    small_log(path, seconds=1.0)
    msgs = read_log(path).messages
    items = schedule(msgs, rate=1.0)
    assert [(i.key, i.data) for i in items] == [(x.key, x.data) for x in msgs]
    assert [i.offset_s for i in items] == pytest.approx([(x.log_time_ns - T0_NS) * 1e-9 for x in msgs])
    assert [i.latched for i in items if i.key == "map"] == [True]
    assert not any(i.latched for i in items if i.key != "map")
    fast = schedule(msgs, rate=2.0)
    assert fast[-1].offset_s == pytest.approx(items[-1].offset_s / 2)
    assert all(i.offset_s == 0.0 for i in schedule(msgs, rate=0.0))
    only = schedule(msgs, topics_=["scan", "odom"], exclude=["odom"])
    assert {i.key for i in only} == {"scan"} and only[0].offset_s == 0.0


def test_view_writes_a_valid_rrd_with_the_documented_entities(tmp_path):
    rrd = tmp_path / "run.rrd"
    out = subprocess.run(wolfnav_cmd("view", str(DATA), "-o", str(rrd)), cwd=REPO, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    rerun = [sys.executable, "-m", "rerun", "rrd"]
    verify = subprocess.run(rerun + ["verify", str(rrd)], capture_output=True, text=True, timeout=60)
    assert verify.returncode == 0, verify.stderr
    printed = subprocess.run(rerun + ["print", "-vv", str(rrd)], capture_output=True, text=True, timeout=60).stdout
    for entity in ("/world/map", "/world/robot", "/world/robot/footprint", "/world/robot/scan", "/world/trail",
                   "/world/plan", "/world/local_plan",
                   "/world/obstacles/0", "/plots/v", "/plots/w", "/plots/clearance", "/plots/critics/heading"):
        assert entity in printed, entity
    assert "index_name: sim_time" in printed


def test_report_leaves_out_what_the_bus_would_have_dropped(data_log, tmp_path):
    """Issue 18 item 6: `report` decoded without the bus's checks: a goal [inf, nan] became the
    run's goal, and NaN commands counted as control steps (352 where there were 167)."""
    from wolfnav.recorder.core import Recorder
    from wolfnav.recorder.writer import LogWriter
    from wolfnav.schemas import codec

    path = tmp_path / "vandalized.mcap"
    rec = Recorder(LogWriter(str(path), "", dict(data_log.meta)))  # the recorder keeps them typed
    for msg in data_log.messages:
        rec.on_message(msg.key, msg.data, msg.log_time_ns)
    last = data_log.messages[-1].log_time_ns
    nan_cmd = m.twist_stamped(3.0, math.nan, 0.0)
    for k in range(185):
        rec.on_message("cmd_vel", codec.encode("geometry_msgs/msg/TwistStamped", nan_cmd), last + k)
    rec.on_message("cmd_vel", codec.encode("geometry_msgs/msg/TwistStamped", m.twist_stamped(4.0, 0.1, 1e6)), last + 200)
    rec.on_message("goal_pose", codec.encode("geometry_msgs/msg/PoseStamped", m.pose_stamped(9.0, math.inf, math.nan)),
                   last + 300)
    rec.finish()
    before, after = run_metrics(data_log), run_metrics(read_log(path))
    assert after["goal"] == before["goal"] and all(math.isfinite(v) for v in after["goal"])
    assert after["control_steps"] == before["control_steps"]
    assert after["mean_abs_dw_rps"] == before["mean_abs_dw_rps"]
    assert after["topics"]["cmd_vel"]["rejected"] == 186 and after["topics"]["goal_pose"]["rejected"] == 1
    assert after["topics"]["odom"]["rejected"] == 0
    assert {k: v for k, v in after.items() if k not in ("topics", "log")} == \
        {k: v for k, v in before.items() if k not in ("topics", "log")}


class _Rec:
    """Stands in for rr.RecordingStream: keeps what was logged where."""

    def __init__(self):
        self.logged: list[tuple[str, tuple, bool]] = []

    def log(self, path, *archetypes, static=False):
        self.logged.append((path, archetypes, static))

    def set_time(self, *a, **kw):
        pass

    def at(self, path):
        return [a for p, a, _ in self.logged if p == path]


def test_view_places_the_robot_by_tf_and_the_scan_in_its_own_frame():
    import numpy as np
    import rerun as rr

    from wolfnav.viz.rerun_log import RerunLogger

    rec = _Rec()
    viz = RerunLogger(rec, robot_radius_m=0.3)
    viz.log_message("odom", m.odometry(0.0, 1.0, 2.0, 0.0, 0.0, 0.0))  # no tf yet: odom moves the robot
    assert len(rec.at("world/robot")) == 1 and isinstance(rec.at("world/robot")[0][0], rr.Transform3D)
    viz.log_message("tf_static", m.tf_message([m.transform_stamped(0.0, "base_link", "laser", 0.1, 0.0, math.pi)]))
    assert [s for p, _, s in rec.logged if p == "world/robot/laser"] == [True]
    viz.log_message("tf", m.tf_message([m.transform_stamped(0.1, "odom", "base_link", 1.5, 2.0, 0.5)]))
    viz.log_message("odom", m.odometry(0.1, 1.5, 2.0, 0.5, 0.0, 0.0))  # tf rules now
    assert len(rec.at("world/robot")) == 2 and viz.pose == pytest.approx((1.5, 2.0, 0.5))
    ranges = np.array([1.0, np.inf, 2.0])
    viz.log_message("scan", m.laser_scan(0.1, ranges, 0.0, math.pi / 2, 0.05, 8.0, 0.1))  # frame base_link
    viz.log_message("scan", m.laser_scan(0.1, ranges, 0.0, math.pi / 2, 0.05, 8.0, 0.1, frame_id="laser"))
    for path in ("world/robot/scan", "world/robot/laser/scan"):  # the beams as measured, not in the world
        [(points,)] = rec.at(path)
        np.testing.assert_allclose(points.positions.as_arrow_array().to_numpy(zero_copy_only=False).tolist(),
                                   [[1.0, 0.0, 0.05], [-2.0, 0.0, 0.05]], atol=1e-6)
    viz.log_message("cmd_vel", m.twist(0.2, 0.1))  # either cmd_vel type
    assert rec.at("plots/cmd_v") and rec.at("plots/cmd_w")
