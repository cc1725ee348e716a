"""`wolfnav bench planning` over many worlds: is every plan feasible, how long is it, how long did it take?

    wolfnav bench planning DIR                          # every *.toml in DIR
    wolfnav bench planning --suite barn                 # the 250 BARN worlds
    wolfnav bench planning --generate large --count 50 --seed 0

Each world is rasterized as the map server does (0.05 m) and planned by each planner (`--planners`,
default gsgwo-guided and gsgwo) for seeds 0 .. runs-1 (default 1), with the planner service's
configuration (the robot's radius from the world). A plan is judged by the bench, not by the
planner: feasible when every segment of the published (post-processed) path keeps the robot's
disc clear of the exact static obstacles and the walls (`pathcheck.segments_clear`), and its
length is compared with the world's recorded shortest path (`[meta] shortest_path_m`, a grid path
pulled taut: an upper bound on the exact shortest, so a ratio may fall just below 1).

`--hand-over` plans gsgwo, gwo and pso as the planner service does by default: what they find no
room for goes to gsgwo-guided (`handed_over` counts those plans); without it each planner answers
for itself. Two times per plan, as the planner service pays them: `first_ms`, the first plan on a new map
(the clearance field, the costmap and the guide's tables are built then, once per map), and
`plan_ms`, a plan on a map already prepared (the next replan), measured with seed + 1000 on the
same map. Tables: one row per kind × planner; the JSON keeps every plan (points, times, verdict).
"""
from __future__ import annotations

import argparse
import datetime as dt
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from wolfnav import lifetime
from wolfnav.bench.report import Progress, percentiles, print_table, write_json
from wolfnav.errors import InputError

DEFAULT_PLANNERS = ("gsgwo-guided", "gsgwo")
COLUMNS = ["kind", "planner", "plans", "feasible", "unreachable", "infeasible", "handed_over", "mean_ratio", "worst_ratio",
           "plan_ms_median", "plan_ms_p99", "first_ms_p99", "cells"]


def wants_worlds(args: argparse.Namespace) -> bool:
    return bool(args.dir or args.suite or args.generate)


def plan_world(task: dict) -> list[dict]:
    """Every planner and seed on one world, in a worker process (one map, prepared once)."""
    from wolfnav.bench.pathcheck import segments_clear
    from wolfnav.mapserver.raster import rasterize
    from wolfnav.planner import core, pathcost
    from wolfnav.world.scenario import load_scenario

    sc = load_scenario(task["world"])
    static = [o for o in sc.obstacles if not o.moving]
    r = sc.robot.radius_m
    # each planner as itself, unless --hand-over: the default's hand-over makes gsgwo's column the
    # guided one's wherever gsgwo finds no room
    config = core.PlannerConfig(robot_radius_m=r, fallback=task.get("hand_over", False))
    pathcost.warm_up()  # the kernel's load is once per process, not per plan (reported by `plan --json`)
    rows = []
    for planner in task["planners"]:
        grid = rasterize(sc, task["resolution"])  # a fresh map per planner: its first plan pays the preparation
        for seed in range(task["runs"]):
            first = core.create_plan(grid, sc.robot.start, sc.robot.goal, planner, seed, config)
            again = core.create_plan(grid, sc.robot.start, sc.robot.goal, planner, seed + 1000, config)
            pts = np.asarray(first.post_waypoints, dtype=float)
            clear = bool(first.feasible and len(pts) >= 2 and segments_clear(pts[:-1], pts[1:], static, sc.bounds, r).all())
            length = float(np.hypot(*np.diff(pts, axis=0).T).sum()) if first.feasible and len(pts) >= 2 else math.nan
            shortest = task["shortest_m"]
            rows.append({
                "world": task["world"], "name": sc.name, "kind": task["kind"], "planner": planner, "seed": seed,
                "planner_feasible": bool(first.feasible), "reason": first.reason, "feasible": clear,
                "handed_over": first.handed_over,
                "length_m": length, "shortest_m": shortest,
                "ratio": length / shortest if clear and math.isfinite(shortest) and shortest > 0 else None,
                "first_ms": first.time_ms, "plan_ms": again.time_ms, "cells": grid.width * grid.height,
                "points": pts.tolist(),
            })
    return rows


