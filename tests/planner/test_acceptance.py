"""The acceptance check on paper-s1 with the paper's settings (W = 5, N = 20, K = 100), 50 seeds.

Runs once (module fixture), about 5 s on two cores. The figures it checks are those printed by
`wolfnav bench planning` (see services/planner/README.md).
"""
import math

import numpy as np
import pytest

from wolfnav.mapserver.raster import rasterize
from wolfnav.planner.core import PlannerConfig, create_plan
from wolfnav.bench.shortest import scenario_shortest_path
from wolfnav.world.scenario import load_scenario

SEEDS = range(50)


@pytest.fixture(scope="module")
def runs():
    sc = load_scenario("paper-s1")
    grid = rasterize(sc, 0.05)
    cfg = PlannerConfig(robot_radius_m=sc.robot.radius_m)
    shortest = scenario_shortest_path(sc, cfg.inflation_m).length_m
    out = {name: [create_plan(grid, sc.robot.start, sc.robot.goal, name, s, cfg) for s in SEEDS]
           for name in ("gsgwo", "gwo", "pso")}
    return shortest, out


def test_exact_shortest_is_between_straight_line_and_paper_best(runs):
    shortest, _ = runs
    assert math.hypot(10, 10) < shortest < 14.50
    assert shortest == pytest.approx(14.4424, abs=1e-3)


def test_gsgwo_feasible_in_every_seed_and_within_3_percent(runs):
    shortest, out = runs
    rs = out["gsgwo"]
    assert all(r.feasible for r in rs)
    raw = np.mean([r.length_m for r in rs])
    post = np.mean([r.post_length_m for r in rs])
    assert min(r.length_m for r in rs) >= shortest - 0.02  # grid rounding allows a hair below
    assert raw / shortest < 1.03
    assert post / shortest < 1.03
    assert post <= raw


def test_refined_plans_come_within_1_5_percent(runs):
    """Shortcutting plus the pattern search (the published path): 50 seeds at 1.2% above the exact
    shortest path, every one feasible and no longer than the optimizer's (README.md)."""
    shortest, out = runs
    rs = out["gsgwo"]
    assert all(r.post_length_m <= r.length_m + 1e-9 for r in rs)
    assert np.mean([r.post_length_m for r in rs]) / shortest < 1.015


def test_gsgwo_post_processed_mean_beats_gwo_and_pso(runs):
    _, out = runs
    mean = {n: np.mean([r.post_length_m for r in rs if r.feasible]) for n, rs in out.items()}
    assert mean["gsgwo"] < mean["gwo"] and mean["gsgwo"] < mean["pso"]


def test_gsgwo_raw_mean_beats_gwo_and_pso(runs):
    """The optimizer's own path (no shortcutting): gsgwo (Smax = 10) below GWO and PSO."""
    _, out = runs
    mean = {n: np.mean([r.length_m for r in rs if r.feasible]) for n, rs in out.items()}
    assert mean["gsgwo"] < mean["gwo"] and mean["gsgwo"] < mean["pso"]
