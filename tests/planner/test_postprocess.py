"""Post-processing: shortcutting and the pattern search, on a one-disc world with a known optimum."""
import numpy as np
import pytest

from wolfnav.mapserver.raster import rasterize
from wolfnav.planner.pathcost import PathCost, clearance_field
from wolfnav.world.geometry import polyline_length
from wolfnav.planner.postprocess import refine, shortcut
from wolfnav.bench.shortest import scenario_shortest_path


@pytest.fixture
def disc_world(scenario_factory):
    sc = scenario_factory([dict(kind="circle", center=(5.0, 5.0), radius_m=1.0)],
                          start=(1.0, 5.0), goal=(9.0, 5.0))
    cost = PathCost(clearance_field(rasterize(sc, 0.05)), sc.robot.start, sc.robot.goal, inflation_m=0.3)
    return sc, cost


def test_refine_slides_a_wide_detour_onto_the_inflated_disc(disc_world):
    sc, cost = disc_world
    detour = np.array([sc.robot.start, (3.0, 8.0), (5.0, 8.5), (7.0, 8.0), sc.robot.goal])
    assert cost.feasible(detour)
    short = shortcut(detour, cost.segment_clear)
    out = refine(short, cost.cost_of_points, step_m=0.2, min_step_m=0.0125)
    exact = scenario_shortest_path(sc, 0.3).length_m  # around the disc of radius 1.3
    assert cost.feasible(out) and out[0].tolist() == list(sc.robot.start) and out[-1].tolist() == list(sc.robot.goal)
    assert polyline_length(out) < polyline_length(short) - 0.5
    # a polygon of the few vertices left cannot follow the arc exactly, and the grid rounds: within 3%
    assert exact - 0.05 < polyline_length(out) < 1.03 * exact


def test_refine_never_raises_the_cost_and_keeps_a_straight_path(disc_world):
    sc, cost = disc_world
    straight = np.array([(1.0, 1.0), (5.0, 1.0), (9.0, 1.0)])
    c = PathCost(cost.field, (1.0, 1.0), (9.0, 1.0), inflation_m=0.3)
    out = refine(straight, c.cost_of_points, 0.2, 0.0125)
    assert polyline_length(out) == pytest.approx(8.0)
    two = np.array([(1.0, 1.0), (9.0, 1.0)])
    assert refine(two, c.cost_of_points, 0.2, 0.0125).tolist() == two.tolist()  # no inner vertex
    rng = np.random.default_rng(0)
    for _ in range(5):  # random feasible detours: never costlier, still feasible
        P = np.array([sc.robot.start, (rng.uniform(2, 4), rng.uniform(7, 9)), (rng.uniform(6, 8), rng.uniform(7, 9)),
                      sc.robot.goal])
        if not cost.feasible(P):
            continue
        out = refine(P, cost.cost_of_points, 0.2, 0.0125)
        assert cost.feasible(out) and cost.cost_of_points(out[None])[0] <= cost.cost_of_points(P[None])[0]
