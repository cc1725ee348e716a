"""`wolfnav bench nav` reduced: each suite on one or two tiny runs (real `wolfnav run`s, --jobs 2),
and its pure parts (world choice, methods, table rows)."""
from __future__ import annotations

import argparse
import json

import pytest

from wolfnav.bench import barn, nav
from wolfnav.errors import InputError
from wolfnav.world.scenario import load_scenario

SHORT_TRIP = """name = "short-trip"
[world]
bounds = [-1.0, -1.0, 3.0, 1.0]
[robot]
radius = 0.2
start = [0.0, 0.0]
goal = [1.5, 0.0]
goal_tolerance = 0.3
[meta]
shortest_path_m = 1.5
"""


def _args(*argv) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    nav.add_arguments(p)
    return p.parse_args([str(a) for a in argv])


def _doc(out) -> dict:
    (path,) = out.glob("nav-*.json")
    return json.loads(path.read_text())


def test_barn_archive_has_the_250_worlds_with_their_shortest_length(tmp_path):
    files = barn.extract(tmp_path)
    assert len(files) == 250 and files[0].name == "barn-001.toml"
    first = load_scenario(str(files[0]))
    assert first.robot.start == (-2.25, 3.0) and first.robot.goal == (-2.25, 13.0)
    assert 10.0 <= nav.shortest_of(files[0], first) < 12.0


def test_methods_worlds_and_rows():
    assert nav.parse_methods(None, barn=True) == ["gsgwo+idwa"]
    assert nav.parse_methods(None, barn=False) == list(nav.DEFAULT_METHODS)
    with pytest.raises(InputError):
        nav.parse_methods("gsgwo+idwa,vfh", barn=False)
    with pytest.raises(InputError):
        nav.world_files(_args("--suite", "barn", "--generate", "clutter"), None)
    assert nav.kind_of("barn-012") == "barn" and nav.kind_of("paper-dyn-3") == "paper-dyn"
    runs = [{"outcome": "success", "success": True, "sim_time_s": 10.0, "path_ratio": 1.1, "spl": 0.9,
             "barn_score": 0.5, "plan_feasible": True, "replans": 0, "recoveries": 0},
            {"outcome": "contact", "success": False, "at_fault": True, "sim_time_s": 3.0, "path_ratio": 0.3,
             "spl": 0.0, "barn_score": 0.0, "plan_feasible": True, "replans": 2, "recoveries": 1},
            {"outcome": "error", "success": False}]
    row = nav.summarise(runs)
    assert row["runs"] == 2 and row["errors"] == 1 and row["success"] == 0.5 and row["at_fault"] == 0.5
    assert row["time_s"] == 10.0 and row["spl"] == 0.45 and row["replans"] == 1.0


@pytest.mark.process
def test_folder_suite_success_keeps_no_recording(tmp_path):
    worlds = tmp_path / "worlds"
    worlds.mkdir()
    (worlds / "short-trip.toml").write_text(SHORT_TRIP)
    out = tmp_path / "out"
    assert nav.main(_args(worlds, "--methods", "gsgwo+idwa", "--jobs", 2, "--timeout", 30, "--out", out)) == 0
    doc = _doc(out)
    (run,) = doc["runs"]
    assert run["outcome"] == "success" and run["spl"] > 0.8 and run["shortest_m"] == 1.5
    assert not list(out.glob("nav-*/failures/*.mcap"))
    assert (out / f"{doc['folder'].split('/')[-1]}" / "failures.txt").read_text() == ""


@pytest.mark.process
def test_barn_and_generated_suites_keep_each_failure(tmp_path):
    # 3 sim seconds: too short for any of these worlds, so every run is a failure to file
    out = tmp_path / "barn"
    assert nav.main(_args("--suite", "barn", "--sample", 1, "--jobs", 2, "--timeout", 3, "--out", out)) == 0
    doc = _doc(out)
    assert [r["name"] for r in doc["runs"]] == ["barn-001"]
    assert set(doc["barn"]["gsgwo+idwa"]) >= {"success", "collision", "timeout", "mean_time_s", "score"}
    assert doc["barn_baseline"]["score"] == 0.1693
    for run in doc["runs"]:
        assert run["outcome"] == "timeout", run
        assert (tmp_path / run["log"]).exists() and (tmp_path / run["plot"]).stat().st_size > 1000
    lines = (out / doc["folder"].split("/")[-1] / "failures.txt").read_text().splitlines()
    assert len(lines) == 1 and lines[0].startswith("barn-001 gsgwo+idwa seed 0: timeout at")

    out = tmp_path / "gen"
    assert nav.main(_args("--generate", "clutter", "--count", 1, "--seed", 5, "--methods", "dwa", "--jobs", 2,
                          "--timeout", 3, "--out", out)) == 0
    (row,) = _doc(out)["rows"]
    assert row["kind"] == "clutter" and row["method"] == "dwa" and row["runs"] == 1 and row["errors"] == 0


@pytest.mark.process
def test_packaged_suite_runs_a_sample(tmp_path):
    assert nav.main(_args("--suite", "packaged", "--sample", 1, "--methods", "dwa", "--jobs", 2, "--timeout", 3,
                          "--out", tmp_path)) == 0
    (run,) = _doc(tmp_path)["runs"]
    assert run["outcome"] in ("success", "timeout", "contact") and run["exit_code"] in (0, 1)

