"""`wolfnav bench scaling`: how a cost grows with the work, as figures (PNG) and JSON.

    wolfnav bench scaling                      # every figure below
    wolfnav bench scaling --only plan          # one of: plan, control, sim, recorder, robots, lockstep
    wolfnav bench scaling --quick              # small sizes, few samples (the test's form)

- plan: gsgwo-guided's plan time on a prepared map (as the planner service pays it) and its length
  over the world's recorded shortest, against the map's side (12, 30, 60 m squares at 0.05 m, the
  obstacle density of the `large` kind held at 0.05 per square metre) and against the obstacle
  count (a 60 m square with 50 to 300 obstacles, the `large` kind's range; denser 30 m squares
  of boxes up to 3 m have no way through). Worlds from `wolfnav.bench.worlds.large` at
  world seeds 0..2, each planned at seeds 1..5 after its first plan.
- control: one IDWA step with motion prediction (420 candidates x 30 steps), against the lidar's
  beams (360, 720, 1440, three movers in view) and against the movers in view (0 to 12, 360
  beams), in `perf_control`'s room.
- sim: the simulator alone, free running as in `perf_sim` (0.01 s physics, a 360-beam scan every
  0.1 s, a constant command, no bus), its real-time factor against the obstacle count (20 to 400
  on a square holding 0.2 obstacles per square metre, a third of them moving). A lockstep run
  also pays the bus round trips and the controller; this is the part the simulator sets.
- recorder, robots, lockstep: the services as OS processes on a router (scaling_procs.py): the
  recorder's throughput against the message size (100 B to 1 MB), scan -> cmd_vel at real time
  against the robots on one router (1, 2, 4, 8), and a whole lockstep run's real-time factor
  against the obstacle count (the plan figure's 60 m worlds).

Plan times are the process CPU time per call (time.process_time), which other jobs on the
machine change less than the wall time; control steps are timed on the wall clock as
`perf_control` does (numpy's helper threads make a process's CPU time overstate a step by about
half); medians and p99 over the samples. The JSON holds every series
and the machine.
"""
from __future__ import annotations

import argparse
import math
import time
import tomllib
from pathlib import Path

import numpy as np

from wolfnav.bench import scaling_procs
from wolfnav.bench.report import Progress, percentiles, write_json
from wolfnav.errors import InputError

FIGURES = ("plan", "control", "sim", "recorder", "robots", "lockstep")
DENSITY_PER_M2 = 0.05  # obstacles per square metre: `large` at d = 0.5 has 175 on 45 m on average, ~0.09


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--only", action="append", default=[], metavar="FIGURE",
                   help=f"only these figures ({', '.join(FIGURES)}; default all)")
    p.add_argument("--quick", action="store_true", help="small sizes and few samples (for tests)")
    p.add_argument("--out", default="logs/bench", help="folder for the JSON and PNGs (default logs/bench)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNGs")


def _world(side_m: float, count: int, seed: int):
    """A `large` world of the given side and obstacle count that has a path for the robot (drawn
    again from the same generator until it has, as `wolfnav scenarios generate` does), parsed, with
    the length of its checked shortest path and its scenario file's text."""
    from wolfnav.bench import worlds
    from wolfnav.bench.pathcheck import shortest_length
    from wolfnav.world.scenario import parse_scenario

    rng = np.random.default_rng([worlds.KINDS.index("large"), 1000 + seed])
    name = f"scaling-{side_m:g}m-{count}-{seed}"
    for _ in range(worlds.MAX_ATTEMPTS):
        w = worlds.large(rng, 0.5, size=side_m, count=count)
        text = worlds.to_toml(name, "bench scaling", w, None)
        try:
            scenario = parse_scenario(tomllib.loads(text), source=name)
        except InputError:
            continue  # start or goal not clear
        length = shortest_length(scenario)[0]
        if math.isfinite(length):
            return scenario, length, text
    raise RuntimeError(f"{name}: no world with a path in {worlds.MAX_ATTEMPTS} draws")


