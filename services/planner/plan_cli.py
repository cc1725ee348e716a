"""`wolfnav plan SCENARIO`: one offline global plan on the scenario's static map (docs/interfaces.md §2).

Builds the grid itself (wolfnav.mapserver.raster.rasterize), no bus. Exit 0 with a feasible plan,
1 when infeasible (the reason is printed, and in --json), 2 on bad input.
"""
from __future__ import annotations

import argparse
import json

from wolfnav.errors import InputError
from wolfnav.mapserver.raster import rasterize
from wolfnav.planner.core import PLANNERS, PlannerConfig, PlanResult, create_plan


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file or packaged name (e.g. paper-s1)")
    p.add_argument("--planner", choices=sorted(PLANNERS), default="gsgwo", help="default gsgwo")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--raw", action="store_true", help="report the optimizer's own path, not the post-processed one")
    p.add_argument("--waypoints", type=int, default=5, metavar="W", help="intermediate path nodes (default 5)")
    p.add_argument("--population", type=int, default=20, metavar="N", help="pack size (default 20)")
    p.add_argument("--iterations", type=int, default=100, metavar="K", help="iterations (default 100)")
    p.add_argument("--resolution", type=float, default=0.05, metavar="M", help="grid cell size in m (default 0.05)")


def _check(args: argparse.Namespace) -> None:
    for name, low in (("waypoints", 1), ("population", 4), ("iterations", 1)):
        if getattr(args, name) < low:
            raise InputError(f"must be >= {low}, got {getattr(args, name)}", field=f"--{name}")
    if not 0.005 <= args.resolution <= 1.0:
        raise InputError(f"must be in [0.005, 1] m, got {args.resolution}", field="--resolution")


def result_json(result: PlanResult, raw: bool = False) -> dict:
    """The docs/interfaces.md §2 `plan --json` object (reason only when infeasible)."""
    path = result.path(raw)
    length = result.length_m if raw else result.post_length_m
    doc = {
        "waypoints": [[round(float(x), 4), round(float(y), 4)] for x, y in path],
        "length_m": None if length != length else round(float(length), 4),
        "feasible": bool(result.feasible),
        "fitness": None if result.fitness != result.fitness else round(float(result.fitness), 4),
        "time_ms": round(float(result.time_ms), 2),
        "planner": result.planner,
        "seed": int(result.seed),
    }
    if not result.feasible:
        doc["reason"] = result.reason
    return doc


def main(args: argparse.Namespace) -> int:
    from wolfnav.world.scenario import load_scenario  # raises InputError on bad files

    _check(args)
    scenario = load_scenario(args.scenario)
    grid = rasterize(scenario, args.resolution)
    config = PlannerConfig(waypoints=args.waypoints, population=args.population, iterations=args.iterations,
                           robot_radius_m=scenario.robot.radius_m)
    result = create_plan(grid, scenario.robot.start, scenario.robot.goal, args.planner, args.seed, config)
    doc = result_json(result, args.raw)
    if args.json:
        print(json.dumps(doc))
    else:
        which = "raw optimizer path" if args.raw else "post-processed path"
        print(f"{scenario.name}: {args.planner} seed {args.seed}, {args.waypoints} waypoints, "
              f"N={args.population}, K={args.iterations}, grid {grid.width}x{grid.height} at {args.resolution} m")
        if result.feasible:
            print(f"feasible, {which}: {doc['length_m']:.3f} m (raw {result.length_m:.3f} m, "
                  f"fitness {result.fitness:.3f}), {result.time_ms:.1f} ms, {result.runs} run(s)")
            for x, y in doc["waypoints"]:
                print(f"  {x:8.3f} {y:8.3f}")
        else:
            print(f"infeasible: {result.reason} ({result.time_ms:.1f} ms)")
    return 0 if result.feasible else 1
