"""`wolfnav plan`: --json keys, exit codes 0 / 1 / 2 (docs/interfaces.md §2)."""
import json

import pytest

from wolfnav.cli import main

KEYS = {"waypoints", "length_m", "feasible", "fitness", "time_ms", "planner", "seed", "load_ms", "evaluations"}

WALLED = """
name = "walled"
[world]
bounds = [0.0, 0.0, 10.0, 10.0]
[robot]
radius = 0.2
start = [1.0, 1.0]
goal = [8.0, 8.0]
{walls}
"""
WALL = '[[obstacle]]\ntype = "box"\ncenter = [{x}, {y}]\nsize = [{w}, {h}]\nangle = 0.0\n'


def _run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_plan_json_keys_and_values(capsys):
    code, out, _ = _run(["plan", "paper-s1", "--json", "--seed", "3"], capsys)
    assert code == 0
    doc = json.loads(out.strip().splitlines()[-1])
    assert set(doc) == KEYS  # no "reason" when feasible
    assert doc["feasible"] is True and doc["planner"] == "gsgwo" and doc["seed"] == 3
    assert doc["waypoints"][0] == [0.0, 0.0] and doc["waypoints"][-1] == [10.0, 10.0]
    assert 14.44 <= doc["length_m"] <= doc["fitness"] + 1e-3  # post-processed <= raw = fitness
    raw_code, raw_out, _ = _run(["plan", "paper-s1", "--json", "--seed", "3", "--raw", "--planner", "pso"], capsys)
    raw = json.loads(raw_out)
    assert raw_code == 0 and raw["planner"] == "pso" and len(raw["waypoints"]) == 7  # start, 5, goal
    assert raw["length_m"] == pytest.approx(raw["fitness"], abs=1e-3)


def test_plan_evaluation_budget_is_reported_and_reproducible(capsys):
    # paper-s1 at seed 0 spends 3283 evaluations unbounded (a first run and a restart)
    runs = [json.loads(_run(["plan", "paper-s1", "--json", "--max-evaluations", "2000"], capsys)[1]) for _ in range(2)]
    assert runs[0]["feasible"] and runs[0]["evaluations"] <= 2000 + 2 * 20  # checked per iteration
    assert runs[0]["waypoints"] == runs[1]["waypoints"]


def test_plan_human_output(capsys):
    code, out, _ = _run(["plan", "paper-s1", "--waypoints", "3", "--iterations", "30"], capsys)
    assert code == 0 and "feasible" in out and "paper-s1" in out


def test_plan_unreachable_exits_1_with_reason(tmp_path, capsys):
    walls = "".join(WALL.format(x=x, y=y, w=w, h=h) for x, y, w, h in (
        (8.0, 6.5, 3.0, 0.2), (8.0, 9.5, 3.0, 0.2), (6.5, 8.0, 0.2, 3.0), (9.5, 8.0, 0.2, 3.0)))
    path = tmp_path / "walled.toml"
    path.write_text(WALLED.format(walls=walls))
    code, out, _ = _run(["plan", str(path), "--json"], capsys)
    doc = json.loads(out)
    assert code == 1 and doc["feasible"] is False and doc["reason"] == "unreachable"
    assert set(doc) == KEYS | {"reason", "handed_over"} and doc["waypoints"] == [] and doc["length_m"] is None
    assert doc["handed_over"] == "gsgwo: unreachable"  # and the guided planner's guide proved it
    code, out, _ = _run(["plan", str(path)], capsys)
    assert code == 1 and "unreachable" in out


def _door_file(tmp_path, width_m):
    """Walls across the map at y = 5 with one door [4.5, 4.5 + width] (cell-aligned at 0.05 m)."""
    x1 = 4.5 + width_m
    walls = WALL.format(x=2.25, y=5.0, w=4.5, h=0.2) + WALL.format(x=0.5 * (x1 + 10.0), y=5.0, w=10.0 - x1, h=0.2)
    path = tmp_path / f"door-{width_m:.2f}.toml"
    path.write_text(WALLED.format(walls=walls))
    return path


