"""Scenario loading (docs/interfaces.md §5): good files load to the model, every bad one names its field."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from wolfnav.errors import InputError
from wolfnav.world.scenario import list_scenarios, load_scenario, scenario_path

REPO = Path(__file__).resolve().parents[2]

GOOD = """
name = "t"
description = "a test world"

[world]
bounds = [-1.0, -1.0, 11.0, 11.0]

[robot]
radius = 0.2
start = [0.0, 0.0]
goal = [10.0, 10.0]
goal_tolerance = 0.3
max_speed = 1.0
max_decel = 0.5

[lidar]
beams = 180
range_max = 6.0
noise_std = 0.01

[[obstacle]]
type = "circle"
center = [3.0, 3.0]
radius = 0.5

[[obstacle]]
type = "box"
center = [8.0, 5.0]
size = [0.8, 0.4]
angle = 0.5
velocity = [-0.3, 0.0]

[[obstacle]]
type = "circle"
radius = 0.3
waypoints = [[2.0, 8.0], [8.0, 8.0]]
speed = 0.4
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def edit(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


def test_good_file_loads_into_the_model(tmp_path):
    sc = load_scenario(write(tmp_path, GOOD))
    assert (sc.name, sc.description, sc.bounds) == ("t", "a test world", (-1.0, -1.0, 11.0, 11.0))
    assert sc.robot.radius_m == 0.2 and sc.robot.goal_tolerance_m == 0.3
    assert sc.robot.heading0 == pytest.approx(math.pi / 4)  # faces the goal
    assert sc.robot.limits.max_speed_mps == 1.0 and sc.robot.limits.max_decel_mps2 == 0.5
    assert sc.robot.limits.max_accel_mps2 == 0.2  # untouched default (Table 4)
    assert (sc.lidar.beams, sc.lidar.range_max_m, sc.lidar.noise_std_m, sc.lidar.range_min_m) == (180, 6.0, 0.01, 0.05)
    a, b, c = sc.obstacles
    assert (a.index, a.kind, a.center, a.radius_m, a.moving) == (0, "circle", (3.0, 3.0), 0.5, False)
    assert (b.kind, b.size, b.angle_rad, b.velocity) == ("box", (0.8, 0.4), 0.5, (-0.3, 0.0))
    assert (c.center, c.waypoints, c.speed_mps) == ((2.0, 8.0), ((2.0, 8.0), (8.0, 8.0)), 0.4)
    assert sc.source == str(tmp_path / "s.toml")


def test_heading_and_default_name(tmp_path):
    text = edit(GOOD, "start = [0.0, 0.0]", "start = [0.0, 0.0, 1.5]").replace('name = "t"\n', "")
    sc = load_scenario(write(tmp_path, text, "my-world.toml"))
    assert sc.robot.heading0 == 1.5 and sc.name == "my-world"


def test_packaged_names_resolve():
    assert scenario_path("paper-s2").name == "paper-s2.toml"
    assert load_scenario("paper-s2").source == str(scenario_path("paper-s2"))
    assert ("paper-s2", load_scenario("paper-s2").description) in list_scenarios()


BAD = [
    # (what, old text, new text, field, words in the reason)
    ("wrong type", "radius = 0.2", 'radius = "big"', "robot.radius", "must be a number"),
    ("bool is not a number", "radius = 0.5", "radius = true", "obstacle[0].radius", "must be a number"),
    ("unknown top key", 'name = "t"', 'name = "t"\ncolour = "red"', "colour", "unknown key"),
    ("unknown robot key", "radius = 0.2", "radius = 0.2\nwheels = 4", "robot.wheels", "unknown key"),
    ("unknown obstacle key", "angle = 0.5", "angle = 0.5\nmass = 3.0", "obstacle[1].mass", "unknown key"),
    ("unknown lidar key", "beams = 180", "beams = 180\nhz = 5", "lidar.hz", "unknown key"),
    ("missing robot key", "goal = [10.0, 10.0]\n", "", "robot.goal", "missing"),
    ("missing table", "[world]\nbounds = [-1.0, -1.0, 11.0, 11.0]\n", "", "world", "missing"),
    ("missing radius", "center = [3.0, 3.0]\nradius = 0.5", "center = [3.0, 3.0]", "obstacle[0].radius", "missing"),
    ("missing center", "center = [3.0, 3.0]\n", "", "obstacle[0].center", "missing"),
    ("missing type", 'type = "box"\n', "", "obstacle[1].type", "missing"),
    ("bad type", 'type = "box"', 'type = "triangle"', "obstacle[1].type", '"circle" or "box"'),
    ("negative radius", "radius = 0.5", "radius = -0.5", "obstacle[0].radius", "positive"),
    ("zero robot radius", "radius = 0.2", "radius = 0.0", "robot.radius", "positive"),
    ("zero size", "size = [0.8, 0.4]", "size = [0.8, 0.0]", "obstacle[1].size", "positive"),
    ("short size", "size = [0.8, 0.4]", "size = [0.8]", "obstacle[1].size", "2 numbers"),
    ("box radius", "size = [0.8, 0.4]", "size = [0.8, 0.4]\nradius = 1.0", "obstacle[1].radius", "only a circle"),
    ("circle size", "radius = 0.5", "radius = 0.5\nsize = [1.0, 1.0]", "obstacle[0].size", "only a box"),
    ("nan", "center = [3.0, 3.0]", "center = [nan, 3.0]", "obstacle[0].center[0]", "finite"),
    ("inf", "goal_tolerance = 0.3", "goal_tolerance = inf", "robot.goal_tolerance", "finite"),
    ("bad bounds", "bounds = [-1.0, -1.0, 11.0, 11.0]", "bounds = [11.0, -1.0, -1.0, 11.0]", "world.bounds", "xmax > xmin"),
    ("start outside", "start = [0.0, 0.0]", "start = [-3.0, 0.0]", "robot.start", "outside the bounds"),
    ("start at a wall", "start = [0.0, 0.0]", "start = [-0.9, 0.0]", "robot.start", "within the robot radius"),
    ("goal outside", "goal = [10.0, 10.0]", "goal = [10.0, 12.0]", "robot.goal", "outside the bounds"),
    ("goal inside obstacle", "goal = [10.0, 10.0]", "goal = [3.1, 3.0]", "robot.goal", "inside obstacle[0]"),
    ("start near obstacle", "start = [0.0, 0.0]", "start = [3.65, 3.0]", "robot.start", "within the robot radius (0.2 m) of obstacle[0]"),
    ("start on a mover", "start = [0.0, 0.0]", "start = [8.0, 5.1]", "robot.start", "obstacle[1] (a moving one"),
    ("one waypoint", "waypoints = [[2.0, 8.0], [8.0, 8.0]]", "waypoints = [[2.0, 8.0]]", "obstacle[2].waypoints", "at least 2"),
    ("bad waypoint", "waypoints = [[2.0, 8.0], [8.0, 8.0]]", "waypoints = [[2.0, 8.0], [8.0]]", "obstacle[2].waypoints[1]", "2 numbers"),
    ("degenerate loop", "waypoints = [[2.0, 8.0], [8.0, 8.0]]", "waypoints = [[2.0, 8.0], [2.0, 8.0]]", "obstacle[2].waypoints", "no length"),
    ("zero speed", "speed = 0.4", "speed = 0.0", "obstacle[2].speed", "positive"),
    ("negative speed", "speed = 0.4", "speed = -1.0", "obstacle[2].speed", "positive"),
    ("no speed", "speed = 0.4\n", "", "obstacle[2].speed", "missing"),
    ("speed without waypoints", "velocity = [-0.3, 0.0]", "velocity = [-0.3, 0.0]\nspeed = 1.0", "obstacle[1].speed", "only applies with waypoints"),
    ("velocity and waypoints", "speed = 0.4", "speed = 0.4\nvelocity = [1.0, 0.0]", "obstacle[2].waypoints", "not both"),
    ("center off the patrol", "radius = 0.3\n", "radius = 0.3\ncenter = [5.0, 5.0]\n", "obstacle[2].center", "first waypoint"),
    ("zero max speed", "max_speed = 1.0", "max_speed = 0.0", "robot.max_speed", "positive"),
    ("negative decel", "max_decel = 0.5", "max_decel = -0.5", "robot.max_decel", "positive"),
    ("min speed above zero", "max_speed = 1.0", "max_speed = 1.0\nmin_speed = 0.5", "robot.min_speed", "able to stop"),
    ("zero beams", "beams = 180", "beams = 0", "lidar.beams", "at least 1"),
    ("float beams", "beams = 180", "beams = 180.5", "lidar.beams", "integer"),
    ("range order", "range_max = 6.0", "range_max = 6.0\nrange_min = 7.0", "lidar.range_max", "greater than range_min"),
    ("fov too wide", "beams = 180", "beams = 180\nfov = 7.0", "lidar.fov", "at most 2π"),
    ("negative noise", "noise_std = 0.01", "noise_std = -0.01", "lidar.noise_std", "negative"),
    ("zero rate", "beams = 180", "beams = 180\nrate = 0", "lidar.rate", "positive"),
]


@pytest.mark.parametrize("what,old,new,field,reason", BAD, ids=[b[0] for b in BAD])
def test_bad_scenario_names_file_field_and_reason(tmp_path, what, old, new, field, reason):
    path = write(tmp_path, edit(GOOD, old, new))
    with pytest.raises(InputError) as exc:
        load_scenario(path)
    assert exc.value.source == str(path)
    assert exc.value.field == field
    assert reason in exc.value.reason
    assert str(exc.value) == f"{path}: {field}: {exc.value.reason}"


def test_obstacle_must_be_an_array_of_tables(tmp_path):
    text = "obstacle = 3\n" + GOOD.split("[[obstacle]]")[0]
    with pytest.raises(InputError) as exc:
        load_scenario(write(tmp_path, text))
    assert exc.value.field == "obstacle"


def test_toml_syntax_error_names_the_file(tmp_path):
    path = write(tmp_path, GOOD + "\n[robot\n")
    with pytest.raises(InputError) as exc:
        load_scenario(path)
    assert exc.value.source == str(path) and "not valid TOML" in exc.value.reason


def test_unknown_name_lists_the_packaged_ones():
    with pytest.raises(InputError) as exc:
        load_scenario("no-such-world")
    assert exc.value.source == "no-such-world"
    assert "paper-s2" in exc.value.reason


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "wolfnav.cli", *args], cwd=REPO, capture_output=True, text=True,
                          timeout=60)


def test_wolfnav_scenarios_lists_names_and_descriptions():
    out = run_cli("scenarios")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    for name, description in list_scenarios():
        assert any(line.split()[0] == name and description in line for line in lines)
    assert any("paper-s2" in line and "(default)" in line for line in lines)


def test_wolfnav_scenarios_json():
    out = run_cli("scenarios", "--json")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout.splitlines()[-1])
    assert [(r["name"], r["description"]) for r in rows] == list_scenarios()
    assert [r["name"] for r in rows if r["default"]] == ["paper-s2"]
    assert all(Path(r["path"]).is_file() for r in rows)


def test_the_json_schema_names_the_keys_the_loader_takes():
    from wolfnav.world import scenario as loader

    schema = json.loads((REPO / "schemas" / "scenario.schema.json").read_text())
    props = schema["properties"]
    assert set(props) == loader._TOP_KEYS
    assert set(props["robot"]["properties"]) == loader._ROBOT_KEYS
    assert set(props["lidar"]["properties"]) == set(loader._LIDAR_KEYS)
    assert set(schema["$defs"]["obstacle"]["properties"]) == loader._OBSTACLE_KEYS
    assert set(props["world"]["properties"]) == {"bounds"}
