"""`report/view/replay --last` (the newest recording under logs/) and the report figure's title and legend."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
from types import SimpleNamespace

import pytest

from wolfnav.errors import InputError
from wolfnav.logs.latest import chosen_log, newest_recording
from wolfnav.logs.reader import read_log
from wolfnav.recorder.core import Recorder
from wolfnav.recorder.writer import LogWriter
from wolfnav.report.plot import draw_run
from wolfnav.schemas import codec
from wolfnav.schemas import messages as m
from tests.logs._logs import T0_NS, map_bytes, odom_bytes
from tests.procs import REPO, wolfnav_cmd

DATA = REPO / "tests" / "data" / "paper-s1.mcap"


def _touch(path, mtime_s: int) -> None:
    path.write_bytes(b"")
    os.utime(path, (mtime_s, mtime_s))


def test_newest_recording_is_by_time_and_skips_parts_and_subfolders(tmp_path):
    _touch(tmp_path / "paper-s2-20261216T100000Z.mcap", 1_000)
    _touch(tmp_path / "u-trap-20261216T090000Z.mcap", 2_000)  # older name, newer file
    _touch(tmp_path / "u-trap-20261216T090000Z.part2.mcap", 3_000)  # a restart's tail, not a recording
    _touch(tmp_path / "notes.txt", 4_000)
    (tmp_path / "bench").mkdir()
    _touch(tmp_path / "bench" / "x.mcap", 5_000)
    assert newest_recording(tmp_path).name == "u-trap-20261216T090000Z.mcap"


def test_last_needs_a_recording_and_excludes_a_named_log(tmp_path):
    with pytest.raises(InputError, match="no recording"):
        newest_recording(tmp_path)
    with pytest.raises(InputError, match="not both"):
        chosen_log(SimpleNamespace(log="a.mcap", last=True), tmp_path)
    with pytest.raises(InputError, match="--last"):
        chosen_log(SimpleNamespace(log=None, last=False), tmp_path)
    assert chosen_log(SimpleNamespace(log="a.mcap", last=False), tmp_path) == "a.mcap"


def _run(cwd, *args):
    return subprocess.run(wolfnav_cmd(*args), cwd=cwd, capture_output=True, text=True, timeout=60)


def test_report_and_view_last_take_the_newest_of_two_runs(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    shutil.copy(DATA, logs / "paper-s1-20261216T100000Z.mcap")
    shutil.copy(DATA, logs / "paper-s1-20261216T110000Z.mcap")  # the glob paper-s1-*.mcap matches both
    os.utime(logs / "paper-s1-20261216T100000Z.mcap", (2_000, 2_000))
    os.utime(logs / "paper-s1-20261216T110000Z.mcap", (1_000, 1_000))
    out = _run(tmp_path, "report", "--last", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.splitlines()[-1])["reached"] is True
    assert out.stderr.strip() == "wolfnav report: --last is logs/paper-s1-20261216T100000Z.mcap"
    text = _run(tmp_path, "report", "--last")
    assert text.returncode == 0 and text.stdout.splitlines()[0] == "logs/paper-s1-20261216T100000Z.mcap"
    view = _run(tmp_path, "view", "--last", "-o", "run.rrd")
    assert view.returncode == 0, view.stderr
    assert (tmp_path / "run.rrd").stat().st_size > 0


@pytest.mark.parametrize("command", ["report", "view", "replay"])
def test_last_without_recordings_or_with_a_log_exits_2_with_one_line(tmp_path, command):
    for args in (["--last"], [str(DATA), "--last"], []):
        out = _run(tmp_path, command, *args)
        assert out.returncode == 2, (args, out.stderr)
        assert out.stderr.strip().count("\n") == 0 and "Traceback" not in out.stderr, out.stderr


def _obstacles(t_s: float) -> bytes:
    static = m.marker(t_s, 0, "box", 3.0, 3.0, 0.0, 0.8, 0.8)
    moving = m.marker(t_s, 1, "circle", 8.0 - 0.3 * t_s, 5.0, 0.0, 0.6, 0.6)
    return codec.encode("visualization_msgs/msg/MarkerArray", m.marker_array([static, moving]))


def _figure_log(path: str, scenario_meta: str):
    rec = Recorder(LogWriter(path, "", {"scenario": scenario_meta}))
    written = [("map", map_bytes()),
               ("goal_pose", codec.encode("geometry_msgs/msg/PoseStamped", m.pose_stamped(0.0, 2.0, 0.0))),
               ("plan", codec.encode("nav_msgs/msg/Path", m.path(0.0, [(0.0, 0.0), (2.0, 0.0)])))]
    for k in range(10):
        written += [("odom", odom_bytes(0.1 * k)), ("sim/obstacles", _obstacles(0.1 * k))]
    for n, (key, data) in enumerate(written):
        rec.received[key] += 1
        rec.on_message(key, data, T0_NS + n * 1000)
    rec.finish()
    return read_log(path)


def test_figure_is_titled_by_the_scenario_name_and_its_legend_names_the_obstacles(tmp_path):
    log = _figure_log(str(tmp_path / "f.mcap"), "/home/someone/wolfnav/sim2d/scenarios/u-trap.toml")
    fig = draw_run(log, {"reached": False, "time_s": 1.0, "path_length_m": 0.9, "collisions": 0})
    ax = fig.axes[0]
    assert ax.get_title().startswith("u-trap  reached=False") and "/" not in ax.get_title()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    for want in ("global plan", "trajectory", "start", "goal", "static obstacle",
                 "moving obstacle (last position)", "moving obstacle track", "occupied (map)"):
        assert want in labels, (want, labels)
    assert len(labels) == len(set(labels))


def test_figure_of_a_log_without_metadata_is_titled_by_its_file(tmp_path):
    log = _figure_log(str(tmp_path / "run-7.mcap"), "")
    assert draw_run(log).axes[0].get_title() == "run-7"
