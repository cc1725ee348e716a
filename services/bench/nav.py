"""`wolfnav bench nav`: success rates over many worlds, each run judged from the sim's ground truth.

Worlds (one of):
    wolfnav bench nav                                  # the packaged scenarios (`wolfnav scenarios`)
    wolfnav bench nav DIR                              # every *.toml in DIR
    wolfnav bench nav --suite barn                     # the 250 BARN worlds shipped with wolfnav
    wolfnav bench nav --generate crowd --count 20 --seed 0 [--difficulty D]
each × `--seeds N` (seeds 0..N-1) × `--methods` (default: all three below; for barn gsgwo+idwa
alone, the method BARN's baseline is compared with). `--sample K` keeps K worlds spread evenly over
the list (BARN's are ordered from easy to hard, so a sample keeps the mix).

Methods, each a lockstep `wolfnav run` (`--rate 0`, deterministic):
    gsgwo+idwa               ours: GSGWO plan, IDWA with the lidar-tracked motion prediction
    gsgwo-paper+idwa-paper   the paper's fusion (Sec. 6) as published: `--planner gsgwo-paper`
                             (Table 2's Smax = 20) and `--no-predict-motion`
    dwa                      plain DWA (Sec. 4) heading for the goal
    gsgwo+idwa-safe          ours with --braking-admissibility (asked for by name only)
    gsgwo-guided+idwa        ours on the costmap-guided planner (asked for by name only)
    gsgwo+idwa-no-turn-back  ours with --no-turn-back, the braking check before 2026-12-17 (by name only)

`--jobs` runs go at once (default: the machine's cores), each in a worker process that runs
`wolfnav run` (its own launcher, router and services) and judges the recording it wrote
(wolfnav.bench.judge: pose from odom, obstacles from sim/obstacles, contacts from the sim's report).

Output, under --out (default logs/bench):
    nav-<utc>.json              every run's verdict, the table rows, the machine
    nav-<utc>/failures/         each failed run's MCAP and its `wolfnav report --plot` PNG, and
    nav-<utc>/failures.txt      one line per failure saying what happened
The table (stdout) has one row per kind × method; a kind is a world's name up to its last "-"
(barn, clutter, paper-dyn...). `errors` counts runs the machinery lost (no summary from `wolfnav run`,
or a recording that ends short of the goal the launcher saw) and leaves them out of every rate. With barn, BARN's own figures are printed beside its published
move_base DWA baseline. Successful runs' recordings are deleted unless --keep-logs.
"""
from __future__ import annotations

import argparse
import datetime as dt
import math
import os
import shutil
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from wolfnav import lifetime
from wolfnav.bench.report import Progress, print_table, write_json
from wolfnav.bench.runs import RunSpec, run_one
from wolfnav.errors import InputError
from wolfnav.recorder.writer import recording_paths

METHODS = {  # name -> (planner, controller, extra run flags)
    "gsgwo+idwa": ("gsgwo", "idwa", ()),
    "gsgwo-paper+idwa-paper": ("gsgwo-paper", "idwa", ("--no-predict-motion",)),
    "dwa": ("gsgwo", "dwa", ()),
    "gsgwo+idwa-safe": ("gsgwo", "idwa", ("--braking-admissibility",)),  # opt-in: not in the default set
    "gsgwo-guided+idwa": ("gsgwo-guided", "idwa", ()),  # opt-in: not in the default set
    "gsgwo+idwa-no-turn-back": ("gsgwo", "idwa", ("--no-turn-back",)),  # opt-in: the default before 2026-12-17
}
DEFAULT_METHODS = ("gsgwo+idwa", "gsgwo-paper+idwa-paper", "dwa")
BARN_METHODS = ("gsgwo+idwa",)
BARN_TIMEOUT_S = 100.0  # BARN's rule: the goal within 100 s
# The ICRA BARN Challenge's move_base DWA baseline (50 worlds x 10 runs), see bench/data/README.md
BARN_BASELINE = {"success": 0.88, "collision": 0.048, "timeout": 0.072, "mean_time_s": 33.5, "score": 0.1693}
# what the judge reads; scans and commands are most of a recording and it needs neither
JUDGED_KEYS = ("odom", "sim/status", "sim/obstacles", "rosout", "goal_pose", "plan", "planner/status",
               "controller/status")
COLUMNS = ["kind", "method", "runs", "errors", "success", "contact", "at_fault", "timeout", "stopped", "time_s",
           "path_ratio", "spl", "barn_score", "feasible", "replans", "recoveries"]


