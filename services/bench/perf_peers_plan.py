"""Perf part `peers_plan`: wolfnav's gsgwo beside OMPL (BIT*, Informed RRT*, RRT* at 50 and 200 ms)
and pyastar2d, on the same maps, in the same process, judged alike.

Every planner gets the same 0.05 m raster and the same free space: a point is valid when the
planner's clearance field (wolfnav.planner.pathcost) there is at least the inflation (robot radius +
margin, PlannerConfig.inflation_m). Every path is then judged by the bench, not by the planner:
feasible = every segment keeps the robot radius from the exact obstacle shapes
(wolfnav.bench.pathcheck.segments_clear), and its length is divided by the exact shortest path with
the same inflation (wolfnav.bench.shortest; 6° arcs on the generated worlds to keep the graph small:
an upper bound within 0.14 %). Peers' paths are taken as they return them (no smoothing); wolfnav's
is the published (post-processed) one. The ratio column compares each planner's mean wall time to
gsgwo's on the same maps.
"""
from __future__ import annotations

import math
import time
import tomllib

import numpy as np

from wolfnav.bench import peers
from wolfnav.bench.pathcheck import segments_clear

BUDGETS_S = (0.05, 0.2)
OMPL_PLANNERS = ("BITstar", "InformedRRTstar", "RRTstar")


class Map:
    """One planning problem: scenario, raster, free mask (clearance >= inflation) and the reference."""

    def __init__(self, scenario, arc_deg: float):
        from wolfnav.bench.shortest import scenario_shortest_path
        from wolfnav.mapserver.raster import rasterize
        from wolfnav.planner.core import PlannerConfig
        from wolfnav.planner.pathcost import clearance_field

        self.scenario = scenario
        self.config = PlannerConfig(robot_radius_m=scenario.robot.radius_m)
        self.grid = rasterize(scenario, 0.05)
        self.field = clearance_field(self.grid)
        self.free = self.field.clearance_m >= self.config.inflation_m
        self.shortest_m = scenario_shortest_path(scenario, self.config.inflation_m,
                                                 arc_step_rad=math.radians(arc_deg)).length_m

    def valid(self, x: float, y: float) -> bool:
        g = self.grid
        c, r = int((x - g.origin[0]) / g.resolution_m), int((y - g.origin[1]) / g.resolution_m)
        return 0 <= r < g.height and 0 <= c < g.width and bool(self.free[r, c])

    def judge(self, points) -> tuple[bool, float]:
        """(feasible for the robot's disc, length [m]) of a path start -> goal, by the bench's check."""
        p = np.asarray(points, dtype=float)
        if len(p) < 2 or not np.allclose(p[0], self.scenario.robot.start) or not np.allclose(p[-1], self.scenario.robot.goal, atol=1e-6):
            return False, math.nan
        ok = segments_clear(p[:-1], p[1:], self.scenario.static_obstacles, self.scenario.bounds, self.scenario.robot.radius_m)
        return bool(ok.all()), float(np.hypot(*np.diff(p, axis=0).T).sum())


def maps(quick: bool) -> list[Map]:
    """paper-s1 and two generated worlds (the same seeds every run)."""
    from wolfnav.bench import worlds
    from wolfnav.world.scenario import load_scenario, parse_scenario

    out = [Map(load_scenario("paper-s1"), 2.0)]
    for kind, difficulty in (() if quick else (("doorways", 0.5), ("clutter", 0.2))):
        text, _ = worlds.generate_checked(kind, 1, difficulty)
        out.append(Map(parse_scenario(tomllib.loads(text), source=worlds.world_name(kind, 1)), 6.0))
    return out


def plan_wolfnav(m: Map, seed: int) -> list:
    from wolfnav.planner.core import create_plan

    r = create_plan(m.grid, m.scenario.robot.start, m.scenario.robot.goal, "gsgwo", seed, m.config)
    return r.path() if r.feasible else []