def summarise(rows: list[dict]) -> dict:
    n = len(rows)
    ratios = [r["ratio"] for r in rows if r["ratio"] is not None]
    plan = percentiles([r["plan_ms"] for r in rows], scale=1.0) if n else {}
    return {
        "plans": n,
        "feasible": sum(r["feasible"] for r in rows) / n if n else None,
        "unreachable": sum(r["reason"] == "unreachable" for r in rows),
        "handed_over": sum(bool(r.get("handed_over")) for r in rows),
        # the planner said feasible and the bench's exact check did not agree, or it gave no plan for
        # a world that has a path (every world here has one)
        "infeasible": sum(not r["feasible"] for r in rows),
        "mean_ratio": float(np.mean(ratios)) if ratios else None,
        "worst_ratio": float(np.max(ratios)) if ratios else None,
        "plan_ms_median": plan.get("median"),
        "plan_ms_p99": plan.get("p99"),
        "first_ms_p99": percentiles([r["first_ms"] for r in rows], scale=1.0)["p99"] if n else None,
        "cells": int(np.median([r["cells"] for r in rows])) if n else None,
    }


def _printable(row: dict) -> dict:
    out = dict(row)
    out["feasible"] = "-" if row["feasible"] is None else f"{row['feasible']:.1%}"
    for k in ("mean_ratio", "worst_ratio"):
        out[k] = "-" if row[k] is None else f"{row[k]:.3f}"
    for k in ("plan_ms_median", "plan_ms_p99", "first_ms_p99"):
        out[k] = "-" if row[k] is None else f"{row[k]:.1f}"
    return out


def main(args: argparse.Namespace) -> int:
    from wolfnav.bench.nav import kind_of, shortest_of, world_files
    from wolfnav.planner.core import PLANNERS
    from wolfnav.world.scenario import load_scenario

    planners = [p.strip() for p in (args.planners or ",".join(DEFAULT_PLANNERS)).split(",") if p.strip()]
    bad = [p for p in planners if p not in PLANNERS]
    if bad or not planners:
        raise InputError(f"unknown planner(s) {bad or args.planners!r}; choose from {', '.join(PLANNERS)}",
                         field="--planners")
    runs = 1 if args.runs is None else args.runs
    if runs < 1:
        raise InputError(f"must be >= 1, got {runs}", field="--runs")
    if args.jobs < 1:
        raise InputError(f"must be at least 1, got {args.jobs}", field="--jobs")
    stamp = dt.datetime.now(dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    folder = Path(args.out) / f"planning-worlds-{stamp}"  # made only for worlds generated or unpacked there
    tasks = []
    for f in world_files(args, folder):
        sc = load_scenario(str(f))  # every world loads before any plan starts
        tasks.append({"world": str(f), "kind": kind_of(sc.name), "shortest_m": shortest_of(f, sc),
                      "planners": planners, "runs": runs, "resolution": args.resolution,
                      "hand_over": bool(getattr(args, "hand_over", False))})
    bar = Progress(len(tasks), "planning")
    rows: list[dict] = []
    t0 = time.perf_counter()
    # workers end with the bench (a SIGTERM to it alone left them and their runs going)
    with ProcessPoolExecutor(max_workers=args.jobs, initializer=lifetime.die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        for fut in as_completed([pool.submit(plan_world, t) for t in tasks]):
            got = fut.result()
            rows += got
            bar.step(note=f"{got[0]['name']}: " + ", ".join(
                f"{r['planner']} {'ok' if r['feasible'] else r['reason'] or 'not clear'}" for r in got if r["seed"] == 0))
    wall_s = time.perf_counter() - t0
    order = {t["world"]: k for k, t in enumerate(tasks)}
    rows.sort(key=lambda r: (order[r["world"]], planners.index(r["planner"]), r["seed"]))
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    table = [{"kind": k, "planner": p, **summarise([r for r in rows if r["kind"] == k and r["planner"] == p])}
             for k in kinds for p in planners]
    print_table([_printable(r) for r in table], COLUMNS, title=(
        f"planning over {len(tasks)} world(s) x {len(planners)} planner(s) x {runs} seed(s) at {args.resolution:g} m, "
        f"jobs {args.jobs}, wall {wall_s:.0f} s. feasible: the published path checked exactly by the bench; "
        "ratio: its length / the world's recorded shortest; plan_ms: on a prepared map, first_ms: the map's first plan"))
    failed = [r for r in rows if not r["feasible"]]
    for r in failed:
        print(f"  {r['name']} {r['planner']} seed {r['seed']}: " + (
            f"planner said {r['reason']}" if not r["planner_feasible"] else "the plan is not clear of the exact obstacles"))
    path = write_json("planning-worlds", {"worlds": [t["world"] for t in tasks], "planners": planners, "runs": runs,
                                          "hand_over": bool(getattr(args, "hand_over", False)),
                                          "resolution_m": args.resolution, "jobs": args.jobs, "wall_s": wall_s,
                                          "rows": table, "plans": rows}, args.out)
    print(f"written {path}")
    return 0
