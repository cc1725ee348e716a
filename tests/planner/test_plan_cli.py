"""`wolfnav plan`: --json keys, exit codes 0 / 1 / 2 (docs/interfaces.md §2)."""
import json

import pytest

from wolfnav.cli import main

KEYS = {"waypoints", "length_m", "feasible", "fitness", "time_ms", "planner", "seed"}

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
    assert set(doc) == KEYS | {"reason"} and doc["waypoints"] == [] and doc["length_m"] is None
    code, out, _ = _run(["plan", str(path)], capsys)
    assert code == 1 and "unreachable" in out


@pytest.mark.parametrize("argv", [
    ["plan", "no-such-scenario"],
    ["plan", "paper-s1", "--iterations", "0"],
    ["plan", "paper-s1", "--resolution", "-1"],
    ["plan", "paper-s1", "--planner", "astar"],
])
def test_plan_bad_input_exits_2(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and err.strip()
