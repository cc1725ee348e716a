"""Plans on small worlds: statuses with reasons, feasibility, lengths against the exact optimum."""
import math

import numpy as np
import pytest

from wolfnav.mapgrid import Grid
from wolfnav.mapserver.raster import rasterize
from wolfnav.planner.core import (PlannerConfig, create_plan, get_planner, guide_path, initial_pack, seeded_pack,
                                  soft_costs)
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
    own = PlannerConfig(fallback=False)  # the paper's way's own statuses (the default hands some over)
    assert create_plan(grid, (5.0, 5.0), (9.0, 9.0), config=own).reason == "start_occupied"
    assert create_plan(grid, (1.0, 1.0), (5.5, 5.0), config=own).reason == "goal_occupied"
    assert create_plan(grid, (1.0, 1.0), (6.2, 5.0), config=own).reason == "goal_occupied"  # within the inflation
    # the guided planner: lethal below r only; the soft zone beyond is allowed, and paid
    assert create_plan(grid, (1.0, 1.0), (6.15, 5.0), "gsgwo-guided").reason == "goal_occupied"
    assert create_plan(grid, (1.0, 1.0), (6.25, 5.0), "gsgwo-guided").feasible
    assert create_plan(grid, (1.0, 1.0), (6.25, 5.0), config=own).reason == "goal_occupied"  # r + margin
    handed = create_plan(grid, (1.0, 1.0), (6.25, 5.0))  # the default: the guided planner's answer
    assert handed.feasible and handed.handed_over == "gsgwo: goal_occupied"
    assert create_plan(grid, (1.0, 1.0), (5.5, 5.0)).reason == "goal_occupied"  # inside r: for both
    assert create_plan(grid, (-3.0, 1.0), (9.0, 9.0)).reason == "start_outside_map"
    assert create_plan(grid, (1.0, 1.0), (30.0, 5.0)).reason == "goal_outside_map"  # issue 18 item 10
    assert create_plan(grid, (1.0, 1.0), (30.0, 5.0), "gsgwo-guided").reason == "goal_outside_map"
    assert create_plan(None, (1.0, 1.0), (9.0, 9.0)).reason == "no_map"
    r = create_plan(grid, (5.0, 5.0), (9.0, 9.0), config=own)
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


def test_guided_plan_around_a_disc_keeps_off_it_and_is_near_optimal(scenario_factory):
    """The guided planner: W from the guide (not 5), feasible at r, a little off the lethal edge
    (the soft zone is paid), within 2% of the exact shortest path at r."""
    sc = scenario_factory([dict(kind="circle", center=(5.0, 5.0), radius_m=1.5)])
    grid = rasterize(sc, 0.05)
    best = scenario_shortest_path(sc, 0.2).length_m
    r = create_plan(grid, sc.robot.start, sc.robot.goal, "gsgwo-guided", seed=1)
    assert r.feasible and r.waypoints.shape != (7, 2)
    assert tuple(r.post_waypoints[0]) == (1.0, 1.0) and tuple(r.post_waypoints[-1]) == (9.0, 9.0)
    assert best - 0.02 <= r.post_length_m <= best * 1.02
    assert PathCost(clearance_field(grid), sc.robot.start, sc.robot.goal, 0.2).feasible(r.post_waypoints)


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
    cfg = PlannerConfig(waypoints=1, population=4, iterations=2, restarts=1, bow_frac=0.4, jitter_frac=0.3,
                        fallback=False)  # gwo's own failure, not handed to gsgwo-guided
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


def door_world(width_m: float, radius_m: float = 0.2):
    """A 0.2 m wall across a 10 m map at y = 5 with one door [4.5, 4.5 + width] (edges on cell
    boundaries at 0.05 m, so the grid holds the door's width exactly)."""
    left = dict(kind="box", center=(2.25, 5.0), size=(4.5, 0.2), angle_rad=0.0)
    x1 = 4.5 + width_m
    right = dict(kind="box", center=(0.5 * (x1 + 10.0), 5.0), size=(10.0 - x1, 0.2), angle_rad=0.0)
    return [left, right]