def plan_series(points: list[tuple[float, int]], world_seeds: int, plan_seeds: int, progress: Progress) -> list[dict]:
    """Per (side, count): CPU ms median / p99 of the plans on prepared maps, and the mean length ratio."""
    from wolfnav.mapserver.raster import rasterize
    from wolfnav.planner import guide, pathcost
    from wolfnav.planner.core import PlannerConfig, create_plan

    pathcost.warm_up()
    guide.warm_up()
    config = PlannerConfig()
    out = []
    for side, count in points:
        cpu, ratios, first, cells = [], [], [], 0
        for ws in range(world_seeds):
            scenario, shortest, _ = _world(side, count, ws)
            grid = rasterize(scenario, 0.05)
            cells = grid.width * grid.height
            start, goal = scenario.robot.start, scenario.robot.goal
            c = time.process_time()
            create_plan(grid, start, goal, "gsgwo-guided", 0, config)  # the map's first plan
            first.append(time.process_time() - c)
            for seed in range(1, plan_seeds + 1):
                c = time.process_time()
                r = create_plan(grid, start, goal, "gsgwo-guided", seed, config)
                cpu.append(time.process_time() - c)
                if r.feasible and math.isfinite(shortest) and shortest > 0:
                    ratios.append(r.post_length_m / shortest)
            progress.step(note=f"plan {side:g} m, {count} obstacles")
        p = percentiles(cpu, scale=1e3)
        out.append({"side_m": side, "obstacles": count, "cells": cells, "cpu_ms_median": p["median"],
                    "cpu_ms_p99": p["p99"], "first_plan_cpu_ms_max": max(first) * 1e3,
                    "length_ratio_mean": float(np.mean(ratios)) if ratios else math.nan,
                    "feasible": f"{len(ratios)}/{len(cpu)}"})
    return out


def control_series(beams: list[int], movers: list[int], steps: int, progress: Progress) -> dict:
    """Control step CPU ms against beams (3 movers) and against movers (360 beams)."""
    from wolfnav.bench.perf_control import room, timed_steps
    from wolfnav.controller import ControllerConfig, make_controller

    def one(n_beams: int, n_movers: int) -> dict:
        rng = np.random.default_rng(7)
        cfg = ControllerConfig(predict_motion=True)
        ctrl = make_controller("idwa", cfg)
        path, discs = room(rng)
        # movers on a ring 2.5 m out, each to and fro across it at 0.3 to 0.5 m/s
        ang = 2 * math.pi * np.arange(n_movers) / max(n_movers, 1)
        mv = np.array([(2.5 * math.cos(a), 2.5 * math.sin(a), 0.25, -0.4 * math.sin(a), 0.4 * math.cos(a), 10.0 + k)
                       for k, a in enumerate(ang)]).reshape(-1, 6)
        wall, tracked = [], []
        for dt, out in timed_steps(ctrl, rng, path, discs, mv, steps, n_beams):
            wall.append(dt)
            tracked.append(len(out.moving or []))
        p = percentiles(wall, scale=1e3)
        progress.step(note=f"control {n_beams} beams, {n_movers} movers")
        return {"beams": n_beams, "movers": n_movers, "wall_ms_median": p["median"], "wall_ms_p99": p["p99"],
                "tracked_mean": float(np.mean(tracked))}

    return {"beams": [one(b, 3) for b in beams], "movers": [one(360, m) for m in movers]}


