"""`wolfnav bench scaling`'s figures that need the services as OS processes on a router.

- recorder: the recorder's throughput from another process against the message size, LaserScans of
  9 to 262,000 beams (100 B to 1 MB in CDR), with what arrived counted in the file (perf_recorder's
  publisher and judge, one router for every size).
- robots: scan -> cmd_vel latency at real time against the number of robots on one router (1, 2,
  4, 8): a graph file of N namespaced robots, each with its own sim, map server, planner,
  controller and recorder, all driving paper-s2; latencies from each robot's own recording (one
  recorder, one clock, wolfnav.report.metrics), pooled over the robots.
- lockstep: the real-time factor of a whole `wolfnav run --rate 0` (every service, every bus round
  trip) against the obstacle count, on the `large` worlds of the plan figure; sim seconds driven
  over wall seconds of the driving phase (perf_e2e.driving_phase), gsgwo-guided + idwa.
"""
from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from wolfnav.bench.report import Progress, percentiles

SCAN_HEADER_BYTES = 64  # a LaserScan's CDR without its ranges: 4 bytes a beam on top
ROBOTS_SCENARIO = "paper-s2"


def beams_for(size_bytes: int) -> int:
    return max(1, (int(size_bytes) - SCAN_HEADER_BYTES) // 4)


def recorder_series(sizes: list[int], total_bytes: float, max_count: int, progress: Progress) -> list[dict]:
    """Per message size: recorded messages/s and MB/s, and sent vs recorded."""
    from wolfnav.bench import perf_recorder
    from wolfnav.netutil import free_port, stop_process_group, wait_port

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    router = perf_recorder._spawn(["-m", "wolfnav.cli", "router", "--listen", endpoint])
    out = []
    try:
        wait_port(port)
        for size in sizes:
            n = int(min(max_count, max(30, total_bytes / size)))
            with tempfile.TemporaryDirectory(prefix="wolfnav-scaling-rec-") as folder:
                t = perf_recorder.throughput(endpoint, n, folder, beams=beams_for(size))
            out.append({"bytes": t["bytes"], "sent": t["sent"], "recorded": t["recorded"], "lost": t["sent"] - t["recorded"],
                        "msg_per_s": t["rate"], "mb_per_s": t["rate"] * t["bytes"] / 1e6,
                        "publisher_msg_per_s": t["sent"] / t["send_s"], "recorder_exit": t["exit"]})
            progress.step(note=f"recorder {t['bytes']} B")
    finally:
        stop_process_group(router)
    return out


def robots_graph(n: int) -> str:
    """A graph file (docs/graph.md) of n namespaced robots, robot1..robotN, each with every service
    of its own and the run's scenario."""
    lines = ['[graph]', f'name = "robots-{n}"', f'description = "{n} namespaced robots on one router (bench scaling)"']
    for k in range(1, n + 1):
        lines += ["", "[[robot]]", f'namespace = "robot{k}"', 'scenario = "${scenario}"']
    for k in range(1, n + 1):
        ns = f"robot{k}"
        nodes = [
            ("recorder", ['when = "${record}"', f'output = "${{record_base}}.{ns}.mcap"', 'stop = "last"'],
             '["-o", "${output}"]'),
            ("mapserver", [], '["${scenario}"]'),
            ("planner", [], '["--planner", "${planner}", "--seed", "${seed}", "--scenario", "${scenario}", "${lockstep}"]'),
            ("controller", [], '["--controller", "${controller}", "--scenario", "${scenario}", "${lockstep}", '
                               '"${controller_variants}"]'),
            ("sim", ['start = "after_goal"', 'restart = "never"'],
             '["${scenario}", "--rate", "${rate}", "--seed", "${seed}", "${sim_flags}"]'),
        ]
        for command, extra, args in nodes:
            lines += ["", "[[node]]", f'name = "{ns}-{command}"', f'command = "{command}"', f'namespace = "{ns}"',
                      *extra, f"args = {args}"]
    return "\n".join(lines) + "\n"


def robots_series(counts: list[int], sim_s: float, progress: Progress) -> list[dict]:
    """Per robot count: pooled scan -> cmd_vel latency median / p99 (ms) at real time."""
    from wolfnav.bench.runs import RunSpec, run_one
    from wolfnav.logs.reader import read_log
    from wolfnav.report.metrics import scan_latencies_ms

    out = []
    for n in counts:
        with tempfile.TemporaryDirectory(prefix="wolfnav-scaling-robots-") as tmp:
            folder = Path(tmp)
            graph = folder / f"robots-{n}.toml"
            graph.write_text(robots_graph(n))
            base = folder / "run.mcap"
            summary = run_one(RunSpec(ROBOTS_SCENARIO, rate=1.0, timeout_s=sim_s, record=str(base),
                                      flags=("--graph", str(graph))))
            lat, unanswered, per_robot_p99 = [], 0, []
            for k in range(1, n + 1):
                path = base.with_suffix(f".robot{k}.mcap")
                if not path.exists():
                    continue
                one, missed = scan_latencies_ms(read_log(path))
                lat += one
                unanswered += missed
                if one:
                    per_robot_p99.append(float(np.percentile(one, 99)))
        p = percentiles(lat, scale=1.0) if lat else {"median": math.nan, "p99": math.nan}
        out.append({"robots": n, "latency_ms_median": p["median"], "latency_ms_p99": p["p99"],
                    "worst_robot_p99_ms": max(per_robot_p99) if per_robot_p99 else math.nan,
                    "scans_answered": len(lat), "scans_unanswered": unanswered, "recordings": len(per_robot_p99),
                    "wall_s": summary.get("wall_s"), "error": summary.get("error", "")})
        progress.step(note=f"{n} robots")
    return out


def lockstep_series(worlds: list[tuple[float, int, str]], sim_s: float, progress: Progress) -> list[dict]:
    """Per (side, obstacles, scenario TOML): the whole run's lockstep real-time factor over its
    driving phase, and how the run ended."""
    from wolfnav.bench.perf_e2e import driving_phase
    from wolfnav.bench.runs import RunSpec, run_one
    from wolfnav.logs.reader import read_log

    out = []
    for side, count, text in worlds:
        with tempfile.TemporaryDirectory(prefix="wolfnav-scaling-lockstep-") as tmp:
            world = Path(tmp) / f"lockstep-{side:g}m-{count}.toml"
            world.write_text(text)
            record = Path(tmp) / "run.mcap"
            summary = run_one(RunSpec(str(world), planner="gsgwo-guided", rate=0.0, timeout_s=sim_s, record=str(record)))
            driven, wall, _ = driving_phase(read_log(record)) if record.exists() else (0.0, 0.0, 0)
        out.append({"side_m": side, "obstacles": count, "sim_s": driven, "wall_s": wall,
                    "real_time_factor": driven / wall if wall > 0 else math.nan,
                    "outcome": summary.get("reason", summary.get("error", "")), "process_wall_s": summary.get("wall_s")})
        progress.step(note=f"lockstep {count} obstacles")
    return out
