"""`wolfnav scenarios generate`'s worlds: every kind at seeds 0..9 loads, has a checked path whose length
is the one recorded, and comes out as the same bytes for the same seed (pure Python, no processes)."""
from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from wolfnav.bench import worlds
from wolfnav.errors import InputError
from wolfnav.world.geometry import bounds_clearance, obstacle_sdf
from wolfnav.world.scenario import load_scenario

SEEDS = range(10)


def path_clearance(scenario, points: np.ndarray) -> float:
    """Least clearance of the robot's centre along the path, sampled every 5 mm with the sim's own geometry."""
    pts = np.concatenate([np.linspace(a, b, max(2, int(np.hypot(*(b - a)) / 0.005) + 2))
                          for a, b in zip(points[:-1], points[1:])])
    d = bounds_clearance(pts, scenario.bounds)
    for ob in scenario.static_obstacles:
        d = np.minimum(d, obstacle_sdf(ob, pts))
    return float(d.min())


@pytest.mark.parametrize("kind", worlds.KINDS)
def test_every_seed_gives_a_valid_world_with_its_checked_shortest_path(kind, tmp_path):
    paths = worlds.write_worlds(kind, 0, len(SEEDS), tmp_path)
    for seed, path in zip(SEEDS, paths):
        text = path.read_text()
        again, points = worlds.generate_checked(kind, seed)
        assert again == text, f"{kind} seed {seed}: not the same bytes twice"
        scenario = load_scenario(str(path))  # the loader's own checks (start, goal clear, every field)
        recorded = tomllib.loads(text)["meta"]["shortest_path_m"]
        length = float(np.hypot(*np.diff(points, axis=0).T).sum())
        assert math.isfinite(length) and recorded == pytest.approx(length, abs=1e-4)
        assert np.allclose(points[0], scenario.robot.start) and np.allclose(points[-1], scenario.robot.goal)
        assert path_clearance(scenario, points) >= scenario.robot.radius_m - 1e-6
        assert length >= math.dist(scenario.robot.start, scenario.robot.goal) - 1e-9


def test_kinds_follow_their_families():
    large = load_scenario_text(worlds.generate("large", 1, difficulty=1.0))
    assert 30.0 <= large.bounds[2] <= 60.0 and 270 <= len(large.obstacles) <= 300
    crowd = load_scenario_text(worlds.generate("crowd", 2, difficulty=1.0))
    movers = [o for o in crowd.obstacles if o.moving]
    assert 2 <= len(movers) <= 12
    assert all(0.2 <= (o.speed_mps or math.hypot(*o.velocity)) <= 0.8 for o in movers)
    assert worlds.generate("clutter", 3, 0.2) != worlds.generate("clutter", 4, 0.2)


def load_scenario_text(text: str):
    from wolfnav.world.scenario import parse_scenario

    return parse_scenario(tomllib.loads(text), source="generated")


@pytest.mark.parametrize("kind, seed, difficulty, field", [("maze", 0, 0.5, "KIND"), ("clutter", 0, 1.5, "--difficulty"),
                                                            ("clutter", -1, 0.5, "--seed")])
def test_bad_arguments_name_their_field(kind, seed, difficulty, field):
    with pytest.raises(InputError) as exc:
        worlds.generate(kind, seed, difficulty)
    assert exc.value.field == field


def test_meta_shortest_path_is_validated(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[world]\nbounds = [0.0, 0.0, 5.0, 5.0]\n[robot]\nradius = 0.2\nstart = [1.0, 1.0]\n'
                   'goal = [4.0, 4.0]\n[meta]\nshortest_path_m = -1.0\n')
    with pytest.raises(InputError) as exc:
        load_scenario(str(bad))
    assert exc.value.field == "meta.shortest_path_m"