def sim_series(counts: list[int], sim_s: float, progress: Progress) -> list[dict]:
    """Free-running real-time factor of the simulator against the obstacle count."""
    from wolfnav.sim2d.world import STEP_S, Sim
    from wolfnav.world.model import Obstacle, Robot, Scenario

    out = []
    for n in counts:
        rng = np.random.default_rng(n)
        side = math.sqrt(n / 0.2)
        obs = []
        for i in range(n):
            c = (float(rng.uniform(1.0, side - 1.0)), float(rng.uniform(1.0, side - 1.0)))
            if math.dist(c, (0.5, 0.5)) < 1.5:
                c = (c[0] + 1.5, c[1] + 1.5)  # keep the start clear
            motion = {"velocity": (float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.3, 0.3)))} if i % 3 == 0 else {}
            if i % 2:
                obs.append(Obstacle(index=i, kind="circle", center=c, radius_m=float(rng.uniform(0.2, 0.6)), **motion))
            else:
                obs.append(Obstacle(index=i, kind="box", center=c, size=(float(rng.uniform(0.3, 1.0)), 0.5),
                                    angle_rad=float(rng.uniform(0, math.pi)), **motion))
        robot = Robot(radius_m=0.2, start=(0.5, 0.5), goal=(side - 0.5, side - 0.5))
        sim = Sim(Scenario(name=f"scaling-sim-{n}", description="", bounds=(0.0, 0.0, side + 1.0, side + 1.0),
                           robot=robot, obstacles=tuple(obs)), seed=0)
        per_scan = int(round(sim.lidar.scan_period_s / STEP_S))
        t0 = time.perf_counter()
        for k in range(int(round(sim_s / STEP_S))):
            if k % per_scan == 0:
                sim.set_command(0.3, 0.2)
                sim.scan()
            sim.step()
        out.append({"obstacles": n, "side_m": side, "sim_s": sim_s, "real_time_factor": sim_s / (time.perf_counter() - t0)})
        progress.step(note=f"sim {n} obstacles")
    return out


# One-axes figures: x key, x label, (y key, style, label) lines, y label, log x, title.
SINGLE = {
    "sim": ("obstacles", "obstacles (0.2 per m², a third moving)", [("real_time_factor", "o-", "")],
            "real-time factor, simulator alone", False, "the simulator's free-running speed against the obstacles"),
    "recorder": ("bytes", "LaserScan size [bytes]", [("msg_per_s", "o-", "messages/s"), ("mb_per_s", "s--", "MB/s")],
                 "recorded per second", True, "recorder throughput from another process against the message size"),
    "robots": ("robots", "robots on one router, real time", [("latency_ms_median", "o-", "median"),
                                                             ("latency_ms_p99", "s--", "p99")],
               "scan -> cmd_vel [ms]", False, "scan to cmd_vel across processes against the robots"),
    "lockstep": ("obstacles", "obstacles (60 m map)", [("real_time_factor", "o-", "")],
                 "real-time factor, whole lockstep run", False, "a lockstep run's speed against the obstacles"),
}


