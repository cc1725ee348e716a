"""Perf part `plan`: one global plan (W = 5, N = 20, K = 100) on paper-s1's 12 m x 12 m map at 0.05 m.

The clearance field is computed once per map and cached, so it is timed apart ("map prepare"),
as the planner service pays it once per `map` message, not per plan. Target: a plan < 100 ms.
Each row's note gives the restarts among its seeds, the process CPU time per plan (less sensitive
than wall time to other jobs on a shared machine) and the 1-minute load average after the row:
wall times scale with the load, so compare rows measured side by side.
"""
from __future__ import annotations

import os
import time

from services.bench.report import percentiles


def measure(quick: bool) -> list[dict]:
    from services.mapserver.raster import rasterize
    from services.planner import pathcost
    from services.planner.core import PlannerConfig, create_plan
    from sim2d.scenario import load_scenario

    scenario = load_scenario("paper-s1")
    grid = rasterize(scenario, 0.05)
    config = PlannerConfig(robot_radius_m=scenario.robot.radius_m)
    t0 = time.perf_counter()
    pathcost.clearance_field(grid)
    pathcost.free_labels(grid, config.inflation_m)
    prepare_ms = (time.perf_counter() - t0) * 1e3
    rows = [{"metric": f"map prepare {grid.width}x{grid.height} (distance field + labels, once per map)",
             "value": round(prepare_ms, 2), "unit": "ms", "target": "", "note": "cached by map content"}]
    samples = 5 if quick else 40
    start, goal = scenario.robot.start, scenario.robot.goal
    for planner in ("gsgwo", "gsgwo-paper", "gwo", "pso"):
        times, cpu, restarts = [], [], 0
        for seed in range(samples):
            t, c = time.perf_counter(), time.process_time()
            result = create_plan(grid, start, goal, planner, seed, config)
            times.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
            restarts += result.runs > 1
        p, pc = percentiles(times, scale=1e3), percentiles(cpu, scale=1e3)
        rows.append({"metric": f"plan {planner} W5 N20 K100", "median": round(p["median"], 2),
                     "p99": round(p["p99"], 2), "unit": "ms", "target": "< 100 ms" if planner.startswith("gsgwo") else "",
                     "note": f"{samples} seeds, {restarts} with a restart (in p99); CPU time median "
                             f"{pc['median']:.1f} p99 {pc['p99']:.1f} ms; load {os.getloadavg()[0]:.2f}"})
    return rows