def test_plan_json_through_a_door_of_2r_plus_10cm_not_2r_minus_5cm(tmp_path, capsys):
    code, out, _ = _run(["plan", str(_door_file(tmp_path, 0.5)), "--planner", "gsgwo-guided", "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["feasible"] is True and doc["load_ms"] >= 0
    assert doc["waypoints"][0] == [1.0, 1.0] and doc["waypoints"][-1] == [8.0, 8.0]
    code, out, _ = _run(["plan", str(_door_file(tmp_path, 0.35)), "--planner", "gsgwo-guided", "--json"], capsys)
    doc = json.loads(out)
    assert code == 1 and doc["feasible"] is False and doc["reason"] == "unreachable"


def test_the_default_planner_hands_a_door_it_finds_closed_to_the_guided_one(tmp_path, capsys):
    """gsgwo at r + 0.1 m finds a 0.5 m door closed (`unreachable`, as the paper plans); the default
    hands the request to gsgwo-guided, which plans through it and says so; --no-fallback keeps
    gsgwo's own answer, and a door too narrow for the robot stays unreachable either way."""
    door = str(_door_file(tmp_path, 0.5))
    code, out, _ = _run(["plan", door, "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["feasible"] and doc["planner"] == "gsgwo-guided"
    assert doc["handed_over"] == "gsgwo: unreachable" and set(doc) == KEYS | {"handed_over"}
    code, out, _ = _run(["plan", door, "--json", "--no-fallback"], capsys)
    doc = json.loads(out)
    assert code == 1 and doc["planner"] == "gsgwo" and doc["reason"] == "unreachable" and "handed_over" not in doc
    code, out, _ = _run(["plan", door], capsys)
    assert "gsgwo: unreachable: handed to gsgwo-guided" in out
    code, out, _ = _run(["plan", str(_door_file(tmp_path, 0.35)), "--json"], capsys)
    doc = json.loads(out)
    assert code == 1 and doc["reason"] == "unreachable" and doc["handed_over"] == "gsgwo: unreachable"


@pytest.mark.parametrize("argv", [
    ["plan", "no-such-scenario"],
    ["plan", "paper-s1", "--iterations", "0"],
    ["plan", "paper-s1", "--resolution", "-1"],
    ["plan", "paper-s1", "--planner", "astar"],
    ["plan", "paper-s1", "--budget-ms", "-5"],
    ["plan", "paper-s1", "--max-evaluations", "-1"],
])
def test_plan_bad_input_exits_2(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and err.strip()


def _office(tmp_path):
    """paper-s1's static map as a ROS map_server map (YAML beside its PGM)."""
    from wolfnav.mapserver.raster import rasterize
    from wolfnav.mapserver.rosmap import save_map
    from wolfnav.world.scenario import load_scenario

    return str(save_map(rasterize(load_scenario("paper-s1"), 0.05), tmp_path / "office.yaml"))


def test_plan_on_a_ros_map_yaml_with_start_and_goal(tmp_path, capsys):
    office = _office(tmp_path)
    code, out, _ = _run(["plan", "--map", office, "--start", "0,0,0.5", "--goal", "10,10", "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["feasible"]
    assert doc["waypoints"][0] == [0.0, 0.0] and doc["waypoints"][-1] == [10.0, 10.0]
    # the same map as the scenario's: the same plan as `wolfnav plan paper-s1`
    _, out2, _ = _run(["plan", "paper-s1", "--json"], capsys)
    assert doc["waypoints"] == json.loads(out2)["waypoints"]


def test_plan_on_a_ros_map_takes_the_robot_radius_from_a_parameters_file(tmp_path, capsys):
    office = _office(tmp_path)
    params = tmp_path / "p.yaml"
    params.write_text("robot:\n  ros__parameters:\n    radius_m: 3.0\n")  # no room anywhere for that disc
    code, out, _ = _run(["plan", "--map", office, "--start", "0,0", "--goal", "10,10", "--json",
                         "--params", str(params)], capsys)
    assert code == 1 and json.loads(out)["reason"] == "start_occupied"


@pytest.mark.parametrize("extra, word", [
    (["--start", "0,0"], "--goal: needed with --map"),
    (["--start", "0,0", "--goal", "10,10,1"], "--goal: expected X,Y"),
    (["--start", "0,0", "--goal", "10,10", "--resolution", "0.1"], "--resolution"),
    (["paper-s1", "--start", "0,0", "--goal", "10,10"], "not both"),
])
def test_plan_on_a_ros_map_bad_input_is_one_line(tmp_path, capsys, extra, word):
    code, _, err = _run(["plan", "--map", _office(tmp_path), *extra], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and word in err, err
