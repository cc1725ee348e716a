"""`wolfnav bench dynamic`: the paper's Sec. 7.2 study, plain DWA against the fusion as moving obstacles grow.

Maps. Count N in 1 … 6 is the packaged paper-dyn-N: paper-s2's eight static discs with N moving
obstacles. paper-dyn-1 is paper-s2 itself (the same obstacles, only the name differs), so count 1
is the paper's Scenario 2 and is labelled "1 (s2)"; it is not run twice. Count 0 is paper-s2 with its
box taken out (the eight static discs alone), written into the run folder as paper-s2-static.toml,
the static baseline that Fig. 10's curves start from.

Methods, each one lockstep `wolfnav run` (`--rate 0`) per count and seed:
- `dwa`: `--controller dwa`, Sec. 4 alone, heading straight for the goal (the planner still runs:
  the sim's lockstep clock starts at the first plan, but dwa ignores the path);
- `fusion`: gsgwo + idwa, Sec. 6;
- `fusion-no-adaptive-speed`, `fusion-no-path-offset`: the fusion with one of IDWA's additions off
  (formula 29 and formulas 30 to 32), so that each addition is measured on its own;
- `fusion-paper`: the fusion as the paper has it, without our lidar-tracked moving-obstacle
  prediction (`--no-predict-motion`), and `dwa-predict`: plain dwa with it, so that our
  improvement is shown side by side with the paper's version for both controllers;
- `fusion-safe` (not in the default set): the fusion with `--braking-admissibility` (controller
  README, "Braking admissibility");
- `fusion-no-turn-back` (not in the default set): the fusion whose braking check does not run the
  movers back the way they came (`--no-turn-back`; the default before 2026-12-17);
- `fusion-guided` (not in the default set): gsgwo-guided + idwa, the complete planner (a guide
  search round GSGWO: planner README), on the same worlds.

A run ends at the goal, at the first collision (the `run` default: a collision fails the job) or at
the sim timeout. Table per method × count: success rate (reached; a collision ends the run, so
reached means collision-free), the share of runs that ended in a collision, mean path length and
mean time to goal over the successful runs (None when there are none), and the least and the mean of
the runs' min clearance (robot edge to the nearest ground-truth obstacle, walls not counted).
`errors`: runs that gave no summary even when tried again (a service failed to start, say); they
are machinery failures, not the method's, and are left out of the rates.

Output under --out (default logs/bench): dynamic-<utc>.json (write_json), dynamic-<utc>-fig10.png
(mean path length against the count, per method), dynamic-<utc>-fig9-<method>.png (the largest
count's map with that method's driven paths over the seeds), and the runs' recordings in
dynamic-<utc>/ (`--no-keep-logs` drops them after the figures are drawn).
"""
from __future__ import annotations

import argparse
import datetime as dt
import math
import shutil
import time
from pathlib import Path

import numpy as np

from wolfnav.bench.report import Progress, parse_names, print_table, write_json
from wolfnav.bench.runs import RunSpec, run_many

METHODS = {  # name -> (controller, extra run flags)
    "dwa": ("dwa", ()),
    "fusion": ("idwa", ()),
    "fusion-no-adaptive-speed": ("idwa", ("--no-adaptive-speed",)),
    "fusion-no-path-offset": ("idwa", ("--no-path-offset",)),
    "fusion-paper": ("idwa", ("--no-predict-motion",)),
    "dwa-predict": ("dwa", ("--predict-motion",)),
    "fusion-safe": ("idwa", ("--braking-admissibility",)),
    "fusion-no-turn-back": ("idwa", ("--no-turn-back",)),
    "fusion-guided": ("idwa", ("--planner", "gsgwo-guided")),  # the run's last --planner wins
}
DEFAULT_METHODS = ("dwa", "fusion", "fusion-no-adaptive-speed", "fusion-no-path-offset", "fusion-paper", "dwa-predict")
MAX_COUNT = 6
STATIC_NAME = "paper-s2-static"
COLUMNS = ["method", "count", "scenario", "runs", "errors", "success", "collided", "path_m", "path_std_m", "time_s",
           "min_clear_m", "mean_clear_m"]
