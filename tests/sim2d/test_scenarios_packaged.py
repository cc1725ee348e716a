"""Every packaged scenario loads, is solvable on its static map, and its moving obstacles matter."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from wolfnav.world.geometry import bounds_clearance, obstacle_sdf
from wolfnav.world.motion import obstacle_position
from wolfnav.world.scenario import DEFAULT_SCENARIO, list_scenarios, load_scenario
from wolfnav.sim2d.world import Sim

NAMES = [n for n, _ in list_scenarios()]
GRID_M = 0.05


def free_grid(sc):
    """Cell centers on a GRID_M grid and which are free for the robot's center: static obstacles and
    walls inflated by the robot radius (the configuration space, sampled)."""
    xmin, ymin, xmax, ymax = sc.bounds
    xs = np.arange(xmin + GRID_M / 2, xmax, GRID_M)
    ys = np.arange(ymin + GRID_M / 2, ymax, GRID_M)
    pts = np.stack(np.meshgrid(xs, ys), axis=-1)  # (rows = y, cols = x, 2)
    clear = bounds_clearance(pts, sc.bounds)
    for o in sc.static_obstacles:
        clear = np.minimum(clear, obstacle_sdf(o, pts))
    return xs, ys, clear > sc.robot.radius_m


def cell(xs, ys, p):
    return int(np.argmin(np.abs(ys - p[1]))), int(np.argmin(np.abs(xs - p[0])))


def test_the_expected_scenarios_are_packaged():
    expected = {"paper-s1", "paper-s2", "corridor", "u-trap", *(f"paper-dyn-{k}" for k in range(1, 7))}
    assert expected <= set(NAMES)
    assert DEFAULT_SCENARIO in NAMES
    assert all(d for _, d in list_scenarios())


@pytest.mark.parametrize("name", NAMES)
def test_packaged_scenario_is_solvable(name):
    sc = load_scenario(name)
    assert sc.name == name
    xs, ys, free = free_grid(sc)
    labels, _ = ndimage.label(free)  # 4-connected: a path never squeezes between diagonal cells
    a, b = labels[cell(xs, ys, sc.robot.start)], labels[cell(xs, ys, sc.robot.goal)]
    assert a != 0 and a == b, f"{name}: no grid path from start to goal"


@pytest.mark.parametrize("k", range(1, 7))
def test_dynamic_scenarios_add_movers_that_cross_the_route(k):
    sc = load_scenario(f"paper-dyn-{k}")
    s2 = load_scenario("paper-s2")
    assert [o.center for o in sc.static_obstacles] == [o.center for o in s2.static_obstacles]
    assert len(sc.moving_obstacles) == k
    kinds = {(o.kind, o.waypoints is not None) for o in sc.moving_obstacles}
    if k >= 2:
        assert ("box", False) in kinds and ("circle", True) in kinds  # both kinds of motion
    # Each mover comes within 1 m of the straight start→goal segment at some t in [5, 40] s.
    (sx, sy), (gx, gy) = sc.robot.start, sc.robot.goal
    ux, uy = (gx - sx) / math.dist((sx, sy), (gx, gy)), (gy - sy) / math.dist((sx, sy), (gx, gy))
    length = math.dist((sx, sy), (gx, gy))
    for o in sc.moving_obstacles:
        near = []
        for t in np.arange(5.0, 40.0, 0.1):
            x, y = obstacle_position(o, t)
            along = min(max((x - sx) * ux + (y - sy) * uy, 0.0), length)
            near.append(math.hypot(x - sx - along * ux, y - sy - along * uy))
        assert min(near) < 1.0, f"obstacle[{o.index}] never crosses the route"


def test_u_trap_sits_on_the_straight_line():
    sc = load_scenario("u-trap")
    (sx, sy), (gx, gy) = sc.robot.start, sc.robot.goal
    line = np.stack([np.linspace(sx, gx, 500), np.linspace(sy, gy, 500)], axis=-1)
    hits = [o.index for o in sc.obstacles if (obstacle_sdf(o, line) < 0).any()]
    assert len(hits) == 1  # the back wall blocks the line; the arms lie beside it
    # Inside the U, facing the goal, the lidar sees boxes ahead and on both sides, and nothing behind:
    # the mouth faces the start.
    u = 7.0
    inside = (u / math.sqrt(2), u / math.sqrt(2), math.pi / 4)
    sim = Sim(sc)
    ranges = sim.lidar.scan(inside, sim.shapes())
    at = {deg: ranges[int(round((math.radians(deg) - sim.lidar.angle_min_rad) / sim.lidar.angle_increment_rad))]
          for deg in (-90, 0, 90, -180)}
    assert at[0] == pytest.approx(1.0, abs=1e-3)  # (file rounds to 0.1 mm) back wall's inner face at u = 8.0
    assert at[90] == pytest.approx(1.5, abs=1e-3) and at[-90] == pytest.approx(1.5, abs=1e-3)
    assert at[-180] == math.inf


def test_corridor_doorways_are_at_least_two_and_a_half_diameters():
    sc = load_scenario("corridor")
    xs, ys, free = free_grid(sc)
    d = 2 * sc.robot.radius_m
    band = (ys > 4.0) & (ys < 6.0)  # the corridor's inside
    # Along each doorway's x, the free opening for the robot's center plus its diameter is the door.
    for x in (1.5, 3.8, 6.2, 8.5):
        col = free[band, int(np.argmin(np.abs(xs - x)))].astype(int)
        runs = np.diff(np.flatnonzero(np.diff(np.r_[0, col, 0])))[::2]
        assert len(runs) == 1  # one doorway through each wall
        door_m = runs[0] * GRID_M + d
        assert 2.5 * d - GRID_M <= door_m <= 3.0 * d
