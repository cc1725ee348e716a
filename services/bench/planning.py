"""`wolfnav bench planning`: the paper's Table 5 on paper-s1, against the exact shortest path.
(Given worlds, DIR, `--suite` or `--generate`, it plans each of them instead: planning_worlds.py.)

Each planner (gsgwo = our reading, gsgwo-paper = the strict one, gwo, pso) plans once per seed 0 .. runs-1 with the paper's settings (W = 5,
N = 20, K = 100, Sec. 7.1). Lengths are summarised over the feasible plans, for the optimizer's own
path (raw) and after shortcutting and the pattern search (post), each as a ratio to the visibility-graph shortest path
with the same inflation. The paper's Table 5 (MATLAB, its own map) is printed beside.
"""
from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

import numpy as np

from wolfnav.bench.report import Progress, print_table, write_json

PAPER_TABLE5 = {  # mean, best, worst, std of the path length [m]
    "gsgwo": (14.95, 14.50, 15.51, 0.62),
    "gsgwo-guided": (14.95, 14.50, 15.51, 0.62),
    "gsgwo-paper": (14.95, 14.50, 15.51, 0.62),
    "gwo": (17.32, 14.91, 19.20, 2.35),
    "pso": (16.87, 15.53, 20.01, 1.52),
}
# gsgwo: our reading (Smax 10) as the paper plans (W = 5, straight-line pack, r + margin);
# gsgwo-guided: the same optimizer around the guide on the costmap (lethal below r, soft beyond); -paper: strict
PLANNER_ORDER = ("gsgwo", "gsgwo-guided", "gsgwo-paper", "gwo", "pso")
COLUMNS = ["planner", "path", "feasible", "mean_m", "best_m", "worst_m", "std_m", "mean_ratio", "best_ratio",
           "mean_ms", "paper_mean", "paper_best", "paper_worst", "paper_std"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    from wolfnav.bench.nav import add_world_arguments

    add_world_arguments(p, "a folder of scenario files: plan each world instead of Table 5 (or --suite, --generate)")
    p.add_argument("--runs", type=int, help="seeds per planner (default 50; over many worlds 1)")
    p.add_argument("--scenario", default="paper-s1", help="Table 5's scenario name or file (default paper-s1)")
    p.add_argument("--resolution", type=float, default=0.05, help="grid cell [m] (default 0.05)")
    p.add_argument("--planners", help="comma-separated (default " + ",".join(PLANNER_ORDER) + "; over many worlds "
                   "gsgwo-guided,gsgwo)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="over many worlds: worlds at once (default: the cores)")
    p.add_argument("--hand-over", action="store_true",
                   help="over many worlds: gsgwo, gwo and pso hand what they find no room for to gsgwo-guided, "
                        "as the planner service does by default (default: each planner as itself)")
    p.add_argument("--out", default="logs/bench", help="folder for JSON and PNG (default logs/bench)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG")


def summarise(lengths: list[float], shortest_m: float) -> dict:
    """mean/best/worst/std of the finite lengths and the ratios of mean and best to shortest_m."""
    a = np.array([v for v in lengths if math.isfinite(v)])
    if a.size == 0:
        return {"feasible": 0}
    return {"feasible": int(a.size), "mean_m": float(a.mean()), "best_m": float(a.min()), "worst_m": float(a.max()),
            "std_m": float(a.std(ddof=1)) if a.size > 1 else 0.0,
            "mean_ratio": float(a.mean() / shortest_m), "best_ratio": float(a.min() / shortest_m)}


def run_planners(scenario, grid, planners, runs: int, config) -> dict[str, list]:
    from wolfnav.planner.core import create_plan

    results: dict[str, list] = {p: [] for p in planners}
    bar = Progress(len(planners) * runs, "planning")
    for name in planners:
        for seed in range(runs):
            results[name].append(create_plan(grid, scenario.robot.start, scenario.robot.goal, name, seed, config))
            bar.step(note=name)
    return results


def plot_paths(path: Path, scenario, grid, results: dict[str, list], shortest) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 7))
    xmin, ymin, xmax, ymax = scenario.bounds
    extent = (grid.origin[0], grid.origin[0] + grid.width * grid.resolution_m,
              grid.origin[1], grid.origin[1] + grid.height * grid.resolution_m)
    ax.imshow(grid.occupied(), origin="lower", extent=extent, cmap="Greys", alpha=0.8)
    ax.plot(*shortest.points.T, "k--", lw=1.2, label=f"shortest {shortest.length_m:.3f} m")
    colors = {"gsgwo": "tab:red", "gsgwo-guided": "tab:purple", "gsgwo-paper": "tab:orange", "gwo": "tab:blue", "pso": "tab:green"}
    for name, rs in results.items():
        ok = sorted((r for r in rs if r.feasible), key=lambda r: r.length_m)
        if not ok:
            continue
        for r, style, tag in ((ok[0], "-", "best"), (ok[len(ok) // 2], ":", "median")):
            ax.plot(*r.waypoints.T, style, color=colors.get(name), marker="o", ms=3,
                    label=f"{name} {tag} {r.length_m:.3f} m (seed {r.seed})")
    ax.plot(*scenario.robot.start, "ko")
    ax.plot(*scenario.robot.goal, "k^")
    ax.set(xlim=(xmin, xmax), ylim=(ymin, ymax), aspect="equal", xlabel="x [m]", ylabel="y [m]",
           title=f"{scenario.name}: raw optimizer paths")
    ax.legend(fontsize=7, loc="lower right")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def main(args: argparse.Namespace) -> int:
    from wolfnav.errors import InputError
    from wolfnav.mapserver.raster import rasterize
    from wolfnav.planner.core import PLANNERS, PlannerConfig
    from wolfnav.bench.shortest import scenario_shortest_path
    from wolfnav.world.scenario import load_scenario

    from wolfnav.bench import planning_worlds

    if planning_worlds.wants_worlds(args):
        return planning_worlds.main(args)
    planners = [p.strip() for p in (args.planners or ",".join(PLANNER_ORDER)).split(",") if p.strip()]
    for p in planners:
        if p not in PLANNERS:
            raise InputError(f"unknown planner {p!r}", field="--planners")
    args.runs = 50 if args.runs is None else args.runs
    if args.runs < 1:
        raise InputError(f"must be >= 1, got {args.runs}", field="--runs")
    scenario = load_scenario(args.scenario)
    grid = rasterize(scenario, args.resolution)
    # each planner as itself: no hand-over to gsgwo-guided (the paper's comparison, Table 5)
    config = PlannerConfig(robot_radius_m=scenario.robot.radius_m, fallback=False)
    shortest = scenario_shortest_path(scenario, config.inflation_m)
    results = run_planners(scenario, grid, planners, args.runs, config)
    rows = []
    for name in planners:
        rs = results[name]
        times = float(np.mean([r.time_ms for r in rs]))
        paper = dict(zip(("paper_mean", "paper_best", "paper_worst", "paper_std"), PAPER_TABLE5.get(name, ())))
        for tag, lengths in (("raw", [r.length_m if r.feasible else math.nan for r in rs]),
                             ("post", [r.post_length_m if r.feasible else math.nan for r in rs])):
            rows.append({"planner": name, "path": tag, **summarise(lengths, shortest.length_m),
                         "mean_ms": times, **paper})
    for r in rows:
        r["feasible"] = f"{r['feasible']}/{args.runs}"
    print_table(rows, COLUMNS, title=(
        f"Table 5 on {scenario.name}: {args.runs} seeds, W=5 N=20 K=100, inflation {config.inflation_m:.2f} m "
        f"(gsgwo-guided: lethal below {config.robot_radius_m:.2f} m, soft beyond, W from its guide); "
        f"exact shortest {shortest.length_m:.4f} m (straight line "
        f"{math.dist(scenario.robot.start, scenario.robot.goal):.4f} m). Paper columns: its own map, MATLAB."))
    out = Path(args.out)
    payload = {
        "scenario": scenario.name, "runs": args.runs, "inflation_m": config.inflation_m,
        "shortest_m": shortest.length_m, "shortest_path": shortest.points.tolist(), "rows": rows,
        "runs_detail": {n: [{"seed": r.seed, "feasible": r.feasible, "reason": r.reason, "length_m": r.length_m,
                             "post_length_m": r.post_length_m, "fitness": r.fitness, "time_ms": r.time_ms,
                             "runs": r.runs, "waypoints": r.waypoints.tolist()} for r in rs]
                        for n, rs in results.items()},
    }
    path = write_json("planning", payload, out)
    print(f"written {path}")
    if not args.no_plot:
        png = path.with_suffix(".png")
        plot_paths(png, scenario, grid, results, shortest)
        print(f"written {png}")
    return 0