COLORS = {"dwa": "tab:blue", "fusion": "tab:red", "fusion-no-adaptive-speed": "tab:green",
          "fusion-no-path-offset": "tab:purple", "fusion-paper": "tab:orange", "dwa-predict": "tab:cyan",
          "fusion-safe": "tab:brown", "fusion-guided": "tab:olive",
          "fusion-no-turn-back": "tab:pink"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seeds", type=int, default=3, help="seeds 0 .. N-1 per method and count (default 3)")
    p.add_argument("--first-seed", type=int, default=0, metavar="S",
                   help="start the seeds at S instead of 0 (S .. S+N-1), to report on seeds not tuned on")
    p.add_argument("--counts", default="0,1,2,3,4,5,6",
                   help="numbers of moving obstacles, comma-separated, each in 0..6 (default 0,1,2,3,4,5,6)")
    p.add_argument("--methods", default=",".join(DEFAULT_METHODS),
                   help=f"comma-separated of {', '.join(METHODS)} (default {','.join(DEFAULT_METHODS)})")
    p.add_argument("--out", default="logs/bench", help="folder for JSON, PNGs and recordings (default logs/bench)")
    p.add_argument("--jobs", type=int, default=2, help="runs at once (default 2, right for 2 cores)")
    p.add_argument("--timeout", type=float, default=120.0, metavar="S", help="sim seconds per run (default 120)")
    p.add_argument("--no-keep-logs", action="store_true", help="delete the recordings once the figures are drawn")


def parse_counts(text: str) -> list[int]:
    from wolfnav.errors import InputError

    try:
        counts = sorted({int(c) for c in text.split(",") if c.strip()})
    except ValueError:
        raise InputError(f"not a comma-separated list of integers: {text!r}", field="--counts") from None
    if not counts or counts[0] < 0 or counts[-1] > MAX_COUNT:
        raise InputError(f"each count must be in 0..{MAX_COUNT}, got {text!r}", field="--counts")
    return counts


def parse_methods(text: str) -> list[str]:
    return parse_names(text, METHODS, "--methods", "method")


def scenario_for(count: int, folder: Path) -> str:
    """The scenario (packaged name or file) with `count` moving obstacles; count 0 is written to `folder`."""
    if count > 0:
        return f"paper-dyn-{count}"
    path = folder / f"{STATIC_NAME}.toml"
    if not path.exists():
        path.write_text(static_toml())
    return str(path)


def static_toml() -> str:
    """paper-s2's file without its moving obstacle(s): the same text, block by block."""
    from wolfnav.world.scenario import scenario_path

    head, *blocks = scenario_path("paper-s2").read_text().split("[[obstacle]]")
    head = head.replace('name = "paper-s2"', f'name = "{STATIC_NAME}"', 1)
    head = "\n".join(f'description = "paper-s2 without its moving box: the eight static discs"'
                     if line.startswith("description") else line for line in head.splitlines()) + "\n"
    kept = [b for b in blocks if "velocity" not in b and "waypoints" not in b]
    return head + "".join("[[obstacle]]" + b for b in kept)


def count_label(count: int) -> str:
    return {0: "0 (static)", 1: "1 (s2)"}.get(count, str(count))


def summarise(runs: list[dict]) -> dict:
    """One table row's numbers from the runs of one method and count.

    Runs with an `error` (no summary: the machinery failed, see runs.run_one) are counted in
    `errors` and left out of every rate and mean.
    """
    errors = sum(1 for r in runs if "error" in r)
    runs = [r for r in runs if "error" not in r]
    ok = [r for r in runs if r.get("reached")]
    clear = [r["min_clearance_m"] for r in runs if _finite(r.get("min_clearance_m"))]
    lengths = [r["path_length_m"] for r in ok if _finite(r.get("path_length_m"))]
    times = [r["time_s"] for r in ok if _finite(r.get("time_s"))]
    return {
        "runs": len(runs),
        "errors": errors,
        "success": len(ok) / len(runs) if runs else 0.0,
        "collided": sum(1 for r in runs if r.get("collisions", 0) > 0) / len(runs) if runs else 0.0,
        "path_m": float(np.mean(lengths)) if lengths else None,
        "path_std_m": float(np.std(lengths)) if lengths else None,
        "time_s": float(np.mean(times)) if times else None,
        "min_clear_m": float(min(clear)) if clear else None,
        "mean_clear_m": float(np.mean(clear)) if clear else None,
    }


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def plot_lengths(path: Path, rows: list[dict], methods: list[str]) -> None:
    """Fig. 10: mean path length (successful runs, ± std) against the number of moving obstacles."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, method in enumerate(methods):
        mine = [r for r in rows if r["method"] == method]
        x = np.array([r["count"] for r in mine], float)
        y = np.array([np.nan if r["path_m"] is None else r["path_m"] for r in mine])
        e = np.array([np.nan if r["path_std_m"] is None else r["path_std_m"] for r in mine])
        color = COLORS.get(method)
        ax.errorbar(x, y, yerr=e, fmt=("--" if method == "dwa" else "-") + "o", color=color, capsize=3, ms=4,
                    label=method)  # a count without a success is a gap in the line
        for r, yi in zip(mine, y):
            if r["success"] < 1.0:
                at = (r["count"], yi) if np.isfinite(yi) else (r["count"], 0.0)
                ax.annotate(f"{r['success']:.0%}", at, fontsize=7, color=color, textcoords="offset points",
                            xytext=(4, 4 + 9 * k), xycoords=("data", "data" if np.isfinite(yi) else "axes fraction"))
    ax.set(xlabel="number of moving obstacles (0: paper-s2 static discs, 1: paper-s2)",
           ylabel="mean path length to goal [m]", title="Fig. 10 reproduced: path length over successful runs "
           "(labels: success rate when < 100%; 0% at the bottom)")
    ax.title.set_fontsize(9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def plot_trajectories(path: Path, scenario, method: str, results: list[tuple[RunSpec, dict]]) -> None:
    """Fig. 9 for one method: the map, moving obstacles' tracks over the longest run, each seed's path."""
    from matplotlib import patches

    from wolfnav.logs.reader import read_log
    from wolfnav.schemas import messages as m
    from wolfnav.world.motion import obstacle_position

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    t_end = max([r["time_s"] for _, r in results if _finite(r.get("time_s"))] or [0.0])
    for ob in scenario.obstacles:
        x, y = obstacle_position(ob, 0.0)
        style = dict(facecolor="none" if ob.moving else "black", edgecolor="black", lw=1.2)
        if ob.kind == "circle":
            ax.add_patch(patches.Circle((x, y), ob.radius_m, **style))
        else:
            w, h = ob.size
            ax.add_patch(patches.Rectangle((x - w / 2, y - h / 2), w, h, angle=math.degrees(ob.angle_rad),
                                           rotation_point="center", **style))
        if ob.moving:
            track = np.array([obstacle_position(ob, t) for t in np.linspace(0.0, t_end, 200)])
            ax.plot(track[:, 0], track[:, 1], ":", color="gray", lw=1.0)
    for spec, r in results:
        if not spec.record or not Path(spec.record).exists():
            continue
        xy = np.array([m.odom_state(o)[:2] for _, o in read_log(spec.record).decoded("odom")])
        if len(xy) == 0:
            continue
        tag = "goal" if r.get("reached") else (r.get("reason") or "failed")
        ax.plot(xy[:, 0], xy[:, 1], "--" if method == "dwa" else "-", lw=1.4,
                label=f"seed {spec.seed}: {tag}, {r.get('path_length_m', float('nan')):.2f} m")
        if not r.get("reached"):
            ax.plot(*xy[-1], "x", color="black", ms=8)
    ax.plot(*scenario.robot.start, "ko", mfc="none", ms=9)
    ax.plot(*scenario.robot.goal, "k^", ms=9)
    xmin, ymin, xmax, ymax = scenario.bounds
    ax.set(xlim=(xmin, xmax), ylim=(ymin, ymax), aspect="equal", xlabel="x [m]", ylabel="y [m]",
           title=f"Fig. 9: {method} on {scenario.name} (hollow: moving obstacles at t = 0, dotted: their tracks)")
    ax.title.set_fontsize(8)
    ax.legend(fontsize=7, loc="lower right")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def main(args: argparse.Namespace) -> int:
    from wolfnav.errors import InputError
    from wolfnav.world.scenario import load_scenario

    counts, methods = parse_counts(args.counts), parse_methods(args.methods)
    if args.seeds < 1:
        raise InputError(f"must be >= 1, got {args.seeds}", field="--seeds")
    if args.first_seed < 0:
        raise InputError(f"must be >= 0, got {args.first_seed}", field="--first-seed")
    out = Path(args.out)
    stamp = dt.datetime.now(dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    folder = out / f"dynamic-{stamp}"
    folder.mkdir(parents=True, exist_ok=True)
    scenarios = {c: scenario_for(c, folder) for c in counts}
    plan = [(method, count, RunSpec(scenarios[count], controller=METHODS[method][0], seed=seed, rate=0.0,
                                    timeout_s=args.timeout, flags=METHODS[method][1],
                                    record=str(folder / f"{method}-n{count}-s{seed}.mcap")))
            for count in counts for method in methods for seed in range(args.first_seed, args.first_seed + args.seeds)]
    label = {spec: f"{method} n={count} seed {spec.seed}" for method, count, spec in plan}
    bar = Progress(len(plan), "dynamic")
    t0 = time.perf_counter()
    summaries = run_many([spec for _, _, spec in plan], jobs=args.jobs,
                         on_done=lambda spec, r: bar.step(note=label[spec]))
    wall_s = time.perf_counter() - t0
    done = [(method, count, spec, r) for (method, count, spec), r in zip(plan, summaries)]

    rows = [{"method": method, "count": count, "scenario": Path(scenarios[count]).stem,
             **summarise([r for mt, c, _, r in done if mt == method and c == count])}
            for method in methods for count in counts]
    printable = [{**r, "count": count_label(r["count"]), "success": f"{r['success']:.0%}",
                  "collided": f"{r['collided']:.0%}"} for r in rows]
    print_table(printable, COLUMNS, title=(
        f"Sec. 7.2 on paper-s2 with 0..6 moving obstacles: {args.seeds} seed(s), lockstep, jobs {args.jobs}, "
        f"wall {wall_s:.0f} s. path/time: mean over successful runs; clearance: robot edge to obstacles"))
    payload = {
        "seeds": args.seeds, "counts": counts, "methods": methods, "wall_s": wall_s, "jobs": args.jobs,
        "timeout_s": args.timeout, "recordings": None if args.no_keep_logs else str(folder), "scenarios": {str(c): scenarios[c] for c in counts},
        "method_flags": {m: {"controller": METHODS[m][0], "flags": list(METHODS[m][1])} for m in methods},
        "rows": rows,
        "runs": [{"method": method, "count": count, "seed": spec.seed, **r} for method, count, spec, r in done],
    }
    path = write_json("dynamic", payload, out)
    print(f"written {path}")
    fig10 = path.with_name(path.stem + "-fig10.png")
    plot_lengths(fig10, rows, methods)
    print(f"written {fig10}")
    top = max(counts)
    scenario = load_scenario(scenarios[top])
    for method in methods:
        mine = [(spec, r) for mt, c, spec, r in done if mt == method and c == top]
        fig9 = path.with_name(f"{path.stem}-fig9-{method}.png")
        plot_trajectories(fig9, scenario, method, mine)
        print(f"written {fig9}")
    if args.no_keep_logs:
        shutil.rmtree(folder, ignore_errors=True)
    else:
        print(f"recordings in {folder}")
    return 0
