"""Plans on small worlds: statuses with reasons, feasibility, lengths against the exact optimum."""
import math

import numpy as np
import pytest

from wolfnav.mapgrid import Grid
from wolfnav.mapserver.raster import rasterize
from wolfnav.planner.core import PlannerConfig, create_plan, get_planner, initial_pack, seeded_pack
from wolfnav.planner.pathcost import PathCost, clearance_field
from wolfnav.bench.shortest import scenario_shortest_path


def test_clearance_field_matches_a_disc(scenario_factory):
    sc = scenario_factory([dict(kind="circle", center=(5.0, 5.0), radius_m=1.0)])
    cf = clearance_field(rasterize(sc, 0.05))
    pts = np.array([[7.0, 5.0], [5.0, 3.5], [6.2, 6.2]])
    expect = np.hypot(pts[:, 0] - 5, pts[:, 1] - 5) - 1.0
    assert cf.lookup(pts[:, 0], pts[:, 1]) == pytest.approx(expect, abs=0.05)
    assert cf.lookup(np.array([5.0]), np.array([5.0]))[0] < -0.9  # deep inside: negative
    assert cf.lookup(np.array([0.5]), np.array([5.0]))[0] == pytest.approx(0.45, abs=0.05)  # the wall


def test_path_cost_straight_and_through_a_disc(scenario_factory):
    sc = scenario_factory([dict(kind="circle", center=(5.0, 5.0), radius_m=1.0)])
    cf = clearance_field(rasterize(sc, 0.05))
    cost = PathCost(cf, (1.0, 1.0), (9.0, 1.0), inflation_m=0.3)
    free = np.array([[3.0, 1.0, 5.0, 1.0, 7.0, 1.0]])
    assert cost(free)[0] == pytest.approx(8.0)
    assert cost.feasible(cost.points(free)[0])
    cost2 = PathCost(cf, (1.0, 5.0), (9.0, 5.0), inflation_m=0.3)
    length, pen, in_len, n_in = cost2.measure(cost2.points(np.array([[5.0, 5.0]])))
    assert length[0] == pytest.approx(8.0)
    assert in_len[0] == pytest.approx(2 * 1.3, abs=0.1)  # chord through the inflated disc
    assert pen[0] == pytest.approx(1.3 ** 2, rel=0.08)  # integral of (1.3 - |s|) over the chord
    assert n_in[0] > 0 and cost2(np.array([[5.0, 5.0]]))[0] > 8.0 + 8.0  # the flag: > 2 x straight
    # the batch gives each row its own cost
    both = cost2(np.array([[5.0, 5.0], [5.0, 8.0]]))
    assert both[0] > both[1]


def test_statuses_start_goal_occupied_and_no_map(scenario_factory):
    sc = scenario_factory([dict(kind="circle", center=(5.0, 5.0), radius_m=1.0)])
    grid = rasterize(sc, 0.05)
    assert create_plan(grid, (5.0, 5.0), (9.0, 9.0)).reason == "start_occupied"
    assert create_plan(grid, (1.0, 1.0), (5.5, 5.0)).reason == "goal_occupied"
    assert create_plan(grid, (1.0, 1.0), (6.2, 5.0)).reason == "goal_occupied"  # within the inflation
    assert create_plan(grid, (-3.0, 1.0), (9.0, 9.0)).reason == "start_outside_map"
    assert create_plan(grid, (1.0, 1.0), (30.0, 5.0)).reason == "goal_outside_map"  # issue 18 item 10
    assert create_plan(None, (1.0, 1.0), (9.0, 9.0)).reason == "no_map"
    r = create_plan(grid, (5.0, 5.0), (9.0, 9.0))
    assert not r.feasible and r.waypoints.shape == (0, 2) and math.isnan(r.length_m)


def test_walled_in_goal_is_unreachable_without_a_search(scenario_factory):
    walls = [dict(kind="box", center=c, size=s, angle_rad=0.0) for c, s in (
        ((8.0, 6.5), (3.0, 0.2)), ((8.0, 9.5), (3.0, 0.2)), ((6.5, 8.0), (0.2, 3.0)), ((9.5, 8.0), (0.2, 3.0)))]
    sc = scenario_factory(walls, goal=(8.0, 8.0))
    r = create_plan(rasterize(sc, 0.05), sc.robot.start, sc.robot.goal)
    assert r.reason == "unreachable" and not r.feasible
    assert r.evaluations == 0 and r.runs == 0  # decided by the connectivity check alone