def plan_ompl(ompl, m: Map, planner: str, budget_s: float, seed: int) -> list:
    """One OMPL solve in R^2 over the map's bounds, the same free space, path length objective."""
    from ompl import base as ob, geometric as og, util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(seed + 1)  # OMPL wants a positive seed
    xmin, ymin, xmax, ymax = m.scenario.bounds
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, xmin), bounds.setLow(1, ymin), bounds.setHigh(0, xmax), bounds.setHigh(1, ymax)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: m.valid(s[0], s[1]))
    # motions are checked every half cell (the resolution is a fraction of the space's extent)
    si.setStateValidityCheckingResolution(0.5 * m.grid.resolution_m / space.getMaximumExtent())
    si.setup()
    start, goal = si.allocState(), si.allocState()
    (start[0], start[1]), (goal[0], goal[1]) = m.scenario.robot.start, m.scenario.robot.goal
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    p = getattr(og, planner)(si)
    p.setProblemDefinition(pdef)
    p.setup()
    p.solve(budget_s)
    if not pdef.hasExactSolution():
        return []
    path = pdef.getSolutionPath()
    return [(path.getState(i)[0], path.getState(i)[1]) for i in range(path.getStateCount())]


def plan_astar(pyastar2d, m: Map) -> list:
    """8-connected A* over the free cells, cell centres, the exact start and goal at the ends."""
    g = m.grid
    weights = np.where(m.free, 1.0, np.inf).astype(np.float32)
    (rs, cs), (rg, cg) = g.world_to_cell(np.array([m.scenario.robot.start, m.scenario.robot.goal], dtype=float))
    cells = pyastar2d.astar_path(weights, (int(rs), int(cs)), (int(rg), int(cg)), allow_diagonal=True)
    if cells is None:
        return []
    xy = np.stack([g.origin[0] + (cells[:, 1] + 0.5) * g.resolution_m, g.origin[1] + (cells[:, 0] + 0.5) * g.resolution_m], 1)
    return [m.scenario.robot.start, *map(tuple, xy[1:-1]), m.scenario.robot.goal]


def _row(name: str, runs: list[tuple[float, bool, float]], m_list: list[Map], base_ms: float | None) -> dict:
    times = [t for t, _, _ in runs]
    ratios = [r for _, ok, r in runs if ok]
    feasible = sum(ok for _, ok, _ in runs)
    mean_ms = 1e3 * float(np.mean(times))
    return {"metric": f"plan {name}", "median": round(1e3 * float(np.median(times)), 2), "value": round(mean_ms, 2),
            "unit": "ms", "target": "",
            "note": (f"feasible {feasible}/{len(runs)}; length / shortest mean "
                     f"{np.mean(ratios) if ratios else math.nan:.4f} worst {max(ratios) if ratios else math.nan:.4f}"
                     + (f"; time x{mean_ms / base_ms:.2f} of gsgwo" if base_ms else "")
                     + f"; maps {', '.join(m.scenario.name for m in m_list)}")}


def measure(quick: bool = False) -> list[dict]:
    ompl, why_ompl = peers.load("ompl")
    astar, why_astar = peers.load("pyastar2d")
    rows = [peers.skipped(n, w) for n, w in (("ompl", why_ompl), ("pyastar2d", why_astar)) if w]
    ms = maps(quick)
    seeds = range(1 if quick else 5)

    def timed(fn, m):
        t = time.perf_counter()
        pts = fn()
        dt = time.perf_counter() - t
        ok, length = m.judge(pts) if len(pts) else (False, math.nan)
        return dt, ok, length / m.shortest_m

    # the path-cost kernel's load is paid once per process, not per plan, as a planner that plans
    # a great deal pays it (left to itself a process costs its first 0.4 s of paths in numpy)
    from wolfnav.planner import pathcost
    pathcost.warm_up()
    plan_wolfnav(ms[0], 0)
    base = [timed(lambda: plan_wolfnav(m, s), m) for m in ms for s in seeds]
    base_ms = 1e3 * float(np.mean([t for t, _, _ in base]))
    rows.append(_row("wolfnav gsgwo W5 N20 K100", base, ms, None))
    if astar:
        rows.append(_row("pyastar2d (8-connected, cells)", [timed(lambda: plan_astar(astar, m), m) for m in ms for _ in seeds], ms, base_ms))
    if ompl:
        for budget in BUDGETS_S:
            for planner in OMPL_PLANNERS:
                runs = [timed(lambda: plan_ompl(ompl, m, planner, budget, s), m) for m in ms for s in seeds]
                rows.append(_row(f"ompl {planner} {budget * 1e3:.0f} ms", runs, ms, base_ms))
    return rows
