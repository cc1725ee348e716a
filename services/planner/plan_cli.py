"""`wolfnav plan SCENARIO`: one offline global plan on the scenario's static map (docs/interfaces.md §2);
`wolfnav plan --map office.yaml --start X,Y[,θ] --goal X,Y`: the same on a ROS map_server map.

Builds the grid itself (wolfnav.mapserver.raster.rasterize, or reads the map), no bus. Exit 0 with a feasible plan,
1 when infeasible (the reason is printed, and in --json), 2 on bad input.
"""
from __future__ import annotations

import argparse
import json
import math
from dataclasses import replace
from pathlib import Path

from wolfnav.errors import InputError
from wolfnav.params import add_params_argument, load_section, params_path
from wolfnav.planner.core import GUIDED, PARAMS_SKIP, PLANNERS, PlannerConfig, PlanResult


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help="scenario file or packaged name (e.g. paper-s1); or --map, --start and --goal")
    p.add_argument("--map", metavar="FILE.yaml", help="a ROS map_server map (YAML beside its PGM/PNG) instead")
    p.add_argument("--start", type=point, metavar="X,Y[,θ]", help="with --map: the start in m (θ in rad is ignored)")
    p.add_argument("--goal", type=point, metavar="X,Y", help="with --map: the goal in m")
    p.add_argument("--planner", choices=sorted(PLANNERS), default="gsgwo", help="default gsgwo, the paper's way, handing to gsgwo-guided what it finds no room for (--no-fallback: not)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--raw", action="store_true", help="report the optimizer's own path, not the post-processed one")
    add_search_arguments(p)
    p.add_argument("--resolution", type=float, metavar="M",
                   help="grid cell size in m for a scenario (default the mapserver section's, 0.05)")
    add_params_argument(p)


def add_search_arguments(p: argparse.ArgumentParser) -> None:
    """W, N, K and the budgets, over the parameters file's planner section (shared with `wolfnav planner`)."""
    p.add_argument("--waypoints", type=int, metavar="W", help="intermediate path nodes (default 5)")
    p.add_argument("--population", type=int, metavar="N", help="pack size (default 20)")
    p.add_argument("--iterations", type=int, metavar="K",
                   help="iterations (default 100; the guided planners 30, which this sets too)")
    p.add_argument("--max-evaluations", type=int, metavar="E",
                   help="budget per plan in cost evaluations (default 0: K and the restarts decide)")
    p.add_argument("--budget-ms", type=float, metavar="MS",
                   help="wall-clock cap per plan: the best so far at MS (default 0: none; ignored in lockstep)")
    p.add_argument("--no-fallback", dest="fallback", action="store_false", default=None,
                   help="gsgwo, gwo, pso: report their own failure instead of handing the request to "
                        "gsgwo-guided (the default hands over when they find no room)")


def search_config(args: argparse.Namespace, params_file: str | None) -> PlannerConfig:
    """PlannerConfig: the defaults, the file's planner section, then --waypoints/--population/--iterations
    and the budgets (--max-evaluations, --budget-ms)."""
    config = load_section(params_file, "planner", PlannerConfig(), PARAMS_SKIP)
    for name, low in (("waypoints", 1), ("population", 4), ("iterations", 1), ("max_evaluations", 0),
                      ("budget_ms", 0.0)):
        value = getattr(args, name, None)
        if value is None:
            continue
        if not (math.isfinite(value) and value >= low):
            raise InputError(f"must be >= {low}, got {value}", field="--" + name.replace("_", "-"))
        config = replace(config, **{name: value})
        if name == "iterations":
            config = replace(config, guided_iterations=value)
    if getattr(args, "fallback", None) is False:
        config = replace(config, fallback=False)
    return config


def point(text: str) -> tuple[float, ...]:
    """X,Y or X,Y,θ: finite numbers, for --start and --goal (argparse turns ValueError into exit 2)."""
    parts = text.split(",")
    values = [float(v) for v in parts]  # ValueError: argparse says "invalid _point value"
    if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected X,Y or X,Y,θ in m (and rad), got {text!r}")
    return tuple(values)