def test_plan_around_a_disc_is_feasible_and_near_optimal(scenario_factory):
    sc = scenario_factory([dict(kind="circle", center=(5.0, 5.0), radius_m=1.5)])
    grid = rasterize(sc, 0.05)
    best = scenario_shortest_path(sc, 0.3).length_m
    for name in ("gsgwo", "gwo", "pso"):
        r = create_plan(grid, sc.robot.start, sc.robot.goal, name, seed=1)
        assert r.feasible and r.reason == "" and r.planner == name and r.seed == 1
        assert r.waypoints.shape == (7, 2)
        assert tuple(r.waypoints[0]) == (1.0, 1.0) and tuple(r.waypoints[-1]) == (9.0, 9.0)
        assert r.fitness == pytest.approx(r.length_m)
        assert best - 1e-6 <= r.post_length_m <= r.length_m <= best * 1.05
        cost = PathCost(clearance_field(grid), sc.robot.start, sc.robot.goal, 0.3)
        assert cost.feasible(r.post_waypoints) and cost.feasible(r.waypoints)


def test_same_seed_same_plan_and_planner_interface(scenario_factory):
    sc = scenario_factory([dict(kind="circle", center=(5.0, 5.0), radius_m=1.0)])
    grid = rasterize(sc, 0.1)
    a = create_plan(grid, sc.robot.start, sc.robot.goal, "gsgwo", seed=5)
    b = get_planner("gsgwo").create_plan(grid, sc.robot.start, sc.robot.goal, seed=5)
    assert np.array_equal(a.waypoints, b.waypoints) and a.fitness == b.fitness
    assert get_planner("pso", waypoints=3).config.waypoints == 3
    with pytest.raises(ValueError):
        get_planner("astar")


def test_initial_pack_bows_around_the_straight_line():
    rng = np.random.default_rng(0)
    X = initial_pack((0.0, 0.0), (10.0, 0.0), 200, 4, np.full(8, -20.0), np.full(8, 20.0), rng, 0.2, 0.0)
    P = X.reshape(200, 4, 2)
    assert P[:, :, 0] == pytest.approx(np.tile([2.0, 4.0, 6.0, 8.0], (200, 1)))  # no jitter: on the fractions
    side = P[:, :, 1] / np.sin(np.pi * np.array([0.2, 0.4, 0.6, 0.8]))
    assert np.allclose(side, side[:, :1])  # one bow per wolf
    assert np.abs(side).max() <= 2.0 + 1e-9 and np.abs(side).max() > 1.8


def test_no_feasible_path_after_restarts(scenario_factory):
    """A narrow slot the swarm cannot thread with one waypoint and a tiny budget."""
    walls = [dict(kind="box", center=(5.0, 2.3), size=(0.4, 4.6), angle_rad=0.0),
             dict(kind="box", center=(5.0, 7.7), size=(0.4, 4.6), angle_rad=0.0)]
    sc = scenario_factory(walls, start=(1.0, 5.0), goal=(9.0, 5.0))  # a 0.8 m slot at y = 5: open
    cfg = PlannerConfig(waypoints=1, population=4, iterations=2, restarts=1, bow_frac=0.4, jitter_frac=0.3)
    grid = rasterize(sc, 0.05)
    results = [create_plan(grid, (1.0, 1.0), (9.0, 1.0), "gwo", seed=s, config=cfg) for s in range(6)]
    failed = [r for r in results if not r.feasible]
    assert failed, "expected at least one of six tiny searches to fail"
    for r in failed:
        assert r.reason == "no_feasible_path" and r.runs == 2 and r.waypoints.shape == (3, 2)
        assert r.fitness > r.length_m  # the penalty is in the fitness


def test_restart_pack_is_seeded_around_the_best_path():
    rng = np.random.default_rng(0)
    init = np.zeros((10, 4))
    best = np.array([1.0, 2.0, 3.0, 4.0])
    out = seeded_pack(init, best, 0.5, np.full(4, -5.0), np.full(4, 3.5), rng, jitter_m=0.1)
    assert np.array_equal(out[0], [1.0, 2.0, 3.0, 3.5])  # the best itself, clipped to the box
    assert np.all(np.abs(out[1:5, :3] - best[:3]) <= 0.1) and np.all(out[1:5, 3] == 3.5)  # jittered, clipped
    assert not np.array_equal(out[1], out[2])
    assert np.all(out[5:] == 0.0)  # the rest of the fresh pack is kept
    assert out.shape == init.shape and not np.shares_memory(out, init)