def add_world_arguments(p: argparse.ArgumentParser, dir_help: str) -> None:
    """The world set of `world_files`: DIR, --suite, --generate (and its knobs), --sample."""
    p.add_argument("dir", nargs="?", metavar="DIR", help=dir_help)
    p.add_argument("--suite", choices=("packaged", "barn"), help="packaged scenarios or the 250 BARN worlds")
    p.add_argument("--generate", metavar="KIND", help="generated worlds of this kind (clutter, doorways, large, crowd)")
    p.add_argument("--count", type=int, default=10, help="with --generate: how many worlds (default 10)")
    p.add_argument("--seed", type=int, default=0, help="with --generate: the first world's seed (default 0)")
    p.add_argument("--difficulty", type=float, default=0.5, help="with --generate: 0..1 (default 0.5)")
    p.add_argument("--sample", type=int, metavar="K", help="only K worlds, spread evenly over the list")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_world_arguments(p, "a folder of scenario files (default: the packaged ones)")
    p.add_argument("--seeds", type=int, default=1, help="run seeds 0..N-1 per world and method (default 1)")
    p.add_argument("--methods", help=f"comma-separated of {', '.join(METHODS)} (default all; barn: gsgwo+idwa)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="runs at once (default: the cores)")
    p.add_argument("--timeout", type=float, metavar="S", help="sim seconds per run (default 120; barn 100)")
    p.add_argument("--out", default="logs/bench", help="folder for the JSON and the run folder (default logs/bench)")
    p.add_argument("--keep-logs", action="store_true", help="keep successful runs' recordings too")


# ---- the worlds ------------------------------------------------------------------------------------

def kind_of(name: str) -> str:
    return name.rsplit("-", 1)[0] if "-" in name else name


def shortest_of(path: Path, scenario) -> float:
    """The world's [meta] shortest_path_m, else computed (wolfnav.bench.pathcheck)."""
    with open(path, "rb") as f:
        meta = tomllib.load(f).get("meta", {})
    if "shortest_path_m" in meta:
        return float(meta["shortest_path_m"])
    from wolfnav.bench.pathcheck import shortest_length

    return shortest_length(scenario)[0]


def world_files(args, folder: Path) -> list[Path]:
    chosen = [x for x in (args.dir, args.suite, args.generate) if x]
    if len(chosen) > 1:
        raise InputError("give one of DIR, --suite, --generate", field="worlds")
    if args.generate:
        from wolfnav.bench.worlds import write_worlds

        files = write_worlds(args.generate, args.seed, args.count, folder / "worlds", args.difficulty)
    elif args.suite == "barn":
        from wolfnav.bench.barn import extract

        files = extract(folder / "worlds")
    elif args.dir:
        d = Path(args.dir)
        if not d.is_dir():
            raise InputError("not a folder", source=args.dir)
        files = sorted(d.glob("*.toml"))
        if not files:
            raise InputError("no *.toml scenario files in this folder", source=args.dir)
    else:
        from wolfnav.world.scenario import list_scenarios, scenario_path

        files = [scenario_path(n) for n, _ in list_scenarios()]
    if args.sample is not None:
        if args.sample < 1:
            raise InputError(f"must be at least 1, got {args.sample}", field="--sample")
        if args.sample < len(files):
            files = [files[int(i)] for i in np.unique(np.linspace(0, len(files) - 1, args.sample).round())]
    return files


def parse_methods(text: str | None, barn: bool) -> list[str]:
    if not text:
        return list(BARN_METHODS if barn else DEFAULT_METHODS)
    methods = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in methods if s not in METHODS]
    if bad or not methods:
        raise InputError(f"unknown method(s) {bad or text!r}; choose from {', '.join(METHODS)}", field="--methods")
    return methods


# ---- one run, in a worker process ----------------------------------------------------------------