def plot(kind: str, data, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if kind in SINGLE:
        x_key, x_label, lines, y_label, log_x, title = SINGLE[kind]
        fig, ax = plt.subplots(figsize=(6, 4))
        x = [s[x_key] for s in data]
        for key, style, label in lines:
            ax.plot(x, [s[key] for s in data], style, label=label)
        ax.set_xlabel(x_label)
        ax.set_ylabel(y_label)
        ax.set_yscale("log")
        if log_x:
            ax.set_xscale("log")
        if len(lines) > 1:
            ax.legend(loc="best")
        fig.suptitle(title)
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        return
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    if kind == "plan":
        for ax, key, series, label in ((axes[0], "side_m", data["by_side"], "map side [m]"),
                                       (axes[1], "obstacles", data["by_count"],
                                        f"obstacles ({data['count_side_m']:g} m map)")):
            x = [s[key] for s in series]
            ax.plot(x, [s["cpu_ms_median"] for s in series], "o-", label="median")
            ax.plot(x, [s["cpu_ms_p99"] for s in series], "s--", label="p99")
            ax.set_xlabel(label)
            ax.set_ylabel("plan CPU time [ms], map prepared")
            twin = ax.twinx()
            twin.plot(x, [s["length_ratio_mean"] for s in series], "^:", color="tab:green", label="length / shortest")
            twin.set_ylabel("mean length / shortest", color="tab:green")
            ax.legend(loc="upper left")
        fig.suptitle("gsgwo-guided plan time and length against the work")
    else:
        for ax, key, series, label in ((axes[0], "beams", data["beams"], "lidar beams (3 movers)"),
                                       (axes[1], "movers", data["movers"], "movers in view (360 beams)")):
            x = [s[key] for s in series]
            ax.plot(x, [s["wall_ms_median"] for s in series], "o-", label="median")
            ax.plot(x, [s["wall_ms_p99"] for s in series], "s--", label="p99")
            ax.set_xlabel(label)
            ax.set_ylabel("control step wall time [ms]")
            ax.legend(loc="upper left")
        fig.suptitle("IDWA step with motion prediction, 420 candidates x 30 steps")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(args: argparse.Namespace) -> int:
    only = [f.strip() for item in args.only for f in item.split(",") if f.strip()] or list(FIGURES)
    bad = [f for f in only if f not in FIGURES]
    if bad:
        raise InputError(f"unknown figure(s) {', '.join(bad)}; choose from {', '.join(FIGURES)}", field="--only")
    q = args.quick
    sides = [12.0, 20.0] if q else [12.0, 30.0, 60.0]
    counts = [10, 40] if q else [50, 100, 200, 300]  # the `large` kind's range
    count_side = 20.0 if q else 60.0
    world_seeds, plan_seeds = (1, 2) if q else (3, 5)
    beams, movers, steps = ([360, 720], [0, 3], 20) if q else ([360, 720, 1440], [0, 3, 6, 12], 200)
    sim_counts, sim_s = ([20, 60], 2.0) if q else ([20, 50, 100, 200, 400], 30.0)
    sizes, rec_bytes, rec_max = ([100, 1_000_000], 1e6, 2000) if q else ([100, 1000, 10_000, 100_000, 1_000_000], 1e8, 30000)
    robots, robots_s = ([1], 2.0) if q else ([1, 2, 4, 8], 10.0)
    lockstep_counts, lockstep_side, lockstep_s = ([10], 20.0, 3.0) if q else ([50, 100, 200, 300], 60.0, 30.0)
    total = (("plan" in only) * world_seeds * (len(sides) + len(counts))
             + ("control" in only) * (len(beams) + len(movers)) + ("sim" in only) * len(sim_counts)
             + ("recorder" in only) * len(sizes) + ("robots" in only) * len(robots)
             + ("lockstep" in only) * len(lockstep_counts))
    progress = Progress(total, "scaling")
    payload: dict = {"quick": q}
    if "plan" in only:
        by_side = plan_series([(s, max(1, round(DENSITY_PER_M2 * s * s))) for s in sides], world_seeds, plan_seeds,
                              progress)
        by_count = plan_series([(count_side, c) for c in counts], world_seeds, plan_seeds, progress)
        payload["plan"] = {"by_side": by_side, "by_count": by_count, "count_side_m": count_side}
    if "control" in only:
        payload["control"] = control_series(beams, movers, steps, progress)
    if "sim" in only:
        payload["sim"] = sim_series(sim_counts, sim_s, progress)
    if "recorder" in only:
        payload["recorder"] = scaling_procs.recorder_series(sizes, rec_bytes, rec_max, progress)
    if "robots" in only:
        payload["robots"] = scaling_procs.robots_series(robots, robots_s, progress)
    if "lockstep" in only:
        worlds = [(lockstep_side, c, _world(lockstep_side, c, 0)[2]) for c in lockstep_counts]
        payload["lockstep"] = scaling_procs.lockstep_series(worlds, lockstep_s, progress)
    path = write_json("scaling", payload, args.out)
    for kind in FIGURES:
        if kind in payload:
            data = payload[kind]
            for row in (data["by_side"] + data["by_count"] if kind == "plan"
                        else data["beams"] + data["movers"] if kind == "control" else data):
                print(kind, " ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
            if not args.no_plot:
                png = path.with_name(path.stem + f"-{kind}.png")
                plot(kind, payload[kind], png)
                print(f"written {png}")
    print(f"written {path}")
    return 0