def test_door_of_2r_plus_10cm_is_planned_through_and_2r_minus_5cm_is_unreachable(scenario_factory):
    """Lethal below r, not r + margin: a 0.5 m door passes a 0.2 m robot (the paper's planner at
    r + 0.1 m finds it closed), a 0.35 m door does not, proven by the guide's search."""
    r = 0.2
    sc = scenario_factory(door_world(2 * r + 0.1), start=(2.0, 2.0), goal=(8.0, 8.0), radius=r)
    grid = rasterize(sc, 0.05)
    for seed in (0, 1):
        res = create_plan(grid, sc.robot.start, sc.robot.goal, "gsgwo-guided", seed)
        assert res.feasible
        P = res.post_waypoints
        assert PathCost(clearance_field(grid), sc.robot.start, sc.robot.goal, r).feasible(P)
        i = int(np.flatnonzero((P[:-1, 1] < 5.0) & (P[1:, 1] >= 5.0))[0])  # the segment crossing the wall
        x = P[i, 0] + (5.0 - P[i, 1]) / (P[i + 1, 1] - P[i, 1]) * (P[i + 1, 0] - P[i, 0])
        assert 4.5 + r <= x <= 5.0 - r
    assert create_plan(grid, sc.robot.start, sc.robot.goal, "gsgwo-paper").reason == "unreachable"
    # the default gsgwo finds it closed too, and hands it to gsgwo-guided: the same plan as asked of that
    closed_for_gsgwo = create_plan(grid, sc.robot.start, sc.robot.goal, "gsgwo", 1, PlannerConfig(fallback=False))
    assert closed_for_gsgwo.reason == "unreachable"
    handed = create_plan(grid, sc.robot.start, sc.robot.goal, "gsgwo", 1)
    assert handed.feasible and handed.planner == "gsgwo-guided" and handed.handed_over == "gsgwo: unreachable"
    assert np.array_equal(handed.post_waypoints, create_plan(grid, sc.robot.start, sc.robot.goal, "gsgwo-guided", 1).post_waypoints)
    closed = rasterize(scenario_factory(door_world(2 * r - 0.05), start=(2.0, 2.0), goal=(8.0, 8.0)), 0.05)
    res = create_plan(closed, (2.0, 2.0), (8.0, 8.0), "gsgwo-guided")
    assert not res.feasible and res.reason == "unreachable"


def clutter_world(size_m: float, count: int, seed: int):
    """count discs and boxes uniformly over a size_m square, none within 1 m of start or goal."""
    rng = np.random.default_rng(seed)
    start, goal = (1.0, 1.0), (size_m - 1.0, size_m - 1.0)
    obs = []
    while len(obs) < count:
        c = rng.uniform(1.0, size_m - 1.0, 2)
        if min(np.hypot(*(c - start)), np.hypot(*(c - goal))) < 1.8:
            continue
        if rng.random() < 0.5:
            obs.append(dict(kind="circle", center=tuple(c), radius_m=float(rng.uniform(0.2, 0.8))))
        else:
            obs.append(dict(kind="box", center=tuple(c), size=tuple(rng.uniform(0.3, 1.6, 2)),
                            angle_rad=float(rng.uniform(0, np.pi))))
    return obs, start, goal


def test_30m_map_with_60_obstacles_gets_a_feasible_plan_and_same_seed_same_plan(scenario_factory):
    obs, start, goal = clutter_world(30.0, 60, seed=3)
    sc = scenario_factory(obs, start=start, goal=goal, bounds=(0.0, 0.0, 30.0, 30.0))
    grid = rasterize(sc, 0.05)
    a = create_plan(grid, start, goal, "gsgwo-guided", seed=4)
    b = create_plan(grid, start, goal, "gsgwo-guided", seed=4)
    assert a.feasible and np.array_equal(a.post_waypoints, b.post_waypoints) and a.fitness == b.fitness
    assert PathCost(clearance_field(grid), start, goal, 0.2).feasible(a.post_waypoints)
    assert a.post_length_m < 1.2 * math.dist(start, goal)  # (the exact visibility graph is too slow here)
    # never worse than the guide, in the planner's own cost (length + soft zone)
    inflation = PlannerConfig().costmap()
    cost = PathCost(clearance_field(grid), start, goal, 0.2, soft=soft_costs(grid, inflation))
    guide = guide_path(grid, start, goal, inflation, cost)
    assert cost.cost_of_points(a.post_waypoints[None])[0] <= cost.cost_of_points(guide[None])[0] + 1e-9


def test_an_evaluation_budget_stops_the_plan_there_and_the_same_seed_gives_the_same_plan(scenario_factory):
    # issue 13: a budget in evaluations keeps plans reproducible (a wall-clock cap cannot)
    grid = rasterize(scenario_factory([dict(kind="circle", center=(5.0, 5.0), radius_m=1.0)]), 0.05)
    full = create_plan(grid, (1.0, 1.0), (9.0, 9.0), "gsgwo", seed=4)
    cap = 20 * 30  # N x 30 iterations, well below K = 100
    a, b = (create_plan(grid, (1.0, 1.0), (9.0, 9.0), "gsgwo", seed=4, config=PlannerConfig(max_evaluations=cap))
            for _ in range(2))
    assert a.feasible and a.evaluations < full.evaluations and a.evaluations <= cap + 2 * 20
    assert np.array_equal(a.waypoints, b.waypoints) and a.evaluations == b.evaluations
    assert len(a.curve) < len(full.curve)


@pytest.mark.parametrize("planner", ["gsgwo", "gsgwo-guided", "pso"])
def test_a_wall_clock_cap_returns_the_best_so_far(scenario_factory, planner):
    grid = rasterize(scenario_factory([dict(kind="circle", center=(5.0, 5.0), radius_m=1.0)]), 0.05)
    # a cap already passed: one iteration, then the best so far (guided: at least the guide)
    res = create_plan(grid, (1.0, 1.0), (9.0, 9.0), planner, seed=1,
                      config=PlannerConfig(budget_ms=1e-6, iterations=10_000))
    assert res.feasible and len(res.curve) == 1