def run_and_judge(task: dict) -> dict:
    """Run one world with one method and seed, judge its recording, file it (failures kept)."""
    from wolfnav.bench.judge import describe, judge
    from wolfnav.logs.reader import read_log
    from wolfnav.world.scenario import load_scenario

    planner, controller, flags = METHODS[task["method"]]
    record = Path(task["record"])
    spec = RunSpec(task["world"], planner=planner, controller=controller, seed=task["seed"], rate=0.0,
                   timeout_s=task["timeout_s"], record=str(record), flags=tuple(flags))
    summary = run_one(spec)
    row = {k: task[k] for k in ("world", "name", "kind", "method", "seed")}
    row.update(wall_s=summary.get("wall_s"), exit_code=summary.get("exit_code"))
    services = record.with_suffix(".services")
    if "error" in summary or not record.exists():
        row.update(outcome="error", success=False, error=summary.get("error", "no recording"))
        row["what"] = f"machinery error: {row['error']}"
        return row
    scenario = load_scenario(task["world"])
    verdict = judge(read_log(str(record), keys=JUDGED_KEYS), scenario, task["shortest_m"], task["timeout_s"], summary.get("reason", ""))
    row.update(verdict)
    if summary.get("reached") and not verdict["reached"] and not verdict["contact"]:
        # the launcher saw the goal but the recording ends short of it: the file lost its tail, so the
        # run cannot be judged from ground truth; a machinery error, kept with the failures to look at
        row.update(outcome="error", success=False, error=(
            f"recording incomplete: it ends at t = {verdict['sim_end_s']:.1f} s, "
            f"{verdict['distance_to_goal_m'] or 0:.2f} m from the goal, where the launcher saw the goal reached"))
    # the MCAP, its bag folder (a hard link to the same bytes) and any sidecar go together
    parts = recording_paths(record) + ([services] if services.exists() else [])
    if row["success"] and not task["keep_logs"]:
        for p in parts:
            shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)
    elif not row["success"]:
        failures = Path(task["failures"])
        failures.mkdir(parents=True, exist_ok=True)
        kept = failures / record.name
        for p in parts:
            shutil.move(str(p), failures / p.name)
        row["log"] = str(kept)
        row["what"] = f"machinery error: {row['error']}" if "error" in row else describe(verdict)
        try:
            from wolfnav.report.plot import plot_run

            png = kept.with_suffix(".png")
            plot_run(read_log(str(kept)), str(png))
            row["plot"] = str(png)
        except Exception as exc:  # a figure that fails must not lose the run's verdict
            row["plot_error"] = f"{type(exc).__name__}: {exc}"
    return row


# ---- tables ----------------------------------------------------------------------------------------

def _mean(vals) -> float | None:
    vals = [v for v in vals if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)]
    return float(np.mean(vals)) if vals else None


def summarise(runs: list[dict]) -> dict:
    """One row: rates over the runs that ran (machinery errors apart), means of the scores over all of
    them (a failure scores 0), time and path ratio over the successes."""
    errors = sum(1 for r in runs if r["outcome"] == "error")
    runs = [r for r in runs if r["outcome"] != "error"]
    n = len(runs)
    ok = [r for r in runs if r["success"]]

    def share(pred) -> float | None:
        return sum(1 for r in runs if pred(r)) / n if n else None

    return {
        "runs": n, "errors": errors,
        "success": share(lambda r: r["success"]),
        "contact": share(lambda r: r["outcome"] == "contact"),
        "at_fault": share(lambda r: r["outcome"] == "contact" and r.get("at_fault")),
        "timeout": share(lambda r: r["outcome"] == "timeout"),
        "stopped": share(lambda r: r["outcome"] == "stopped"),
        "time_s": _mean(r["sim_time_s"] for r in ok),
        "path_ratio": _mean(r["path_ratio"] for r in ok),
        "spl": _mean(r["spl"] for r in runs),
        "barn_score": _mean(r["barn_score"] for r in runs),
        "feasible": share(lambda r: r["plan_feasible"]),
        "replans": _mean(r["replans"] for r in runs),
        "recoveries": _mean(r["recoveries"] for r in runs),
    }


def barn_figures(runs: list[dict]) -> dict:
    """BARN's own figures: success, collision and timeout rates, mean time (successes), mean score."""
    s = summarise(runs)
    return {"success": s["success"], "collision": s["contact"], "timeout": s["timeout"],
            "other": s["stopped"], "mean_time_s": s["time_s"], "score": s["barn_score"], "runs": s["runs"]}


def _pct(v) -> str:
    return "-" if v is None else f"{v:.0%}"


def _printable(row: dict) -> dict:
    out = dict(row)
    for k in ("success", "contact", "at_fault", "timeout", "stopped", "feasible"):
        out[k] = _pct(row[k])
    for k in ("time_s", "path_ratio", "spl", "barn_score", "replans", "recoveries"):
        out[k] = "-" if row[k] is None else f"{row[k]:.3g}"
    return out


