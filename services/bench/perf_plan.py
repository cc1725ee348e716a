"""Perf part `plan`: one global plan (W = 5, N = 20, K = 100) on paper-s1's 12 m x 12 m map at 0.05 m.

The clearance field is computed once per map and cached, so it is timed apart ("map prepare"),
as the planner service pays it once per `map` message, not per plan; so is the path-cost kernel's
load (numba: import and cache load, or a compile after pathcost.py changed), paid once per process.
Two rows time a whole fresh process (imports, map, first gsgwo plan) with and without the kernel,
as a one-shot `wolfnav plan` pays it. Target: a plan < 100 ms. Two rows time gsgwo-guided as the
planner service pays it (the map prepared): paper-s1 (12 m) and three generated 60 m x 60 m `large`
maps; targets p99 <= 50 ms and <= 200 ms.
Each row's note gives the restarts among its seeds, the process CPU time per plan (less sensitive
than wall time to other jobs on a shared machine) and the 1-minute load average after the row:
wall times scale with the load, so compare rows measured side by side.
"""
from __future__ import annotations

import os
import resource
import subprocess
import sys
import time

from wolfnav.bench.report import percentiles


def measure(quick: bool) -> list[dict]:
    from wolfnav.mapserver.raster import rasterize
    from wolfnav.planner import pathcost
    from wolfnav.planner.core import PlannerConfig, create_plan
    from wolfnav.world.scenario import load_scenario

    scenario = load_scenario("paper-s1")
    grid = rasterize(scenario, 0.05)
    config = PlannerConfig(robot_radius_m=scenario.robot.radius_m)
    t0 = time.perf_counter()
    pathcost.clearance_field(grid)
    pathcost.free_labels(grid, config.inflation_m)
    prepare_ms = (time.perf_counter() - t0) * 1e3
    rows = [{"metric": f"map prepare {grid.width}x{grid.height} (distance field + labels, once per map)",
             "value": round(prepare_ms, 2), "unit": "ms", "target": "", "note": "cached by map content"}]
    t0 = time.perf_counter()
    how = pathcost.warm_up()
    rows.append({"metric": "path-cost kernel load (once per process)", "value": round((time.perf_counter() - t0) * 1e3, 1),
                 "unit": "ms", "target": "", "note": {"cache": "numba: import + load from its cache",
                                                      "compiled": "numba: compiled (no cache yet, or pathcost.py changed)",
                                                      "numpy": "no numba (or WOLFNAV_NUMBA=0): numpy path"}[how]})
    for numba in ("1", "0"):
        wall, cpu = _fresh_process_plan({**os.environ, "WOLFNAV_NUMBA": numba})
        rows.append({"metric": "fresh process: imports, map, first gsgwo plan " + ("(numba kernel)" if numba == "1" else "(WOLFNAV_NUMBA=0)"),
                     "value": round(wall, 1), "unit": "ms", "target": "", "note": f"process CPU {cpu:.0f} ms"})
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
    rows += _guided_rows(grid, scenario, config, samples, quick)
    return rows


def _guided_rows(grid, scenario, config, samples: int, quick: bool) -> list[dict]:
    """The planner service's plan time (map prepared) for gsgwo-guided: paper-s1 (12 m) and 60 m x 60 m
    generated `large` maps (worlds.large at size 60, d = 0.5, world seeds 0..2)."""
    import numpy as np

    from wolfnav.bench import worlds
    from wolfnav.mapserver.raster import rasterize
    from wolfnav.planner import guide
    from wolfnav.planner.core import create_plan
    from wolfnav.world.scenario import parse_scenario

    guide.warm_up()
    maps = [("12 m paper-s1", [(grid, scenario)], samples, "p99 <= 50 ms")]
    big = []
    for k in range(1 if quick else 3):
        w = worlds.large(np.random.default_rng([worlds.KINDS.index("large"), k]), 0.5, size=60.0)
        text = worlds.to_toml(f"large60-{k}", "60 m perf map", w, None)
        sc = parse_scenario(__import__("tomllib").loads(text), source=f"large60-{k}")
        big.append((rasterize(sc, 0.05), sc))
    count = "/".join(str(len(sc.static_obstacles)) for _, sc in big)
    maps.append((f"60 m generated large ({count} obstacles)", big, 3 if quick else 10, "p99 <= 200 ms"))
    rows = []
    for label, problems, seeds, target in maps:
        times, cpu, first = [], [], []
        for g, sc in problems:
            t = time.perf_counter()
            create_plan(g, sc.robot.start, sc.robot.goal, "gsgwo-guided", 0, config)  # the map's first plan
            first.append(time.perf_counter() - t)
            for seed in range(1, seeds + 1):
                t, c = time.perf_counter(), time.process_time()
                create_plan(g, sc.robot.start, sc.robot.goal, "gsgwo-guided", seed, config)
                times.append(time.perf_counter() - t)
                cpu.append(time.process_time() - c)
        p, pc = percentiles(times, scale=1e3), percentiles(cpu, scale=1e3)
        rows.append({"metric": f"plan gsgwo-guided, {label} {problems[0][0].width}x{problems[0][0].height}, prepared map",
                     "median": round(p["median"], 2), "p99": round(p["p99"], 2), "unit": "ms", "target": target,
                     "note": f"{len(times)} plans over {len(problems)} map(s); first plan on a map (prepare included) "
                             f"max {max(first) * 1e3:.0f} ms; CPU time median {pc['median']:.1f} p99 {pc['p99']:.1f} ms; "
                             f"load {os.getloadavg()[0]:.2f}"})
    return rows


_FRESH = """
from wolfnav.mapserver.raster import rasterize
from wolfnav.planner.core import PlannerConfig, create_plan
from wolfnav.world.scenario import load_scenario
sc = load_scenario("paper-s1")
create_plan(rasterize(sc, 0.05), sc.robot.start, sc.robot.goal, "gsgwo", 0, PlannerConfig(robot_radius_m=sc.robot.radius_m))
"""


def _fresh_process_plan(env: dict) -> tuple[float, float]:
    """Wall and CPU time (ms) of a new Python process that plans once, interpreter start included."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", _FRESH], env=env, check=True, timeout=120)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall * 1e3, cpu * 1e3
