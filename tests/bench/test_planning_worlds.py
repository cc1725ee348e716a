"""`wolfnav bench planning` over many worlds, reduced: two small worlds (one a door of 2r + 0.1 m
that only the guided planner passes), judged by the bench's exact check, with the JSON read back."""
from __future__ import annotations

import argparse
import json

import pytest

from wolfnav.bench import planning
from wolfnav.errors import InputError

DOOR = """name = "door-0001"
[world]
bounds = [0.0, 0.0, 10.0, 10.0]
[robot]
radius = 0.2
start = [2.0, 2.0]
goal = [8.0, 8.0]
[[obstacle]]
type = "box"
center = [2.25, 5.0]
size = [4.5, 0.2]
angle = 0.0
[[obstacle]]
type = "box"
center = [7.5, 5.0]
size = [5.0, 0.2]
angle = 0.0
"""
OPEN = """name = "open-0001"
[world]
bounds = [-1.0, -1.0, 4.0, 2.0]
[robot]
radius = 0.2
start = [0.0, 0.0]
goal = [3.0, 1.0]
[meta]
shortest_path_m = 3.1623
"""


def _args(*argv) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    planning.add_arguments(p)
    return p.parse_args([str(a) for a in argv])


def test_plans_over_a_folder_are_judged_by_the_exact_check(tmp_path, capsys):
    worlds = tmp_path / "worlds"
    worlds.mkdir()
    (worlds / "door-0001.toml").write_text(DOOR)
    (worlds / "open-0001.toml").write_text(OPEN)
    out = tmp_path / "out"
    assert planning.main(_args(worlds, "--jobs", 2, "--out", out)) == 0
    (path,) = out.glob("planning-worlds-*.json")
    doc = json.loads(path.read_text())
    plans = {(p["name"], p["planner"]): p for p in doc["plans"]}
    assert len(plans) == 4
    door = plans[("door-0001", "gsgwo-guided")]
    assert door["feasible"] and door["planner_feasible"] and 1.0 <= door["ratio"] < 1.05  # shortest computed: no [meta]
    assert not plans[("door-0001", "gsgwo")]["feasible"]  # the paper's r + margin closes the door
    assert plans[("open-0001", "gsgwo-guided")]["ratio"] == pytest.approx(1.0, abs=1e-3)
    rows = {(r["kind"], r["planner"]): r for r in doc["rows"]}
    assert rows[("door", "gsgwo-guided")]["feasible"] == 1.0 and rows[("door", "gsgwo")]["infeasible"] == 1
    assert all(p["plan_ms"] > 0 and p["first_ms"] > 0 for p in doc["plans"])
    text = capsys.readouterr().out
    assert "door-0001 gsgwo seed 0: planner said" in text and "planning over 2 world(s) x 2 planner(s)" in text


def test_bad_planner_and_runs_are_input_errors(tmp_path):
    (tmp_path / "open-0001.toml").write_text(OPEN)
    with pytest.raises(InputError, match="unknown planner"):
        planning.main(_args(tmp_path, "--planners", "astar", "--out", tmp_path))
    with pytest.raises(InputError, match=">= 1"):
        planning.main(_args(tmp_path, "--runs", 0, "--out", tmp_path))