def print_barn(fig: dict, method: str) -> None:
    rows = [{"": f"wolfnav {method}", **{k: fig[k] for k in BARN_BASELINE}},
            {"": "BARN move_base DWA (published)", **BARN_BASELINE}]
    printable = [{k: ("-" if v is None else (f"{v:.3f}" if isinstance(v, float) else v)) for k, v in r.items()}
                 for r in rows]
    print_table(printable, ["", *BARN_BASELINE], title=f"BARN ({fig['runs']} runs; success = goal within 100 s, "
                "no contact; score = success * t_opt / clip(t, 2 t_opt, 8 t_opt))")


# ---- the command ------------------------------------------------------------------------------------

def main(args: argparse.Namespace) -> int:
    from wolfnav.world.scenario import load_scenario

    barn = args.suite == "barn"
    methods = parse_methods(args.methods, barn)
    if args.jobs < 1:
        raise InputError(f"must be at least 1, got {args.jobs}", field="--jobs")
    if args.seeds < 1:
        raise InputError(f"must be at least 1, got {args.seeds}", field="--seeds")
    timeout_s = args.timeout if args.timeout is not None else (BARN_TIMEOUT_S if barn else 120.0)
    stamp = dt.datetime.now(dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    folder = Path(args.out) / f"nav-{stamp}"
    (folder / "runs").mkdir(parents=True, exist_ok=True)
    files = world_files(args, folder)
    worlds = []
    for f in files:
        sc = load_scenario(str(f))  # every world loads before any run starts
        worlds.append((f, sc.name, shortest_of(f, sc)))

    tasks = [{"world": str(f), "name": name, "kind": kind_of(name), "method": method, "seed": seed,
              "shortest_m": shortest, "timeout_s": timeout_s, "keep_logs": args.keep_logs,
              "record": str(folder / "runs" / f"{name}-{method}-s{seed}.mcap"), "failures": str(folder / "failures")}
             for f, name, shortest in worlds for method in methods for seed in range(args.seeds)]
    bar = Progress(len(tasks), "nav")
    t0 = time.perf_counter()
    rows = []
    # workers end with the bench (a SIGTERM to it alone left them and their runs going)
    with ProcessPoolExecutor(max_workers=args.jobs, initializer=lifetime.die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        futures = [pool.submit(run_and_judge, t) for t in tasks]
        for fut in as_completed(futures):
            row = fut.result()
            rows.append(row)
            bar.step(note=f"{row['name']} {row['method']}: {row['outcome']}")
    wall_s = time.perf_counter() - t0
    order = {(t["name"], t["method"], t["seed"]): k for k, t in enumerate(tasks)}
    rows.sort(key=lambda r: order[(r["name"], r["method"], r["seed"])])

    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    table = [{"kind": k, "method": mt, **summarise([r for r in rows if r["kind"] == k and r["method"] == mt])}
             for k in kinds for mt in methods]
    print_table([_printable(r) for r in table], COLUMNS, title=(
        f"bench nav: {len(worlds)} world(s) x {len(methods)} method(s) x {args.seeds} seed(s), lockstep, "
        f"jobs {args.jobs}, wall {wall_s:.0f} s ({wall_s / max(len(tasks), 1):.1f} s per run). Rates over runs; "
        "time_s, path_ratio over successes; spl, barn_score over all runs"))
    payload = {"worlds": [str(f) for f, _, _ in worlds], "methods": methods, "seeds": args.seeds, "jobs": args.jobs,
               "timeout_s": timeout_s, "wall_s": wall_s, "folder": str(folder),
               "method_flags": {mt: {"planner": METHODS[mt][0], "controller": METHODS[mt][1],
                                     "flags": list(METHODS[mt][2])} for mt in methods},
               "rows": table, "runs": rows}
    if barn:
        payload["barn"] = {mt: barn_figures([r for r in rows if r["method"] == mt]) for mt in methods}
        payload["barn_baseline"] = BARN_BASELINE
        for mt in methods:
            print_barn(payload["barn"][mt], mt)
    failed = [r for r in rows if not r["success"]]
    lines = [f"{r['name']} {r['method']} seed {r['seed']}: {r.get('what', r['outcome'])}"
             + (f"  [{r['log']}]" if r.get("log") else "") for r in failed]
    (folder / "failures.txt").write_text("".join(line + "\n" for line in lines))
    if not args.keep_logs:  # what is left there: successful runs' service logs
        shutil.rmtree(folder / "runs", ignore_errors=True)
    path = write_json("nav", payload, args.out)
    path = path.rename(Path(args.out) / f"nav-{stamp}.json")  # the same stamp as the run folder
    print(f"written {path}")
    print(f"{len(failed)} failure(s) listed in {folder / 'failures.txt'}" + (
        f", recordings and plots in {folder / 'failures'}" if failed else ""))
    return 0