def _problem(args: argparse.Namespace, path: str | None):
    """(name, grid, start, goal, robot radius) from the scenario or from --map/--start/--goal."""
    from wolfnav.world.scenario import load_scenario, robot_description  # raises InputError on bad files

    if args.map:
        if args.scenario:
            raise InputError("give a SCENARIO or --map, not both", field="--map")
        for flag in ("start", "goal"):
            if getattr(args, flag) is None:
                raise InputError("needed with --map", field=f"--{flag}")
        if len(args.goal) != 2:
            raise InputError(f"expected X,Y, got {len(args.goal)} values", field="--goal")
        if args.resolution is not None:
            raise InputError("a ROS map keeps its own resolution", field="--resolution")
        from wolfnav.mapserver.rosmap import load_map

        grid = load_map(args.map)
        return Path(args.map).stem, grid, args.start[:2], args.goal, robot_description(path).radius_m
    if args.start is not None or args.goal is not None:
        raise InputError("only with --map (a scenario has its own start and goal)", field="--start" if args.start else "--goal")
    scenario = load_scenario(args.scenario)
    from wolfnav.mapserver.handler import MapserverParams
    from wolfnav.mapserver.raster import rasterize

    resolution = load_section(path, "mapserver", MapserverParams()).resolution_m
    if args.resolution is not None:
        if not 0.005 <= args.resolution <= 1.0:
            raise InputError(f"must be in [0.005, 1] m, got {args.resolution}", field="--resolution")
        resolution = args.resolution
    grid = rasterize(scenario, resolution)
    robot = robot_description(path, scenario)
    return scenario.name, grid, scenario.robot.start, scenario.robot.goal, robot.radius_m


def result_json(result: PlanResult, raw: bool = False, load_ms: float | None = None) -> dict:
    """The docs/interfaces.md §2 `plan --json` object (reason only when infeasible; load_ms, the
    process's one-time load before planning, when given)."""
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
        "evaluations": int(result.evaluations),
    }
    if load_ms is not None:
        doc["load_ms"] = round(float(load_ms), 2)
    if not result.feasible:
        doc["reason"] = result.reason
    if result.handed_over:
        doc["handed_over"] = result.handed_over
    return doc


def load_planner(planner: str) -> float:
    """The process's one-time load for `planner`, in ms, paid here so that `time_ms` is the planning
    time alone. The guided planners search with the guide's A*, which is numba's or very slow, so
    their kernels load now (from numba's cache, or compiled). The others cost paths in numpy until
    that has taken as long as loading the kernel would (pathcost.KERNEL_AFTER_S): a plan or a
    handful of replans never pay numba's 0.4 s."""
    if planner not in GUIDED:
        return 0.0
    from wolfnav.planner.core import warm_up_guided

    return warm_up_guided() * 1e3


def main(args: argparse.Namespace) -> int:
    path = params_path(args)
    if not args.scenario and not args.map:
        raise InputError("give a SCENARIO, or --map FILE.yaml with --start and --goal", field="SCENARIO")
    config = search_config(args, path)  # bad options and files fail before the kernels load
    name, grid, start, goal, radius = _problem(args, path)
    config = replace(config, robot_radius_m=radius)
    load_ms = load_planner(args.planner)
    from wolfnav.planner.core import create_plan

    result = create_plan(grid, start, goal, args.planner, args.seed, config)
    load_ms += result.load_ms  # a hand-over to gsgwo-guided loaded its kernels inside the call
    doc = result_json(result, args.raw, load_ms)
    if args.json:
        print(json.dumps(doc))
    else:
        which = "raw optimizer path" if args.raw else "post-processed path"
        print(f"{name}: {args.planner} seed {args.seed}, {config.waypoints} waypoints, "
              f"N={config.population}, K={config.guided_iterations if args.planner in GUIDED else config.iterations}, grid {grid.width}x{grid.height} at {grid.resolution_m:g} m")
        if result.handed_over:
            print(f"{result.handed_over}: handed to {result.planner} (--no-fallback keeps {args.planner}'s answer)")
        if result.feasible:
            print(f"feasible, {which}: {doc['length_m']:.3f} m (raw {result.length_m:.3f} m, "
                  f"fitness {result.fitness:.3f}), {result.time_ms:.1f} ms (+ {load_ms:.0f} ms load), "
                  f"{result.runs} run(s)")
            for x, y in doc["waypoints"]:
                print(f"  {x:8.3f} {y:8.3f}")
        else:
            print(f"infeasible: {result.reason} ({result.time_ms:.1f} ms)")
    return 0 if result.feasible else 1
